"""``aihgm run reach --right X,Y,Z --left X,Y,Z``: both hands reach and hold targets while the robot stands.

A configuration of the one runner (:mod:`aihgm.robot.runner`): the stability level's ``arms`` component is the
minimum-jerk MPC with hand IK; its ``legs`` are the walker standing where the robot starts, whose DCM feedback keeps
the centre of mass over the feet as the arms move it (a fixed posture tips over a forward reach) and whose
whole-body feedforward carries the arms' weight; the joint level (belief, impedance reflex) runs at 500 Hz.

Targets are palm positions in the pelvis frame (x forward, y left, z up) by default; with ``--frame world`` they are
converted once, when the reach starts, with the pelvis pose the stability level believes in (leg odometry and the
IMU). A target outside the arm's reachable workspace (multi-start IK, :meth:`HandIK.residuals`) is refused before
the run. IK uses the joint-state belief. The robot first stands for 0.5 s, then reaches. Success: both hands within
2 cm of their targets within 3 s of the reach's start and held there to the end, without a fall. Writes
``reach.png`` (hand paths in Cartesian space and the arm joint angles, like the seed's Fig. S5).
"""

from __future__ import annotations

import numpy as np

from aihgm.components.arm_ik import SIDES, TORSO_JOINTS
from aihgm.components.reaching import ArmReacher
from aihgm.robot.runner import Task
from aihgm.sim.simulator import Simulator
from aihgm.tasks.stand import standing_walker, walker_command

TOLERANCE_M, DEADLINE_S, REACH_TIME_S = 0.02, 3.0, 2.0
REACHABLE_M = 0.005  # a target the arm's IK cannot bring the palm this close to is refused before the run
SETTLE_S = 0.5  # the robot stands (arms at nominal) before the reach starts; times below count from the reach's start
DEFAULT_TARGETS = {"right": (0.45, -0.25, 0.05), "left": (0.45, 0.25, 0.05)}


def parse_point(text: str | None, name: str) -> np.ndarray | None:
    if text is None:
        return None
    try:
        point = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(f"--{name} must be X,Y,Z in metres, got {text!r}") from None
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ValueError(f"--{name} must be three finite numbers X,Y,Z, got {text!r}")
    return point


def true_pelvis_frame(sim: Simulator, point: np.ndarray) -> np.ndarray:
    """Ground truth, for the summary's measurements only."""
    pelvis = sim.model.body("pelvis").id
    return sim.data.xmat[pelvis].reshape(3, 3).T @ (point - sim.data.xpos[pelvis])


def refuse_unreachable(ik, targets: dict, frame: str = "pelvis", given: dict | None = None) -> None:
    """Refuse, before a run, a palm target (pelvis frame) outside the arm's reachable workspace with the torso upright
    (:meth:`HandIK.residuals`), naming the option as given (``given``, in ``frame``) and the distance."""
    if not targets:
        return
    for side, residual in ik.residuals(targets).items():
        if residual > REACHABLE_M:
            point = ",".join(f"{v:g}" for v in (given or targets)[side])
            raise ValueError(f"--{side} {point}: outside the {side} arm's reachable workspace ({frame} frame, torso "
                             f"upright): the nearest the palm can get is {residual:.3f} m away")


