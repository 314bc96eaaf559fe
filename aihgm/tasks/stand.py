"""``aihgm run stand``: the robot stands; pushed, it steps.

A configuration of the one runner (:mod:`aihgm.robot.runner`): the stability level's ``legs`` component is the walker
standing where the robot starts (:func:`standing_walker`): its DCM feedback holds the centre of mass over the feet,
and when the estimated DCM leaves the feet's support polygon its capture step (the step QP,
:meth:`~aihgm.components.locomotion.catch.CaptureStepCatch.standing_step`) chooses a foot, a foothold and a time, and
the robot stands on the stance it stepped to. The joint level's reflex holds the set points. ``--legs posture``
holds the nominal pose instead, without balance: the reflex arc alone. Success: no fall and the pelvis never below
1.0 m.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.components.locomotion import WalkingController, WalkParams
from aihgm.robot.model import STABILITY_PERIOD
from aihgm.robot.records import perturbation_times
from aihgm.robot.runner import Command, Task

MIN_PELVIS_HEIGHT = 1.0  # m


STANDING_STEP_MARGIN = 0.0  # m: a step as soon as the estimated DCM leaves the feet's support polygon


def standing_walker(sim, estimator, params: WalkParams | None = None, carrying: bool = False) -> WalkingController:
    """The walker with its target where the robot starts: it stands, balances and steps when pushed (its catch's
    ``standing_margin``)."""
    params = params or WalkParams()
    params = replace(params, catch=replace(params.catch, standing_margin=STANDING_STEP_MARGIN))
    walker = WalkingController(sim.joints, params, start=sim.world.start, carrying=carrying, estimator=estimator)
    walker.set_target(*sim.world.start[:2])
    return walker


def walker_command(walker: WalkingController, prop, st, first) -> Command:
    """One tick of the walker on the stability level's belief, as the level's descending command (with the ZMP
    the walker plans, the efference copy the level's pendulum predicts from)."""
    cmd = walker.act(prop, st, first)
    return Command(cmd.q, cmd.dq, cmd.tau, cmd.kd, walker.planned_zmp, cmd.period)


class Posture:
    """The legs' policy that holds a pose without balance: set points ``pose``, no feedforward, the default damping;
    the ZMP it plans is under the CoM it believes in (static balance). Standing on it is the joint level's reflex arc
    alone (``--legs posture``: the stability level's balance lesioned)."""

    def __init__(self, joints, period: float, pose: dict[str, float] | None = None):
        pose = NOMINAL_POSE if pose is None else pose
        self.q = np.array([pose[n] for n in joints])
        self.zero = np.zeros(len(joints))
        self.kd = default_gains(tuple(joints)).kd.copy()
        self.period = period

    def command(self, st) -> Command:
        return Command(self.q, self.zero, self.zero, self.kd, np.asarray(st.com[:2], float).copy(), self.period)


LEGS = ("walker", "posture")


class Stand(Task):
    """Stand; ``legs``: "walker" (balance and stepping, the default) or "posture" (the reflex arc alone)."""

    name, command, default_duration = "stand", "stand", 10.0

    def __init__(self, legs: str = "walker"):
        if legs not in LEGS:
            raise ValueError(f"stand: --legs must be one of {', '.join(LEGS)}, got {legs!r}")
        self.legs_policy = legs
        self.walker = None

    def setup(self, sim, kinematics, estimator):
        if self.legs_policy == "walker":
            self.walker = standing_walker(sim, estimator)
        else:
            self.posture = Posture(sim.joints, STABILITY_PERIOD * sim.dt)

    def expected_contact(self):
        return None if self.walker is None else self.walker.expected_contact()

    def legs(self, prop, st, first, arms, time):
        return self.posture.command(st) if self.walker is None else walker_command(self.walker, prop, st, first)

    def finish(self, sim, episode):
        _plot_pelvis_height(episode)
        return episode.min_pelvis_height >= MIN_PELVIS_HEIGHT, {
            "legs": self.legs_policy, "steps": None if self.walker is None else self.walker.steps_taken}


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
    parser.add_argument("--legs", default="walker", choices=LEGS,
                        help="walker: balance, and a step when pushed (default); posture: the joint level's reflex "
                             "alone holds the pose (the stability level's balance lesioned)")


def from_options(options: dict) -> Stand:
    return Stand(legs=options.get("legs") or "walker")
