"""``aihgm bench stand``: the standing run's speed next to raw ``mj_step`` of the same world, in the same run.

On one thread, on the ``flat`` world: ``raw_mj_step`` steps MuJoCo with zero torques (the physics limit; the robot
slumps), ``python_pd`` holds the stance with a bare NumPy PD on ``qpos`` (the anchor of DESIGN.md), ``stand_loop``
runs ``aihgm run stand`` through the robot's model (the one runner: sensing with the declared noise, the joint
level's belief and reflex, the stability and planning levels, the read-outs, the episode's fall check). The three
alternate in ``BLOCKS`` blocks, so that a host busy for part of the run slows them alike.
"""

from __future__ import annotations

import sys
import tempfile
import time

import mujoco
import numpy as np
from tqdm import tqdm

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world

BLOCKS = 10


def run(quick: bool = False) -> dict:
    from aihgm.robot.runner import Runner
    from aihgm.tasks.stand import Stand

    steps = 2000 if quick else 10000
    dt = 0.002
    raw, pd = Simulator(build_world("flat")), Simulator(build_world("flat"))
    q_set = np.array([NOMINAL_POSE[n] for n in pd.joints])
    kp, kd = 10.0 * pd.effort, 0.1 * pd.effort
    qpos, qvel, act = pd._qpos, pd._qvel, pd._actuator
    wall = {"raw_mj_step": 0.0, "python_pd": 0.0, "stand_loop": 0.0}
    with tempfile.TemporaryDirectory(prefix="aihgm-bench-") as out:
        runner = Runner(Stand(), duration=steps * dt, out_dir=out)
        for block in tqdm(np.array_split(np.arange(steps), BLOCKS), desc="bench stand", unit="block", file=sys.stderr):
            t0 = time.perf_counter()
            for _ in block:
                mujoco.mj_step(raw.model, raw.data)
            t1 = time.perf_counter()
            for _ in block:
                pd.data.ctrl[act] = kp * (q_set - pd.data.qpos[qpos]) - kd * pd.data.qvel[qvel]
                mujoco.mj_step(pd.model, pd.data)
            t2 = time.perf_counter()
            for _ in block:
                runner.step()
            t3 = time.perf_counter()
            wall["raw_mj_step"] += t1 - t0
            wall["python_pd"] += t2 - t1
            wall["stand_loop"] += t3 - t2
        runner.episode.discard()
    rate = {k: steps / v for k, v in wall.items()}
    return {
        "benchmark": "stand", "steps": steps, "blocks": BLOCKS, "timestep_s": dt,
        **{k: {"steps_per_s": round(r), "real_time_factor": round(r * dt, 1)} for k, r in rate.items()},
        "loop_over_raw": round(rate["stand_loop"] / rate["raw_mj_step"], 3),
    }
