"""Whole-body inverse kinematics with the real centre of mass (Pinocchio, free-flyer pose among the unknowns).

Unknowns: the floating base's 6 velocities and the legs' joints (arms and torso are held at their set points, so
their mass enters the CoM but they do not move for it). Tasks, stacked into one square-ish least-squares problem:

* each foot: the 6-D pose error of its sole frame, e = log₆(M⁻¹ M_d), in the sole's own frame (J: LOCAL);
* the whole-body CoM's horizontal position (J: Pinocchio's CoM Jacobian);
* the pelvis height and orientation (the free flyer's own coordinates).

Damped Gauss–Newton, Δv = (JᵀWJ + λ²I)⁻¹ JᵀW e, q ← q ⊕ Δv with the legs clipped at their limits, warm-started
from the last solution: two iterations per 25 Hz tick keep the error below a millimetre on a walking gait.
A foot left out of ``soles`` (deliberately free) keeps its joint angles. An amputated leg's contact is a point (the
stump, :attr:`RobotKinematics.stump`): its task is the 3-D position of that point (the stump sphere's lowest point; world-aligned Jacobian of its centre), solved
with the hip roll, hip pitch and knee only (its hip yaw and the massless ankle keep their angles).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from aihgm.components.locomotion.leg_ik import SIDES, RobotKinematics
from aihgm.components.locomotion.small_linalg import as_index, solve

_LOCAL = pin.ReferenceFrame.LOCAL
_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _scaled(w, x):
    """w x; x itself for w = 1 (x · 1 = x exactly)."""
    return x if w == 1.0 else w * x


class WholeBodyIK:
    def __init__(self, kin: RobotKinematics, damping: float = 1e-3, iterations: int = 2, weights=None,
                 sides=SIDES):
        self.kin, self.damping, self.iterations = kin, damping, iterations
        self.sides = tuple(sides)
        m = kin.model
        self.q = pin.neutral(m)
        legs = np.concatenate([kin.leg_v[s][1:4] if s in kin.stump else kin.leg_v[s] for s in self.sides])
        self.cols = np.concatenate([np.arange(6), legs])  # velocity columns solved for
        self.leg_q = np.concatenate([kin.leg_q[s] for s in self.sides])
        w = dict(foot=1.0, com=1.0, height=1.0, attitude=1.0)
        w.update(weights or {})
        self.w = w
        self.error = np.inf
        self.com_error = np.inf
        self._damping_matrix = damping**2 * np.eye(len(self.cols))  # λ²I
        self._attitude_rows = np.zeros((3, len(self.cols)))  # d(attitude)/dv: the free flyer's angular velocity
        self._attitude_rows[:, 3:6] = np.eye(3)
        # (the solve's constants: its columns and leg coordinates as slices where consecutive, the legs' limits,
        # the step dv's buffer (zero off the solved columns), the stacked task's buffers per row count)
        self._cols = as_index(self.cols)
        self._leg_q = as_index(self.leg_q)
        self._lower, self._upper = kin.lower[self.leg_q].copy(), kin.upper[self.leg_q].copy()
        self._dv = np.zeros(kin.model.nv)
        self._buffers: dict = {}
        self._fixed = (None, None)

    def seed(self, pelvis_pos, pelvis_R, q_joints: np.ndarray) -> None:
        self.kin.configuration(pelvis_pos, pelvis_R, q_joints, out=self.q)

    def solve(self, com_xy, pelvis_z: float, pelvis_R, soles: dict, q_fixed: np.ndarray, fixed_idx,
              iterations: int | None = None) -> np.ndarray:
        """Joint angles (simulator order) putting the CoM at ``com_xy``, the pelvis at height ``pelvis_z`` with
        attitude ``pelvis_R`` and each sole of ``soles`` (side → (position, rotation)) at its pose.

        ``q_fixed`` (simulator order) gives the angles of the joints at ``fixed_idx`` (arms, torso), imposed as is.
        """
        kin, m, d, q = self.kin, self.kin.model, self.kin.data, self.q
        if self._fixed[0] is not fixed_idx:
            self._fixed = (fixed_idx, kin.q_index[fixed_idx])
        q[self._fixed[1]] = q_fixed[fixed_idx]
        targets = {s: pin.SE3(np.asarray(R), np.asarray(p)) for s, (p, R) in soles.items()}
        R_d = np.asarray(pelvis_R)
        com_xy = np.asarray(com_xy)
        cols, stump = self._cols, kin.stump
        wf, wc, wh, wa = (np.sqrt(self.w[k]) for k in ("foot", "com", "height", "attitude"))
        # the stacked task (rows: the soles in ``soles``' order, 3 or 6 each, the CoM's 2, the height, the attitude's
        # 3), filled in place: the same numbers as stacking the blocks
        rows = sum(3 if s in stump else 6 for s in targets) + 6
        if rows not in self._buffers:
            self._buffers[rows] = (np.zeros((rows, len(self.cols))), np.zeros(rows))
        J, e = self._buffers[rows]
        J[-3:] = wa * self._attitude_rows
        J[-4] = 0.0
        dv = self._dv
        for _ in range(self.iterations if iterations is None else iterations):
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            Jc = pin.jacobianCenterOfMass(m, d, False)  # (on the joint Jacobians just computed: the same numbers)
            r = 0
            for s, M_d in targets.items():
                if s in stump:
                    e[r:r + 3] = _scaled(wf, M_d.translation - kin.contact_point(d, s))
                    J[r:r + 3] = _scaled(wf, pin.getFrameJacobian(m, d, stump[s], _LOCAL_WORLD_ALIGNED)[:3, cols])
                    r += 3
                    continue
                e[r:r + 6] = _scaled(wf, pin.log6(d.oMf[kin.sole[s]].actInv(M_d)).vector)
                J[r:r + 6] = _scaled(wf, pin.getFrameJacobian(m, d, kin.sole[s], _LOCAL)[:, cols])
                r += 6
            e[r:r + 2] = _scaled(wc, com_xy - d.com[0][:2])
            J[r:r + 2] = _scaled(wc, Jc[:2, cols])
            R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()  # Pinocchio stores x, y, z, w
            e[r + 2] = wh * (pelvis_z - q[2])
            J[r + 2, :3] = wh * R[2]  # d(z)/dv_lin, v_lin in the pelvis frame
            e[r + 3:] = _scaled(wa, pin.log3(R.T @ R_d))
            self.error = math.sqrt(e.dot(e))  # (np.linalg.norm's own arithmetic)
            dv[cols] = solve(J.T @ J + self._damping_matrix, J.T @ e)
            q[:] = pin.integrate(m, q, dv)
            q[self._leg_q] = np.minimum(np.maximum(q[self._leg_q], self._lower), self._upper)
        c = com_xy - pin.centerOfMass(m, d, q, False)[:2]
        self.com_error = math.sqrt(c.dot(c))
        return q[kin.q_index].copy()

    @property
    def pelvis(self) -> tuple[np.ndarray, np.ndarray]:
        q = self.q
        return q[:3].copy(), pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
