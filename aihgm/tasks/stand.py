"""``aihgm run stand``: the robot holds its nominal pose; the stability level's legs hold a posture.

A configuration of the one runner (:mod:`aihgm.robot.runner`): the stability level sends the nominal pose down as
its set point, the joint level's reflex holds it. Success: no fall and the pelvis never below 1.0 m.
"""

from __future__ import annotations

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.robot.records import perturbation_times
from aihgm.robot.runner import Command, Task

MIN_PELVIS_HEIGHT = 1.0  # m


class Posture:
    """The legs' policy that holds a pose: set points ``pose``, no feedforward, the default damping; the ZMP it plans
    is under the CoM it believes in (static balance)."""

    def __init__(self, joints, period: float, pose: dict[str, float] | None = None):
        pose = NOMINAL_POSE if pose is None else pose
        self.q = np.array([pose[n] for n in joints])
        self.zero = np.zeros(len(joints))
        self.kd = default_gains(tuple(joints)).kd.copy()
        self.period = period

    def command(self, st, q=None, tau=None) -> Command:
        return Command(self.q if q is None else q, self.zero, self.zero if tau is None else tau, self.kd,
                       np.asarray(st.com[:2], float).copy(), self.period)


class Stand(Task):
    name, command, default_duration = "stand", "stand", 10.0

    def setup(self, sim, kinematics, estimator):
        from aihgm.robot.model import STABILITY_PERIOD

        self.posture = Posture(sim.joints, STABILITY_PERIOD * sim.dt)

    def legs(self, prop, st, first, arms, time):
        return self.posture.command(st)

    def finish(self, sim, episode):
        _plot_pelvis_height(episode)
        return episode.min_pelvis_height >= MIN_PELVIS_HEIGHT, {}


def _plot_pelvis_height(episode) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, z = np.array(episode.pelvis_height_trace).T if episode.pelvis_height_trace else ([], [])
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot(t, z, label="pelvis height")
    ax.axhline(MIN_PELVIS_HEIGHT, color="r", ls="--", lw=1, label="1.0 m")
    for label, at in perturbation_times(episode.sim.world.perturbations):
        ax.axvline(at, color="k", ls=":", lw=1)
        ax.text(at, MIN_PELVIS_HEIGHT, f" {label}", fontsize=7, va="bottom")
    ax.set(xlabel="time (s)", ylabel="m", title="stand: pelvis height")
    ax.legend()
    fig.tight_layout()
    fig.savefig(episode.out / "pelvis_height.png", dpi=100)
    plt.close(fig)


def add_arguments(parser) -> None:
    """``aihgm run stand`` has no options of its own."""


def from_options(options: dict) -> Stand:
    return Stand()
