"""Pinocchio's model of the same robot, read from the committed MJCF (kinematics and Jacobians for IK).

MuJoCo and Pinocchio order the configuration alike (free base, then the hinges in tree order) but write the base
quaternion differently: MuJoCo ``(w, x, y, z)``, Pinocchio ``(x, y, z, w)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_mjcf import MODEL_PATH


def load_pinocchio(path=MODEL_PATH) -> tuple[pin.Model, pin.Data]:
    """The Pinocchio model (free flyer + 23 hinges; sites and fixed links become frames) and its data."""
    model = pin.buildModelFromMJCF(str(path))
    return model, model.createData()


def pinocchio_configuration(qpos: np.ndarray) -> np.ndarray:
    """Convert a MuJoCo ``qpos`` of the robot to Pinocchio's ``q`` (same joint order, quaternion reordered)."""
    q = np.array(qpos, dtype=float, copy=True)
    w, x, y, z = qpos[3:7]
    q[3:7] = (x, y, z, w)
    return q


def joint_indices(model: pin.Model, joints) -> tuple[np.ndarray, np.ndarray]:
    """Indices of named hinge joints in Pinocchio's ``q`` and ``v``."""
    ids = []
    for name in joints:
        if not model.existJointName(name):
            raise KeyError(f"Pinocchio model has no joint {name!r}")
        ids.append(model.getJointId(name))
    return np.array([model.idx_qs[i] for i in ids], dtype=int), np.array([model.idx_vs[i] for i in ids], dtype=int)


def belief_configuration(model: pin.Model, joints, q_joints, pelvis_orientation=(1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """Pinocchio ``q`` from what the robot knows: joint angles and the pelvis IMU quaternion (w, x, y, z); the
    pelvis at the origin (joints not named stay at zero)."""
    q = pin.neutral(model)
    w, x, y, z = pelvis_orientation
    q[3:7] = (x, y, z, w)
    q[joint_indices(model, joints)[0]] = q_joints
    return q


def frame_positions(model: pin.Model, data: pin.Data, q: np.ndarray, frames: list[str]) -> dict[str, np.ndarray]:
    """World positions of named frames at configuration ``q`` (Pinocchio layout)."""
    pin.framesForwardKinematics(model, data, q)
    out = {}
    for name in frames:
        if not model.existFrame(name):
            raise KeyError(f"Pinocchio model has no frame {name!r}")
        out[name] = data.oMf[model.getFrameId(name)].translation.copy()
    return out
