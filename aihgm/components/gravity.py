r"""Gravity compensation from the robot's own belief: :math:`\tau_{ff} = g(\hat q)` (Pinocchio RNEA at rest).

The configuration is what the robot knows: joint angles from the joint-level belief and the pelvis orientation from
its IMU (the pelvis position does not change gravity torques). Sent down with the set points as a feedforward.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aihgm.body.pinocchio_model import belief_configuration, joint_indices, load_pinocchio


class GravityCompensation:
    def __init__(self, joints: tuple[str, ...]):
        self.model, self.data = load_pinocchio()
        self.joints = tuple(joints)
        self._iv = joint_indices(self.model, self.joints)[1]

    def torques(self, q_hat: np.ndarray, pelvis_orientation: np.ndarray) -> np.ndarray:
        """Joint torques that hold the robot's links against gravity (``joints`` order).

        ``pelvis_orientation`` is the IMU quaternion (w, x, y, z).
        """
        q = belief_configuration(self.model, self.joints, q_hat, pelvis_orientation)
        return pin.computeGeneralizedGravity(self.model, self.data, q)[self._iv].copy()
