"""Leg kinematics through Pinocchio: numerical inverse kinematics of both legs for a pelvis pose and two sole poses.

The solve is damped Gauss–Newton on the 6-D pose error of each sole frame, e = log₆(M⁻¹ M_d) in the sole's own
frame, with the leg's six joints as unknowns (the legs are independent given the pelvis):

    Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e,   q ← clip(q + Δq, limits).

Warm-started from the previous solution, two or three iterations per 25 Hz tick reach sub-millimetre accuracy.
The model is loaded once; no allocation-heavy work happens in the loop beyond Pinocchio's own calls.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from aihgm.body.pinocchio_model import load_pinocchio
from aihgm.components.locomotion.small_linalg import as_index, solve

_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED  # (the enum looked up once)
_LOCAL = pin.ReferenceFrame.LOCAL

LEG_JOINTS = ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
SIDES = ("left", "right")
STUMP_RADIUS = 0.055  # m, the shank capsule's radius: its end is a sphere about the ankle-pitch joint


def yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def plane_height(point, normal, x: float, y: float) -> float:
    """Height at (x, y) of the plane through ``point`` with ``normal``: z = z₀ − (n_x (x − x₀) + n_y (y − y₀)) / n_z."""
    return point[2] - (normal[0] * (x - point[0]) + normal[1] * (y - point[1])) / normal[2]


def quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    if type(q) is np.ndarray and q.dtype == np.float64:
        q = q.tolist()  # (plain floats: the same IEEE arithmetic as on float64 scalars, without their overhead)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _descends(model, joint: int, ancestor: int) -> bool:
    while joint > 0:
        joint = model.parents[joint]
        if joint == ancestor:
            return True
    return False


class RobotKinematics:
    """Pinocchio's model of the robot with a name map to the simulator's joint order (a missing joint stays 0)."""

    def __init__(self, joints: tuple[str, ...], payload_kg: float = 0.0):
        self.model, self.data = load_pinocchio()
        m = self.model
        if payload_kg:  # a known carried load, half a point mass at each hand site
            for side in SIDES:
                frame = m.frames[m.getFrameId(f"{side}_hand")]
                m.inertias[frame.parentJoint] += pin.Inertia.FromSphere(payload_kg / 2.0, 1e-3).se3Action(frame.placement)
            self.data = m.createData()
        self.joints = tuple(joints)
        self.q_index = np.array([m.joints[m.getJointId(n)].idx_q for n in joints])
        self.v_index = np.array([m.joints[m.getJointId(n)].idx_v for n in joints])
        self.sole = {s: m.getFrameId(f"{s}_sole_centre") for s in SIDES}
        self.leg_q = {s: np.array([m.joints[m.getJointId(s + j)].idx_q for j in LEG_JOINTS]) for s in SIDES}
        self.leg_v = {s: np.array([m.joints[m.getJointId(s + j)].idx_v for j in LEG_JOINTS]) for s in SIDES}
        self.lower, self.upper = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
        # leg joint -> position in the simulator's arrays (or -1 when missing, e.g. an amputated ankle)
        where = {n: i for i, n in enumerate(self.joints)}
        self.leg_in_sim = {s: np.array([where.get(s + j, -1) for j in LEG_JOINTS]) for s in SIDES}
        # an amputated foot (its ankle roll missing from the simulator): its mass leaves the model, and the shank
        # capsule's end, a sphere of STUMP_RADIUS about the ankle-pitch joint (frame "{side}_stump", on the shank),
        # touches the ground at its lowest point, STUMP_RADIUS straight below that centre (not on the shank's axis:
        # the shank leans ~0.5 rad, which puts the axis end 2.6 cm behind the real contact); an intact leg's contact
        # point is its sole centre
        self.amputated = tuple(s for s in SIDES if f"{s}AnkleRoll" not in where)
        self.stump = {}
        for s in self.amputated:
            roll = m.getJointId(f"{s}AnkleRoll")
            for j in range(1, m.njoints):
                if j == roll or _descends(m, j, roll):
                    m.inertias[j] = pin.Inertia.Zero()
            knee = m.getJointId(f"{s}KneePitch")
            end = m.jointPlacements[m.getJointId(f"{s}AnklePitch")].translation
            parent_frame = m.getFrameId(f"{s}KneePitchLink")
            self.stump[s] = m.addFrame(pin.Frame(f"{s}_stump", knee, parent_frame, pin.SE3(np.eye(3), end),
                                                 pin.FrameType.OP_FRAME))
        if self.amputated:
            self.data = m.createData()
        self.contact = {s: self.stump.get(s, self.sole[s]) for s in SIDES}
        self._below = np.array([0.0, 0.0, -STUMP_RADIUS])
        self.mass = float(pin.computeTotalMass(m))
        self.q = pin.neutral(m)

    def contact_point(self, data, side: str) -> np.ndarray:
        """World position of the leg's ground contact (frames placed in ``data``): its sole centre, or the stump
        sphere's lowest point."""
        p = data.oMf[self.contact[side]].translation
        return p + self._below if side in self.stump else p.copy()

    def contact_jacobian(self, data, side: str) -> np.ndarray:
        """3 × nv world-aligned Jacobian of the body point at the contact (Jacobians computed in ``data``): a rolling
        stump's material contact point moves as v_centre + ω × r, r = −STUMP_RADIUS ẑ."""
        J = pin.getFrameJacobian(self.model, data, self.contact[side], _LOCAL_WORLD_ALIGNED)
        if side not in self.stump:
            return J[:3]
        return J[:3] - pin.skew(self._below) @ J[3:]

    def configuration(self, pelvis_pos, pelvis_R, q_joints: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration from a pelvis pose and the simulator-ordered joint vector."""
        q = self.q if out is None else out
        q[:3] = pelvis_pos
        q[3:7] = pin.Quaternion(np.asarray(pelvis_R)).coeffs()  # x, y, z, w
        q[self.q_index] = q_joints
        return q

    def joints_of(self, q: np.ndarray) -> np.ndarray:
        return q[self.q_index].copy()


class LegIK:
    """Both legs' IK: sole poses (world) for a pelvis pose (world) → leg joint angles, warm-started."""

    def __init__(self, kin: RobotKinematics, damping: float = 1e-3, iterations: int = 3):
        self.kin, self.damping, self.iterations = kin, damping, iterations
        self.q = pin.neutral(kin.model)
        self.error = {s: np.inf for s in SIDES}
        self._damping_matrix = damping**2 * np.eye(6)  # λ²I
        # (each leg's coordinates as a slice where consecutive, and its limits)
        self._leg_q = {s: as_index(kin.leg_q[s]) for s in SIDES}
        self._limits = {s: (kin.lower[kin.leg_q[s]].copy(), kin.upper[kin.leg_q[s]].copy()) for s in SIDES}

    def seed(self, q_joints: np.ndarray) -> None:
        self.q[self.kin.q_index] = q_joints

    def solve(self, pelvis_pos, pelvis_R, soles: dict, q_joints: np.ndarray | None = None, iterations: int | None = None) -> np.ndarray:
        """Leg angles (in the simulator's joint order, other joints from ``q_joints`` or the last seed) reaching ``soles``.

        ``soles`` maps a side to ``(position (3,), rotation (3, 3))`` of that sole centre in the world frame; sides
        not in it keep their current angles.
        """
        kin, m, d, q = self.kin, self.kin.model, self.kin.data, self.q
        if q_joints is not None:
            legs = {s: q[kin.leg_q[s]].copy() for s in SIDES}
            q[kin.q_index] = q_joints
            for s in SIDES:  # keep the warm start of the legs
                q[kin.leg_q[s]] = legs[s]
        q[:3] = pelvis_pos
        q[3:7] = pin.Quaternion(np.asarray(pelvis_R)).coeffs()
        targets = {s: pin.SE3(np.asarray(R), np.asarray(p)) for s, (p, R) in soles.items()}
        for _ in range(self.iterations if iterations is None else iterations):
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            for s, M_d in targets.items():
                fid = kin.sole[s]
                e = pin.log6(d.oMf[fid].actInv(M_d)).vector
                self.error[s] = math.sqrt(e.dot(e))  # (np.linalg.norm's own arithmetic)
                J = pin.getFrameJacobian(m, d, fid, _LOCAL)[:, kin.leg_v[s]]
                dq = solve(J.T @ J + self._damping_matrix, J.T @ e)
                idx, (lower, upper) = self._leg_q[s], self._limits[s]
                q[idx] = np.minimum(np.maximum(q[idx] + dq, lower), upper)
        return q[kin.q_index].copy()

    def com(self) -> np.ndarray:
        """Centre of mass of the last solution (world frame)."""
        return pin.centerOfMass(self.kin.model, self.kin.data, self.q).copy()

    def sole_poses(self, q_full: np.ndarray | None = None) -> dict:
        kin = self.kin
        q = self.q if q_full is None else q_full
        pin.framesForwardKinematics(kin.model, kin.data, q)
        return {s: (kin.data.oMf[kin.sole[s]].translation.copy(), kin.data.oMf[kin.sole[s]].rotation.copy()) for s in SIDES}
