"""What every task run shares: the output folder, wall-clock timing, fall detection, video and the summary file."""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from aihgm.sim.simulator import Simulator

FALL_PELVIS_HEIGHT = 0.8  # m; below this (or tilted past FALL_TILT) the robot has fallen
FALL_TILT = np.deg2rad(60.0)
_UPRIGHT = float(np.cos(FALL_TILT))  # tilted past FALL_TILT: the pelvis z axis' vertical component below this
MAX_DURATION_S = 3600.0  # simulated seconds in one run (its joint-level read-outs take ~0.7 GB at this length)


def fallen(sim: Simulator) -> bool:
    """The robot has fallen: its pelvis below ``FALL_PELVIS_HEIGHT`` or tilted beyond ``FALL_TILT``."""
    return sim.pelvis_height() < FALL_PELVIS_HEIGHT or sim.pelvis_uprightness() < _UPRIGHT  # (tilt > FALL_TILT)


class Episode:
    """Runs the physics loop of a task with a progress bar (stderr) and collects the common summary fields."""

    def __init__(self, task: str, sim: Simulator, seed: int, duration: float, out_dir: str | None, video: str | None):
        self.task, self.sim, self.seed, self.duration = task, sim, seed, float(duration)
        if self.duration <= 0 or not np.isfinite(self.duration):
            raise ValueError(f"duration must be a positive number of seconds, got {duration}")
        if self.duration > MAX_DURATION_S:
            raise ValueError(f"duration {duration:g} s: at most {MAX_DURATION_S:g} s (a run keeps its per-step read-outs in "
                             "memory; longer studies are many runs)")
        # the run writes into a staging folder beside its output folder and moves its files there at the end
        # (:meth:`summary`), so that a run that fails leaves the output folder as it was
        self.final = Path(out_dir) if out_dir else Path("runs") / f"{task}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        try:
            self.final.parent.mkdir(parents=True, exist_ok=True)
            self.out = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.partial-", dir=self.final.parent))
        except OSError as error:  # named for the folder asked for, not the staging folder beside it
            blocker = next((p for p in self.final.parents if p.exists() and not p.is_dir()), None)
            reason = f"{blocker} is not a folder" if blocker else (error.strerror or str(error))
            raise OSError(error.errno, reason, str(self.final)) from None
        self.recorder = None
        if video:
            from aihgm.sim.video import VideoRecorder

            Path(video).parent.mkdir(parents=True, exist_ok=True)
            Path(video).touch()  # (an unwritable video path is an error now, not after the run)
            self.recorder = VideoRecorder(sim.model, video)
        self.fell_at: float | None = None
        self._step = int(round(sim.time / sim.dt))  # physics steps so far
        self.steps = int(round(self.duration / sim.dt))  # physics steps in the run
        self.min_pelvis_height = np.inf
        self.pelvis_height_trace: list[tuple[float, float]] = []
        self._wall_start = self._wall_end = time.perf_counter()
        self._render_time = 0.0

    def progress(self):
        """A progress bar on stderr for the run's steps (when stderr is a terminal)."""
        return tqdm(total=self.steps, desc=self.task, unit="step", file=sys.stderr, mininterval=1.0, leave=False,
                    disable=not sys.stderr.isatty())

    def after_step(self) -> bool:
        """Book-keeping after each physics step; returns False once the robot has fallen (:func:`fallen`)."""
        sim = self.sim
        height = sim.pelvis_height()
        if height < self.min_pelvis_height:
            self.min_pelvis_height = height
        self._step += 1
        if self._step % 25 == 0:
            self.pelvis_height_trace.append((sim.time, height))
        if self.recorder is not None:
            self.recorder.maybe_capture(sim.data)
            self._render_time = self.recorder.render_seconds
        self._wall_end = time.perf_counter()
        if fallen(sim):
            self.fell_at = sim.time
            return False
        return True

    def summary(self, success: bool, **task_fields) -> dict:
        # The simulated loop only: not set-up, offscreen rendering, plots or video encoding.
        wall = self._wall_end - self._wall_start - self._render_time
        video = self.recorder.close() if self.recorder is not None else None
        summary = {
            "task": self.task, "seed": self.seed, "success": bool(success and self.fell_at is None),
            "fell": self.fell_at is not None, "fell_at_s": None if self.fell_at is None else round(self.fell_at, 4),
            "sim_time_s": round(self.sim.time, 4), "wall_time_s": round(wall, 3),
            "real_time_factor": round(self.sim.time / wall, 2) if wall > 0 else None,
            "real_time_factor_counts": "the simulated loop only (not set-up, rendering, plots or video encoding)",
            "perturbations": [p.as_dict() for p in self.sim.world.perturbations],
            "world": self.sim.world.name, "joints_actuated": len(self.sim.joints), "encoder_noise_rad": self.sim.encoder_noise,
            "min_pelvis_height_m": round(float(self.min_pelvis_height), 4),
            **task_fields, **self.sim.mechanism_status(),
            "video": str(video) if video else None, "out_dir": str(self.final),
        }
        (self.out / "summary.json").write_text(json.dumps(summary, indent=2))
        self._commit()
        return summary

    def _commit(self) -> None:
        """Move the staged files into the output folder, the summary last (each file replaced atomically; other
        files there are left alone)."""
        self.final.mkdir(parents=True, exist_ok=True)
        staged = sorted(self.out.iterdir(), key=lambda f: f.name == "summary.json")
        for f in staged:
            os.replace(f, self.final / f.name)
        self.out.rmdir()
        self.out = self.final

    def discard(self) -> None:
        """Remove what a run that will not be summarised has staged."""
        if self.out != self.final:
            shutil.rmtree(self.out, ignore_errors=True)
