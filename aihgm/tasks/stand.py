"""``aihgm run stand``: the robot holds its nominal pose under the joint level (belief, impedance reflex, actuator) at 500 Hz.

Success: no fall and the pelvis never below 1.0 m for the whole run.
"""

from __future__ import annotations

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.levels.joint import JointLevel
from aihgm.sim.simulator import Simulator
from aihgm.tasks.episode import Episode
from aihgm.worlds import build_world

MIN_PELVIS_HEIGHT = 1.0  # m


def run(seed: int = 0, duration: float | None = None, perturbations=(), out_dir=None, video=None, extra=None) -> dict:
    world = build_world("flat", list(perturbations))
    sim = Simulator(world, seed=seed)
    episode = Episode("stand", sim, seed, 10.0 if duration is None else duration, out_dir, video)
    joint_level = JointLevel.for_simulator(sim)
    q_set = np.array([NOMINAL_POSE[name] for name in sim.joints])
    for _ in episode.progress():
        sim.step(joint_level.step(*sim.sense_joints(), q_set))
        if not episode.after_step():
            break
    _plot_pelvis_height(episode)
    return episode.summary(success=episode.min_pelvis_height >= MIN_PELVIS_HEIGHT,
                           joint_rate_hz=round(1.0 / sim.dt, 1))


def _plot_pelvis_height(episode: Episode) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, z = np.array(episode.pelvis_height_trace).T if episode.pelvis_height_trace else ([], [])
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot(t, z, label="pelvis height")
    ax.axhline(MIN_PELVIS_HEIGHT, color="r", ls="--", lw=1, label="1.0 m")
    ax.set(xlabel="time (s)", ylabel="m", title="stand: pelvis height")
    ax.legend()
    fig.tight_layout()
    fig.savefig(episode.out / "pelvis_height.png", dpi=100)
    plt.close(fig)
