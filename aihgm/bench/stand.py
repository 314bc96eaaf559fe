"""``aihgm bench stand``: the standing hierarchy's real-time factor next to raw ``mj_step`` of the same world.

All measured in the same run, on one thread, on the ``flat`` world: ``raw_mj_step`` steps MuJoCo with zero torques
(the physics limit; the robot slumps), ``python_pd`` holds the stance with a bare NumPy PD on ``qpos`` (the
anchor of DESIGN.md), ``stand_loop`` runs the full 500 Hz loop (sensing, joint-level belief, impedance reflex,
the episode's fall check: ``aihgm run stand`` through the robot's model, the one runner).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world


def _raw_steps_per_second(steps: int) -> float:
    sim = Simulator(build_world("flat"))
    model, data = sim.model, sim.data
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def _pd_steps_per_second(steps: int) -> float:
    sim = Simulator(build_world("flat"))
    model, data, qpos, qvel, act = sim.model, sim.data, sim._qpos, sim._qvel, sim._actuator
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    kp, kd = 10.0 * sim.effort, 0.1 * sim.effort
    start = time.perf_counter()
    for _ in range(steps):
        data.ctrl[act] = kp * (q_set - data.qpos[qpos]) - kd * data.qvel[qvel]
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def _loop_steps_per_second(steps: int) -> float:
    import tempfile

    from aihgm.robot.runner import Runner
    from aihgm.tasks.stand import Stand

    with tempfile.TemporaryDirectory(prefix="aihgm-bench-") as out:
        runner = Runner(Stand(), duration=steps * 0.002, out_dir=out)
        start = time.perf_counter()
        while runner.step():
            pass
        return runner.k / (time.perf_counter() - start)


def run(quick: bool = False) -> dict:
    steps = 2000 if quick else 10000
    rounds = 1 if quick else 3
    raw = max(_raw_steps_per_second(steps) for _ in range(rounds))
    pd = max(_pd_steps_per_second(steps) for _ in range(rounds))
    loop = max(_loop_steps_per_second(steps) for _ in range(rounds))
    dt = 0.002
    return {
        "benchmark": "stand", "steps": steps, "rounds": rounds, "timestep_s": dt,
        "raw_mj_step": {"steps_per_s": round(raw), "real_time_factor": round(raw * dt, 1)},
        "python_pd": {"steps_per_s": round(pd), "real_time_factor": round(pd * dt, 1)},
        "stand_loop": {"steps_per_s": round(loop), "real_time_factor": round(loop * dt, 1)},
        "loop_over_raw": round(loop / raw, 3),
    }
