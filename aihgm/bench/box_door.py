"""Benchmark: task 1 (box and door) through the robot's model next to raw ``mj_step`` of the same world, same run.

Both on one thread. The task run is ``aihgm run box-door --planner efe`` (the planning level's expected free energy
every 2 s, the arms' MPC and IK and the walker at 25 Hz, the joint level at 500 Hz, the read-outs, physics); the
baseline steps the same compiled world with zero torque from the same start. The two alternate in ``BLOCKS`` blocks,
so that a host busy for part of the run slows both. The first planning tick's compilation (once per process) is
done before the clock starts.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import sys
import time

import mujoco
import numpy as np
from tqdm import tqdm

BLOCKS = 20


def run(quick: bool = False) -> dict:
    from aihgm.robot.runner import Runner
    from aihgm.tasks.box_door import BoxDoor

    seconds = 10.0 if quick else 30.0
    Runner(BoxDoor("efe"), seed=0, duration=0.1, out_dir=False).run()  # (compiles the planner: not timed)
    runner = Runner(BoxDoor("efe"), seed=0, duration=seconds, out_dir=False)
    model, data = runner.sim.model, runner.sim.data
    raw = mujoco.MjData(model)  # (raw MuJoCo on a copy of the same state: the timing baseline, not the robot's run)
    raw.qpos[:], raw.qvel[:] = data.qpos, data.qvel
    mujoco.mj_forward(model, raw)
    raw_wall = task_wall = 0.0
    steps = raw_steps = 0
    for block in tqdm(np.array_split(np.arange(runner.episode.steps), BLOCKS), desc="bench box-door", unit="block",
                      file=sys.stderr):
        t0 = time.perf_counter()
        for _ in block:
            mujoco.mj_step(model, raw)
        raw_steps += len(block)
        t1 = time.perf_counter()
        done = False
        for _ in block:
            steps += 1
            if not runner.step():
                done = True
                break
        raw_wall, task_wall = raw_wall + t1 - t0, task_wall + time.perf_counter() - t1
        if done:
            break
    raw_rate, task_rate = raw_steps / raw_wall, steps / task_wall
    return {"benchmark": "box-door", "planner": "efe", "simulated_s": round(steps * runner.dt, 3), "steps": steps,
            "fell": runner.episode.fell_at is not None, "raw_steps_per_s": round(raw_rate),
            "task_steps_per_s": round(task_rate), "task_rtf": round(task_rate * runner.dt, 2),
            "task_over_raw": round(task_rate / raw_rate, 3)}
