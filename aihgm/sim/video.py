"""Offscreen video of a run (``MUJOCO_GL=egl`` on headless machines), written as MP4 through imageio-ffmpeg."""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402


class VideoRecorder:
    """Renders frames from a camera that follows the pelvis and writes them to ``path`` when closed.

    With Mesa's software EGL on two cores a 512 × 384 frame takes ≈ 0.2 s, so a video costs about 4 s of wall time
    per simulated second at 25 fps; the run's real-time factor leaves it out.
    """

    def __init__(self, model: mujoco.MjModel, path: str | Path, fps: int = 25, width: int = 512, height: int = 384,
                 distance: float = 3.5, azimuth: float = 140.0, elevation: float = -15.0):
        self.model, self.path, self.fps = model, Path(path), fps
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = model.body("pelvis").id
        self.camera.distance, self.camera.azimuth, self.camera.elevation = distance, azimuth, elevation
        self.frames: list[np.ndarray] = []
        self._next_time = 0.0
        self.render_seconds = 0.0

    def render(self, data: mujoco.MjData) -> np.ndarray:
        self.renderer.update_scene(data, self.camera)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False  # software GL: shadows cost ~40 % per frame
        return self.renderer.render()

    def maybe_capture(self, data: mujoco.MjData) -> None:
        if data.time + 1e-9 >= self._next_time:
            start = time.perf_counter()
            self.frames.append(self.render(data))
            self.render_seconds += time.perf_counter() - start
            self._next_time += 1.0 / self.fps

    def close(self) -> Path | None:
        self.renderer.close()
        if not self.frames:
            return None
        import imageio.v2 as imageio

        self.path.parent.mkdir(parents=True, exist_ok=True)
        with warnings.catch_warnings():  # (ffmpeg is started by fork + exec: JAX's warning about fork does not apply)
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
            imageio.mimwrite(self.path, self.frames, fps=self.fps, codec="libx264", quality=7, macro_block_size=16)
        return self.path
