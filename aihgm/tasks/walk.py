"""``aihgm run walk --target X,Y [--heading H]``: the stability level's walking controller takes the pelvis to a target.

A configuration of the one runner (:mod:`aihgm.robot.runner`): the stability level's ``legs`` component is the walker
(:class:`aihgm.components.locomotion.WalkingController`), which acts at 25 Hz on the level's belief (leg odometry
fused with the IMU) and the ascending joint-state belief; its ``arms`` component is the min-jerk
MPC with hand IK when hand targets are given; the joint level (belief, impedance about the walker's set-point ramp
plus its feedforward torque) runs at 500 Hz. Ground truth (pelvis position, CoM) is read only for the summary and
the plots.

Success: the pelvis within ``SUCCESS_RADIUS`` of the target, the walker standing there, and no fall. The run ends
``SETTLE_TIME`` after the walker has arrived (or at ``duration``). Each seed varies the start pose slightly (a
symmetric crouch of the legs and the arms' pitch) and the encoder noise.
"""

from __future__ import annotations

import math

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.arm_ik import TORSO_JOINTS
from aihgm.components.locomotion import WalkingController, WalkParams
from aihgm.components.reaching import ArmReacher
from aihgm.robot.model import ARM_JOINT_NAMES
from aihgm.robot.runner import Command, Task
from aihgm.tasks.reach import refuse_unreachable, true_pelvis_frame

HAND_REACH_TIME = 2.0  # s for the arms to bring the hands to their targets while walking
SUCCESS_RADIUS = 0.25  # m
SETTLE_TIME = 1.0  # s standing at the target before the run ends
DEFAULT_TARGET = (2.0, 0.0)
MAX_TARGET_DISTANCE = 50.0  # m, from the world's origin
# ``--gait``: the fast gait (0.45 m steps, the issue's ≥ 0.4 m/s) or the steady one (``WalkParams()``, ``WalkRun``'s
# default: 0.30 m steps, which catch a push at more phases of the gait)
GAITS = {"fast": WalkParams.fast_gait, "steady": WalkParams}
DEFAULT_GAIT = "fast"


def start_pose(seed: int) -> dict[str, float]:
    """The nominal pose varied by the seed: legs crouched by ±0.04 rad (feet kept parallel), arms ±0.1 rad."""
    rng = np.random.default_rng(10_000 + seed)
    pose = dict(NOMINAL_POSE)
    crouch = rng.uniform(-0.04, 0.04)
    for side in ("left", "right"):
        pose[f"{side}KneePitch"] += crouch
        pose[f"{side}HipPitch"] -= crouch / 2
        pose[f"{side}AnklePitch"] -= crouch / 2
        pose[f"{side}ShoulderPitch"] += rng.uniform(-0.1, 0.1)
    return pose


def parse_target(text) -> tuple[float, float]:
    if text is None:
        return DEFAULT_TARGET
    if isinstance(text, (tuple, list)):
        x, y = text
        return float(x), float(y)
    parts = str(text).split(",")
    if len(parts) != 2:
        raise ValueError(f"walk: --target must be X,Y, got {text!r}")
    try:
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"walk: --target must be two numbers X,Y, got {text!r}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError("walk: --target must be finite")
    if math.hypot(x, y) > MAX_TARGET_DISTANCE:
        raise ValueError(f"walk: --target {x:g},{y:g} is {math.hypot(x, y):.3g} m away; at most {MAX_TARGET_DISTANCE:g} m")
    return x, y


def declared_load(world) -> float:
    """The carried load's mass the world declares (kg)."""
    return sum((float(p.value) for p in world.perturbations if p.name == "load"), 0.0)