class Reach(Task):
    """Both palms to ``right`` / ``left`` (X, Y, Z; None: the default target) after standing ``SETTLE_S``."""

    name, command, default_duration = "reach", "reach", 5.0

    def __init__(self, right=None, left=None, frame: str = "pelvis", planner: str = "mpc"):
        self.given = {"right": right, "left": left}
        self.frame, self.planner = frame, planner
        self.targets: dict = {}
        self.hands, self.times, self.arm_joints = [], [], []
        self.torso = {n: 0.0 for n in TORSO_JOINTS}

    def setup(self, sim, kinematics, estimator):
        self.sim = sim
        self.walker = standing_walker(sim, estimator, carrying=True)  # (its DCM feedback: the arms move the CoM)
        self.reacher = ArmReacher(dt=self.walker.p.period, planner=self.planner)
        self.arm_index = np.array([sim.joints.index(n) for n in self.reacher.joints])
        self.torso_index = {n: sim.joints.index(n) for n in TORSO_JOINTS}
        self._check_reachable(sim)

    def _check_reachable(self, sim) -> None:
        """A world-frame target is judged from the pose the robot starts in."""
        given = {s: np.asarray(p, float) for s, p in self.given.items() if p is not None}
        if self.frame == "world":
            given = {s: true_pelvis_frame(sim, p) for s, p in given.items()}
        refuse_unreachable(self.reacher.ik, given, self.frame, self.given)

    def arms(self, prop, st, time):
        if time < SETTLE_S - 1e-9:
            return None
        torso = self.torso = {n: float(prop.q[i]) for n, i in self.torso_index.items()}
        if self.reacher.target is None:
            given = self.given
            if self.frame == "world":  # the pelvis pose the stability level believes in
                given = {s: None if p is None else st.R.T @ (np.asarray(p, float) - st.pelvis) for s, p in given.items()}
            self.targets = {s: DEFAULT_TARGETS[s] if p is None else p for s, p in given.items()}
            self.reacher.start(prop.q[self.arm_index], self.targets, REACH_TIME_S, torso, now=time)
        return self.reacher.update(time, torso)

    def expected_contact(self):
        return self.walker.expected_contact()

    def legs(self, prop, st, first, arms, time):
        walker = self.walker
        if arms is not None:
            walker.set_arms(dict(zip(self.reacher.joints, arms)))
            self.times.append(time - SETTLE_S)  # (ground truth of the hands, for the summary only)
            self.hands.append(np.concatenate([true_pelvis_frame(self.sim, self.sim.data.site(f"{s}_hand").xpos)
                                              for s in SIDES]))
            self.arm_joints.append(self.sim.joint_positions()[self.arm_index])
        return walker_command(walker, prop, st, first)

    def finish(self, sim, episode):
        if len(self.times) < 2:  # fell before the reach began
            return False, {"planner": self.planner}
        times, hands = np.array(self.times), np.array(self.hands)
        reacher, targets = self.reacher, self.targets
        goal = np.concatenate([np.asarray(targets[s], float) for s in SIDES])
        errors = np.stack([np.linalg.norm(hands[:, :3] - goal[:3], axis=1),
                           np.linalg.norm(hands[:, 3:] - goal[3:], axis=1)], axis=1)
        outside = np.where(~np.all(errors < TOLERANCE_M, axis=1))[0]
        first_held = 0 if len(outside) == 0 else outside[-1] + 1  # from here on, both hands stay within tolerance
        reached_at = float(times[first_held]) if first_held < len(times) else None
        solve = np.array(reacher.log.solve_ms[1:] or [0.0])
        residuals = reacher.ik.residuals({s: np.asarray(targets[s], float) for s in SIDES}, self.torso)
        _plot(episode.out, times, hands, goal, np.array(self.arm_joints), reacher.joints, self.planner)
        return reached_at is not None and reached_at <= DEADLINE_S, dict(
            planner=self.planner, targets_pelvis_frame={s: [round(float(v), 4) for v in targets[s]] for s in SIDES},
            target_reachable={s: bool(residuals[s] < REACHABLE_M) for s in SIDES},
            final_error_m={"right": round(float(errors[-1, 0]), 4), "left": round(float(errors[-1, 1]), 4)},
            reached_and_held_from_s=None if reached_at is None else round(reached_at, 3), reach_duration_s=REACH_TIME_S,
            peak_jerk_mps3={"measured": round(_peak_jerk(times, hands), 2),
                            "planned": round(_peak_jerk(np.array(reacher.log.times), np.array(reacher.log.planned)), 2)},
            mpc_solve_ms={"median": round(float(np.median(solve)), 4), "p99": round(float(np.percentile(solve, 99)), 4),
                          "max": round(float(solve.max()), 4)},
            ik_max_residual_m=round(float(max(reacher.log.ik_error_m)), 6))


def _peak_jerk(times: np.ndarray, positions: np.ndarray) -> float:
    """Largest norm of the third finite difference of a hand path sampled at 25 Hz (per hand, m/s³)."""
    if len(times) < 4:
        return 0.0
    dt = np.diff(times).mean()
    jerk = np.diff(positions, n=3, axis=0) / dt**3
    return float(max(np.linalg.norm(jerk[:, :3], axis=1).max(), np.linalg.norm(jerk[:, 3:], axis=1).max()))


def _plot(out, times, hands, goal, joints, joint_names, planner) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 4))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for k, (side, colour) in enumerate((("right", "tab:red"), ("left", "tab:blue"))):
        path = hands[:, 3 * k:3 * k + 3]
        ax.plot(*path.T, color=colour, label=f"{side} hand")
        ax.scatter(*goal[3 * k:3 * k + 3], color=colour, marker="x", s=60)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title=f"hand paths, pelvis frame ({planner})")
    ax.legend()
    ax2 = fig.add_subplot(1, 2, 2)
    for k, name in enumerate(joint_names):
        ax2.plot(times, joints[:, k], label=name, ls="-" if name.startswith("right") else "--")
    ax2.set(xlabel="time (s)", ylabel="joint angle (rad)", title="arm joints")
    ax2.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "reach.png", dpi=100)
    plt.close(fig)


def add_arguments(parser) -> None:
    parser.add_argument("--right", default=None, help="right palm target X,Y,Z (m, pelvis frame; default 0.45,-0.25,0.05)")
    parser.add_argument("--left", default=None, help="left palm target X,Y,Z (m, pelvis frame; default 0.45,0.25,0.05)")
    parser.add_argument("--frame", default="pelvis", choices=["pelvis", "world"], help="frame of the targets")
    parser.add_argument("--planner", default="mpc", choices=["mpc", "direct"],
                        help="minimum-jerk MPC (default) or the target sent straight to IK (baseline)")


def from_options(options: dict) -> Reach:
    return Reach(parse_point(options.get("right"), "right"), parse_point(options.get("left"), "left"),
                 options.get("frame") or "pelvis", options.get("planner") or "mpc")
