"""Benchmark: the walking run's real-time factor next to raw ``mj_step`` of the same model, in the same run.

Both on one thread. The walking run is the full loop of ``aihgm run walk`` with its default gait (sensing, the 25 Hz
walker with its estimator, IK and feedforward, the 500 Hz joint impedance, physics, and the episode's fall check and
log after each step); the baseline steps the same compiled world with zero torque from the same start (it falls,
which costs MuJoCo a little more contact work, so the ratio is conservative). The two alternate in ``BLOCKS`` blocks
of the run, so that a host busy for part of it slows both.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import tempfile
import time

import mujoco
import numpy as np

BLOCKS = 20  # raw stepping and the walking run alternate in this many blocks


def run(quick: bool = False) -> dict:
    from aihgm.tasks.episode import Episode
    from aihgm.tasks.walk import DEFAULT_GAIT, GAITS, WalkRun

    seconds = 2.0 if quick else 6.0
    walk = WalkRun(seed=0, params=GAITS[DEFAULT_GAIT]())
    model, data = walk.sim.model, walk.sim.data
    steps = int(round(seconds / walk.sim.dt))
    # raw MuJoCo on a copy of the same state
    raw = mujoco.MjData(model)
    raw.qpos[:], raw.qvel[:] = data.qpos, data.qvel
    mujoco.mj_forward(model, raw)
    walk.walker.set_target(2.0, 0.0)
    raw_wall = walk_wall = 0.0
    with tempfile.TemporaryDirectory(prefix="aihgm-bench-") as out:  # (the episode writes nothing there)
        episode = Episode("walk", walk.sim, 0, seconds, out, None)
        for block in np.array_split(np.arange(steps), BLOCKS):  # interleaved, so a busy host slows both alike
            t0 = time.perf_counter()
            for _ in block:
                mujoco.mj_step(model, raw)
            t1 = time.perf_counter()
            for _ in block:
                walk.step()
                episode.after_step()
            raw_wall, walk_wall = raw_wall + t1 - t0, walk_wall + time.perf_counter() - t1
    sim_time = steps * walk.sim.dt
    return {
        "benchmark": "walk", "gait": DEFAULT_GAIT, "simulated_s": sim_time, "steps": steps,
        "raw_mj_step_rtf": round(sim_time / raw_wall, 2), "raw_steps_per_s": round(steps / raw_wall),
        "walking_run_rtf": round(sim_time / walk_wall, 2),
        "walking_over_raw": round(raw_wall / walk_wall, 3),
        "walker_ticks": int(np.ceil(steps / walk.ticks)),
        "walker_ms_per_tick_upper_bound": round(1e3 * (walk_wall - raw_wall) / np.ceil(steps / walk.ticks), 3),
    }