class Walk(Task):
    """Walk the pelvis to ``target`` (X, Y; optional final ``heading``) and stand there.

    ``hands`` (palm targets in the pelvis frame, by side) hands the arms to the arm component: the min-jerk MPC
    reacher moves them there in ``HAND_REACH_TIME`` s, its set points held by the walker's whole-body IK. Holding the
    hands out is carrying: the walker takes its carrying step length. A carried load (``load=KG``) is in the robot's
    model, as a robot knows the box it picked up, unless ``load_known=False`` (feedback alone must carry it).
    """

    name, command = "walk", "walk"

    def __init__(self, target=DEFAULT_TARGET, heading: float | None = None, hands: dict | None = None,
                 gait: str = DEFAULT_GAIT, params: WalkParams | None = None, load_known: bool = True,
                 stop_on_arrival: bool = True):
        if gait not in GAITS:
            raise ValueError(f"walk: --gait must be one of {sorted(GAITS)}, got {gait!r}")
        self.target, self.heading, self.gait = parse_target(target), heading, gait
        self.params = params or GAITS[gait]()
        self.hands = {side: np.asarray(p, float) for side, p in (hands or {}).items() if p is not None}
        self.load_known, self.stop_on_arrival = load_known, stop_on_arrival
        self.arrived_at, self.path = None, 0.0
        self._ticked = False
        self.trace: list[tuple] = []

    def start_pose(self, seed: int) -> dict[str, float]:
        return start_pose(seed)

    def duration(self, world) -> float:
        """10 s plus 3 s per metre to the target (and 3 s to turn to a final heading)."""
        x0, y0, _ = world.start
        return 10.0 + 3.0 * float(np.hypot(self.target[0] - x0, self.target[1] - y0)) + (0.0 if self.heading is None else 3.0)

    def push_window(self, world, duration: float) -> tuple[float, float]:
        """During the walk: from the first step's lift (``start_time`` after 0.5 s of standing) to when the gait's
        nominal speed (its longest step per step period) reaches the target."""
        x0, y0, _ = world.start
        t = self.params.timing
        speed = self.params.limits.max_forward / (t.ss_time + t.ds_time)
        start = 0.5 + t.start_time
        end = start + float(np.hypot(self.target[0] - x0, self.target[1] - y0)) / speed
        return start, max(start, min(end, duration - 1.5))

    def payload_kg(self, sim) -> float:
        return declared_load(sim.world) if self.load_known else 0.0

    def setup(self, sim, kinematics, estimator):
        self.sim = sim
        load = self.payload_kg(sim)
        self.walker = WalkingController(sim.joints, self.params, start=sim.world.start, payload_kg=load,
                                        carrying=bool(self.hands) or load > 0, estimator=estimator)
        self.walker.set_target(*self.target, self.heading)
        self.reacher = ArmReacher(dt=self.walker.p.period) if self.hands else None
        if self.reacher is not None:
            refuse_unreachable(self.reacher.ik, self.hands)
        self._hip = [sim.joints.index(n) for n in ("leftHipPitch", "rightHipPitch")]
        self._xy = sim.pelvis_position()[:2].tolist()

    def expected_contact(self):
        return self.walker.expected_contact()

    def arms(self, prop, st, time):
        if self.reacher is None:
            return None
        joints, q = self.sim.joints, np.asarray(prop.q, float)
        torso = {n: float(q[joints.index(n)]) for n in TORSO_JOINTS}
        if self.reacher.target is None:
            arms = np.array([q[joints.index(n)] for n in self.reacher.joints])
            self.reacher.start(arms, self.hands, HAND_REACH_TIME, torso, now=time)
        return self.reacher.update(time, torso)

    def legs(self, prop, st, first, arms, time):
        walker = self.walker
        if arms is not None:
            walker.set_arms(dict(zip(ARM_JOINT_NAMES, arms)))
        cmd = walker.act(prop, st, first)
        self._ticked = True
        com = self.sim.data.subtree_com[self.sim.model.body("pelvis").id]  # (ground truth, for the plot only)
        self.trace.append((time, *com[:2], *st.com[:2], *walker.c, *prop.q[self._hip], *cmd.q[self._hip]))
        return Command(cmd.q, cmd.dq, cmd.tau, cmd.kd, walker.planned_zmp, cmd.period)

    def after_step(self, sim) -> bool:
        if self._ticked:  # the walker changes only at its ticks: read it (and the pelvis path) after the step that ticked
            self._ticked = False
            x, y, _ = sim.pelvis_position().tolist()
            self.path += math.hypot(x - self._xy[0], y - self._xy[1])  # (the path sampled at 25 Hz)
            self._xy = [x, y]
            if self.walker.arrived:
                if self.arrived_at is None:
                    self.arrived_at = sim.time
            else:
                self.arrived_at = None
        return not (self.stop_on_arrival and self.arrived_at is not None and sim.time - self.arrived_at >= SETTLE_TIME)

    def finish(self, sim, episode):
        walker, (tx, ty) = self.walker, self.target
        x0, y0, _ = sim.world.start
        distance = float(np.hypot(tx - x0, ty - y0))
        final = sim.pelvis_position()
        error = float(np.hypot(final[0] - tx, final[1] - ty))
        reached = self.arrived_at is not None and error <= SUCCESS_RADIUS
        time_to_target = self.arrived_at if reached else None
        _plot(self.trace, episode)
        return reached, dict(
            target=[tx, ty], heading=self.heading, final_pelvis=[round(float(v), 4) for v in final],
            final_error_m=round(error, 4), final_heading_rad=round(walker.state.yaw, 4),
            time_to_target_s=None if time_to_target is None else round(time_to_target, 3),
            mean_speed_m_s=None if time_to_target is None else round(distance / time_to_target, 3),
            path_speed_m_s=None if time_to_target is None else round(self.path / time_to_target, 3),
            steps=walker.steps_taken, step_adjustments=walker.recoveries, early_touchdowns=walker.early_touchdowns,
            blocked_swings=walker.blocked_swings, hand_error_m=self.hand_errors() if self.hands else None,
            payload_known_kg=self.payload_kg(sim), gait=self.gait)

    def hand_errors(self) -> dict[str, float]:
        """Ground truth palm distance from each target, in the pelvis frame (for the summary only)."""
        sim = self.sim
        return {side: round(float(np.linalg.norm(true_pelvis_frame(sim, sim.data.site(f"{side}_hand").xpos) - target)), 4)
                for side, target in self.hands.items()}


