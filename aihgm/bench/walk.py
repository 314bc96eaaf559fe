"""Benchmark: the walking run's real-time factor next to raw ``mj_step`` of the same model, in the same run.

Both on one thread. The walking run is ``aihgm run walk`` with its default gait through the robot's model (the one
runner: sensing, the joint level's Kalman belief and reflex at 500 Hz, the stability level's belief and the walker
with its IK and feedforward at 25 Hz, the planning level at 0.5 Hz, the read-outs, physics, and the episode's fall
check and log after each step); the baseline steps the same compiled world with zero torque from the same start (it falls,
which costs MuJoCo a little more contact work, so the ratio is conservative). The two alternate in ``BLOCKS`` blocks
of the run, so that a host busy for part of it slows both.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import sys
import tempfile
import time

import mujoco
import numpy as np
from tqdm import tqdm

BLOCKS = 20  # raw stepping and the walking run alternate in this many blocks


def run(quick: bool = False) -> dict:
    from aihgm.robot.model import STABILITY_PERIOD
    from aihgm.robot.runner import Runner
    from aihgm.tasks.walk import DEFAULT_GAIT, Walk

    seconds = 2.0 if quick else 6.0
    with tempfile.TemporaryDirectory(prefix="aihgm-bench-") as out:  # (the run writes nothing there)
        runner = Runner(Walk((2.0, 0.0), gait=DEFAULT_GAIT, stop_on_arrival=False), seed=0, duration=seconds,
                        out_dir=out)
        model, data = runner.sim.model, runner.sim.data
        steps = runner.episode.steps
        # raw MuJoCo on a copy of the same state
        raw = mujoco.MjData(model)
        raw.qpos[:], raw.qvel[:] = data.qpos, data.qvel
        mujoco.mj_forward(model, raw)
        raw_wall = walk_wall = 0.0
        for block in tqdm(np.array_split(np.arange(steps), BLOCKS), desc="bench walk", unit="block", file=sys.stderr):  # interleaved, so a busy host slows both alike
            t0 = time.perf_counter()
            for _ in block:
                mujoco.mj_step(model, raw)
            t1 = time.perf_counter()
            for _ in block:
                runner.step()
            raw_wall, walk_wall = raw_wall + t1 - t0, walk_wall + time.perf_counter() - t1
        runner.episode.discard()
    sim_time = steps * runner.dt
    ticks = int(np.ceil(steps / STABILITY_PERIOD))
    return {
        "benchmark": "walk", "gait": DEFAULT_GAIT, "simulated_s": sim_time, "steps": steps,
        "fell": runner.episode.fell_at is not None,
        "raw_mj_step_rtf": round(sim_time / raw_wall, 2), "raw_steps_per_s": round(steps / raw_wall),
        "walking_run_rtf": round(sim_time / walk_wall, 2),
        "walking_over_raw": round(raw_wall / walk_wall, 3),
        "stability_ticks": ticks,
        "stability_ms_per_tick_upper_bound": round(1e3 * (walk_wall - raw_wall) / ticks, 3),
    }
