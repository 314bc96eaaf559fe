"""``aihgm run walk --target X,Y [--heading H]``: the stability level's walking controller takes the pelvis to a target.

The walker (:class:`aihgm.components.locomotion.WalkingController`) runs at 25 Hz and sees only the proprioception
(its estimator also integrates the pelvis accelerometer at 500 Hz between ticks); the joint level (impedance about the
walker's set-point ramp plus its feedforward torque) runs at 500 Hz. Ground
truth (pelvis position, CoM) is read only for the summary and the plots.

Success: the pelvis within ``SUCCESS_RADIUS`` of the target, the walker standing there, and no fall. The run ends
``SETTLE_TIME`` after the walker has arrived (or at ``duration``). Each seed varies the start pose slightly (a
symmetric crouch of the legs and the arms' pitch) and the encoder noise.
"""

from __future__ import annotations

import math

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.arm_ik import SIDES, TORSO_JOINTS
from aihgm.components.locomotion import WalkingController, WalkParams
from aihgm.components.reaching import ArmReacher
from aihgm.sim.simulator import Simulator
from aihgm.tasks.episode import Episode
from aihgm.tasks.reach import parse_point, true_pelvis_frame
from aihgm.worlds import build_world

HAND_REACH_TIME = 2.0  # s for the arms to bring the hands to their targets while walking
SUCCESS_RADIUS = 0.25  # m
SETTLE_TIME = 1.0  # s standing at the target before the run ends
ENCODER_NOISE = 1e-3  # rad
DEFAULT_TARGET = (2.0, 0.0)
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
    return x, y


class WalkRun:
    """One walking episode: the simulator, the walker and the 500 Hz joint loop, with logs for the plots.

    ``hands`` (palm targets in the pelvis frame, by side) hands the arms to the arm component: the min-jerk MPC reacher
    moves them there in ``HAND_REACH_TIME`` s, its set points passed to the walker every tick (``set_arms``).
    A carried load (perturbation ``load=KG``) is known to the walker's model, as a robot knows the box it picked up,
    unless ``payload_kg`` says otherwise (0: an unmodelled load that feedback alone must carry); either way the
    walker knows its hands carry something (``carrying``: the gait's carrying step length).
    """

    def __init__(self, seed=0, perturbations=(), params: WalkParams | None = None, arm_setpoints=None, world="flat",
                 hands: dict | None = None, payload_kg: float | None = None):
        self.world = build_world(world, list(perturbations))
        self.sim = Simulator(self.world, seed=seed, encoder_noise=ENCODER_NOISE, pose=start_pose(seed))
        declared = sum((float(p.value) for p in self.world.perturbations if p.name == "load"), 0.0)
        self.payload_kg = declared if payload_kg is None else float(payload_kg)
        self.walker = WalkingController(self.sim.joints, params or WalkParams(), start=self.world.start,
                                        arm_setpoints=arm_setpoints, payload_kg=self.payload_kg, carrying=declared > 0)
        self.hands = {side: np.asarray(p, float) for side, p in (hands or {}).items() if p is not None}
        self.reacher = ArmReacher(dt=self.walker.p.period) if self.hands else None
        self.dt = self.sim.dt  # s, one physics step
        self.ticks = int(round(self.walker.p.period / self.dt))
        self.trace: list[tuple] = []
        self._hip = [self.sim.joints.index(n) for n in ("leftHipPitch", "rightHipPitch")]
        self.cmd = None
        self.k = 0

    def step(self) -> None:
        """One physics step (2 ms); the walker ticks every ``ticks`` steps."""
        sim, k = self.sim, self.k
        if k % self.ticks == 0:
            prop = sim.sense()
            if self.reacher is not None:
                self._arms(prop)
            self.cmd = self.walker.update(prop)
            st, w = self.walker.state, self.walker
            com = sim.data.subtree_com[sim._pelvis]
            self.trace.append((sim.time, *com[:2], *st.com[:2], *w.c, *prop.q[self._hip], *self.cmd.q[self._hip]))
            q, dq = prop.q, prop.dq
        else:  # between ticks the joint loop reads only the encoders (the same noise draws as ``sense``)
            q, dq = sim.sense_joints()
            if self.walker.fuses_imu:  # ... and the estimator integrates the pelvis IMU's accelerometer
                self.walker.imu_sample(*sim.sense_pelvis_imu(), self.dt)
        elapsed = (k % self.ticks + 1) * self.dt
        sim.step(self.cmd.torque(q, dq, elapsed, sim.effort))
        self.k += 1

    def _arms(self, prop) -> None:
        reacher, joints, q = self.reacher, self.sim.joints, np.asarray(prop.q, float)
        torso = {n: float(q[joints.index(n)]) for n in TORSO_JOINTS}
        if reacher.target is None:
            arms = np.array([q[joints.index(n)] for n in reacher.joints])
            reacher.start(arms, self.hands, HAND_REACH_TIME, torso, now=self.sim.time)
        self.walker.set_arms(dict(zip(reacher.joints, reacher.update(self.sim.time, torso))))

    def hand_errors(self) -> dict[str, float]:
        """Ground truth palm distance from each target, in the pelvis frame (for the summary only)."""
        sim = self.sim
        return {side: round(float(np.linalg.norm(true_pelvis_frame(sim, sim.data.site(f"{side}_hand").xpos) - target)), 4)
                for side, target in self.hands.items()}


