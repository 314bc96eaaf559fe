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


def frame_positions(model: pin.Model, data: pin.Data, q: np.ndarray, frames: list[str]) -> dict[str, np.ndarray]:
    """World positions of named frames at configuration ``q`` (Pinocchio layout)."""
    pin.framesForwardKinematics(model, data, q)
    out = {}
    for name in frames:
        if not model.existFrame(name):
            raise KeyError(f"Pinocchio model has no frame {name!r}")
        out[name] = data.oMf[model.getFrameId(name)].translation.copy()
    return out