def _plot(trace, episode) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not trace:
        return
    a = np.array(trace)
    t = a[:, 0]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for ax, i, name in ((axes[0], 1, "world x"), (axes[1], 2, "world y")):
        ax.plot(t, a[:, i], label="CoM (simulator)")
        ax.plot(t, a[:, i + 2], "--", label="CoM (estimate)")
        ax.plot(t, a[:, i + 4], ":", label="CoM reference (ZMP preview)")
        ax.set(ylabel="m", title=f"centre of mass, {name}")
        ax.legend(fontsize=7)
    axes[2].plot(t, a[:, 7], label="left hip pitch")
    axes[2].plot(t, a[:, 8], label="right hip pitch")
    axes[2].plot(t, a[:, 9], ":", label="left set point")
    axes[2].plot(t, a[:, 10], ":", label="right set point")
    axes[2].set(xlabel="time (s)", ylabel="rad", title="hip pitch")
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(episode.out / "com_and_hip_pitch.png", dpi=100)
    plt.close(fig)


def add_arguments(parser) -> None:
    parser.add_argument("--target", default=None, help="pelvis target X,Y (m, world frame; default 2,0)")
    parser.add_argument("--heading", type=float, default=None, help="final heading in radians")
    parser.add_argument("--right", default=None, help="right palm target X,Y,Z (pelvis frame) to carry at")
    parser.add_argument("--left", default=None, help="left palm target X,Y,Z (pelvis frame) to carry at")
    parser.add_argument("--gait", default=DEFAULT_GAIT, choices=sorted(GAITS),
                        help="the fast gait (default: 0.45 m steps) or the steady one (0.30 m steps; catches a push "
                             "at more phases of the gait)")
    parser.add_argument("--unmodelled-load", action="store_true",
                        help="leave the carried load's mass (--perturb load=KG) out of the robot's model, so that "
                             "feedback alone carries it (default: the robot knows the box it holds)")


def from_options(options: dict) -> Walk:
    from aihgm.tasks.reach import parse_point

    hands = {side: parse_point(options.get(side), side) for side in ("right", "left")}
    return Walk(parse_target(options.get("target")), options.get("heading"), hands, options.get("gait") or DEFAULT_GAIT,
                load_known=not options.get("unmodelled_load"))