def run(seed: int = 0, duration: float | None = None, perturbations=(), out_dir=None, video=None, extra=None) -> dict:
    extra = extra or {}
    tx, ty = parse_target(extra.get("target"))
    heading = extra.get("heading")
    hands = {side: parse_point(extra.get(side), side) for side in SIDES}
    gait = extra.get("gait") or DEFAULT_GAIT
    if gait not in GAITS:
        raise ValueError(f"walk: --gait must be one of {sorted(GAITS)}, got {gait!r}")
    walk = WalkRun(seed, perturbations, params=GAITS[gait](), hands=hands,
                   payload_kg=0.0 if extra.get("unmodelled_load") else None)
    sim, walker = walk.sim, walk.walker
    x0, y0, _ = walk.world.start
    distance = float(np.hypot(tx - x0, ty - y0))
    if duration is None:
        duration = 10.0 + 3.0 * distance + (0.0 if heading is None else 3.0)
    episode = Episode("walk", sim, seed, duration, out_dir, video)
    walker.set_target(tx, ty, heading)
    arrived_at, path = None, 0.0
    x, y, _ = sim.pelvis_position().tolist()
    for _ in episode.progress():
        walk.step()
        if not episode.after_step():
            break
        x_new, y_new, _ = sim.pelvis_position().tolist()  # (plain floats: this runs every 2 ms step)
        path += math.hypot(x_new - x, y_new - y)
        x, y = x_new, y_new
        if walker.arrived and arrived_at is None:
            arrived_at = sim.time
        elif not walker.arrived:
            arrived_at = None
        if arrived_at is not None and sim.time - arrived_at >= SETTLE_TIME:
            break
    final = sim.pelvis_position()
    error = float(np.hypot(final[0] - tx, final[1] - ty))
    reached = arrived_at is not None and error <= SUCCESS_RADIUS
    time_to_target = arrived_at if reached else None
    _plot(walk, episode)
    return episode.summary(
        success=reached, target=[tx, ty], heading=heading, final_pelvis=[round(float(v), 4) for v in final],
        final_error_m=round(error, 4), final_heading_rad=round(walker.state.yaw, 4),
        time_to_target_s=None if time_to_target is None else round(time_to_target, 3),
        mean_speed_m_s=None if time_to_target is None else round(distance / time_to_target, 3),
        path_speed_m_s=None if time_to_target is None else round(path / time_to_target, 3),
        steps=walker.steps_taken, step_adjustments=walker.recoveries, early_touchdowns=walker.early_touchdowns,
        blocked_swings=walker.blocked_swings, hand_error_m=walk.hand_errors() if walk.hands else None,
        payload_known_kg=walk.payload_kg, gait=gait,
        joint_rate_hz=round(1.0 / sim.dt, 1), walker_rate_hz=round(1.0 / walker.p.period, 1))


def _plot(walk: WalkRun, episode: Episode) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not walk.trace:
        return
    a = np.array(walk.trace)
    t = a[:, 0]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for ax, i, name in ((axes[0], 1, "sagittal (x)"), (axes[1], 2, "lateral (y)")):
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
