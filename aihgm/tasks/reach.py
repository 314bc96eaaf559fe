"""``aihgm run reach --right X,Y,Z --left X,Y,Z``: both hands reach and hold targets while the robot stands.

Stability level at 25 Hz (arms: minimum-jerk MPC + IK, gravity feedforward; legs and torso hold the nominal
stance), joint level at 500 Hz (belief, impedance reflex, actuator). Targets are palm positions in the pelvis frame
(x forward, y left, z up) by default; with ``--frame world`` they are converted once, when the reach starts, with
the pelvis pose the robot believes it has (its start place, leg kinematics and the IMU). IK and gravity
compensation use the torso joints' belief. The robot first stands for 0.5 s, then reaches. Success: both hands within 2 cm of their
targets within 3 s of the reach's start and held there to the end, without a fall. Writes ``reach.png`` (hand paths in Cartesian space and the arm joint angles, like the seed's
Fig. S5).
"""

from __future__ import annotations

import mujoco
import numpy as np

from aihgm.body.pinocchio_model import belief_configuration, frame_positions, load_pinocchio
from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.arm_ik import SIDES, TORSO_JOINTS
from aihgm.components.gravity import GravityCompensation
from aihgm.components.reaching import ArmReacher
from aihgm.levels.joint import JointLevel
from aihgm.sim.simulator import Simulator
from aihgm.tasks.episode import Episode
from aihgm.worlds import build_world

TOLERANCE_M, DEADLINE_S, REACH_TIME_S = 0.02, 3.0, 2.0
SETTLE_S = 0.5  # the robot stands (arms at nominal) before the reach starts; times below count from the reach's start
STABILITY_PERIOD = 20  # joint ticks per stability tick (500 Hz / 25 Hz)
_PINOCCHIO = load_pinocchio()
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


def _world_to_pelvis(sim: Simulator, joint_level: JointLevel, imu: np.ndarray, point: np.ndarray) -> np.ndarray:
    """A world point in the pelvis frame as the robot believes it: its start place on the map (``world.start``),
    its height above the soles from leg kinematics of the joint belief, its orientation from the pelvis IMU."""
    model, data = _PINOCCHIO
    q = belief_configuration(model, sim.joints, joint_level.q_hat, imu)
    soles = frame_positions(model, data, q, [f"{side}_sole_centre" for side in sim.sides])
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, imu)
    x, y, _ = sim.world.start
    pelvis = np.array([x, y, -min(p[2] for p in soles.values())])
    return rotation.reshape(3, 3).T @ (np.asarray(point, float) - pelvis)


def run(seed: int = 0, duration: float | None = None, perturbations=(), out_dir=None, video=None, extra=None) -> dict:
    extra = extra or {}
    given = {side: parse_point(extra.get(side), side) for side in SIDES}
    planner = extra.get("planner") or "mpc"
    in_world_frame = extra.get("frame", "pelvis") == "world"
    sim = Simulator(build_world("flat", list(perturbations)), seed=seed)
    duration = 5.0 if duration is None else duration
    if duration <= SETTLE_S + 0.2:
        raise ValueError(f"reach: --duration must exceed {SETTLE_S + 0.2} s (the robot first stands {SETTLE_S} s), got {duration}")
    episode = Episode("reach", sim, seed, duration, out_dir, video)
    joint_level = JointLevel.for_simulator(sim)
    gravity = GravityCompensation(sim.joints)
    reacher = ArmReacher(planner=planner)
    arm_index = np.array([sim.joints.index(n) for n in reacher.joints])
    torso_index = {n: sim.joints.index(n) for n in TORSO_JOINTS}
    targets = {}
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    feedforward = np.zeros(len(sim.joints))
    hands, joints_log, times = [], [], []
    for tick in episode.progress():
        q_measured, dq_measured = sim.sense_joints()
        if tick % STABILITY_PERIOD == 0 and joint_level.q_hat is not None:
            feedforward[arm_index] = gravity.torques(joint_level.q_hat, sim.sensor("pelvis_imu:orientation"))[arm_index]
            torso = {n: float(joint_level.q_hat[i]) for n, i in torso_index.items()}
            if sim.time >= SETTLE_S - 1e-9:
                if reacher.target is None:
                    imu = sim.sensor("pelvis_imu:orientation")
                    if in_world_frame:
                        given = {side: None if t is None else _world_to_pelvis(sim, joint_level, imu, t) for side, t in given.items()}
                    targets = {side: DEFAULT_TARGETS[side] if t is None else t for side, t in given.items()}
                    reacher.start(joint_level.q_hat[arm_index], targets, REACH_TIME_S, torso, now=sim.time)
                q_set[arm_index] = reacher.update(sim.time, torso)
                times.append(sim.time - SETTLE_S)
                hands.append(np.concatenate([true_pelvis_frame(sim, sim.data.site(f"{s}_hand").xpos) for s in SIDES]))
                joints_log.append(sim.joint_positions()[arm_index])
        sim.step(joint_level.step(q_measured, dq_measured, q_set, feedforward))
        if not episode.after_step():
            break
    if len(times) < 2:  # fell before the reach began
        return episode.summary(success=False, planner=planner)
    times, hands, joints_log = np.array(times), np.array(hands), np.array(joints_log)
    goal = np.concatenate([np.asarray(targets[s], float) for s in SIDES])
    errors = np.stack([np.linalg.norm(hands[:, :3] - goal[:3], axis=1), np.linalg.norm(hands[:, 3:] - goal[3:], axis=1)], axis=1)
    outside = np.where(~np.all(errors < TOLERANCE_M, axis=1))[0]
    first_held = 0 if len(outside) == 0 else outside[-1] + 1  # from here on, both hands stay within tolerance
    reached_at = float(times[first_held]) if first_held < len(times) else None
    solve = np.array(reacher.log.solve_ms[1:] or [0.0])
    target_ik = reacher.ik.solve({s: np.asarray(targets[s], float) for s in SIDES}, torso)
    summary = episode.summary(
        success=reached_at is not None and reached_at <= DEADLINE_S,
        planner=planner, targets_pelvis_frame={s: [round(float(v), 4) for v in targets[s]] for s in SIDES},
        target_reachable={s: bool(target_ik.error_m[s] < 1e-3) for s in SIDES},
        final_error_m={"right": round(float(errors[-1, 0]), 4), "left": round(float(errors[-1, 1]), 4)},
        reached_and_held_from_s=None if reached_at is None else round(reached_at, 3), reach_duration_s=REACH_TIME_S,
        peak_jerk_mps3={"measured": round(_peak_jerk(times, hands), 2),
                        "planned": round(_peak_jerk(np.array(reacher.log.times), np.array(reacher.log.planned)), 2)},
        mpc_solve_ms={"median": round(float(np.median(solve)), 4), "p99": round(float(np.percentile(solve, 99)), 4),
                      "max": round(float(solve.max()), 4)},
        ik_max_residual_m=round(float(max(reacher.log.ik_error_m)), 6),
    )
    _plot(episode.out, times, hands, goal, joints_log, reacher.joints, planner)
    return summary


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
