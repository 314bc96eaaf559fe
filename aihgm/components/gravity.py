r"""Gravity compensation from the robot's own belief: :math:`\tau_{ff} = g(\hat q)` (Pinocchio RNEA at rest).

The configuration is what the robot knows: joint angles from the joint-level belief and the pelvis orientation from
its IMU (the pelvis position does not change gravity torques). Sent down with the set points as a feedforward.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aihgm.body.pinocchio_model import load_pinocchio


class GravityCompensation:
    def __init__(self, joints: tuple[str, ...]):
        self.model, self.data = load_pinocchio()
        self.joints = tuple(joints)
        self._iq = np.array([self.model.idx_qs[self.model.getJointId(n)] for n in self.joints])
        self._iv = np.array([self.model.idx_vs[self.model.getJointId(n)] for n in self.joints])
        self._q = pin.neutral(self.model)

    def torques(self, q_hat: np.ndarray, pelvis_orientation: np.ndarray) -> np.ndarray:
        """Joint torques that hold the robot's links against gravity (``joints`` order).

        ``pelvis_orientation`` is the IMU quaternion (w, x, y, z).
        """
        w, x, y, z = pelvis_orientation
        self._q[3:7] = (x, y, z, w)
        self._q[self._iq] = q_hat
        return pin.computeGeneralizedGravity(self.model, self.data, self._q)[self._iv].copy()
