"""Joint impedance: the reflex arc of the joint level (500 Hz).

    τ_d = K_p (q_d − q̂) − K_d q̂̇,   clipped at the effort limits,

the seed paper's low-level controller (Methods, "Low-level Joint Control"). Read as active inference it is the
gradient of the precision-weighted proprioceptive prediction error ½ K_p (q_d − q̂)² with respect to torque, so
the stiffness K_p plays the role of a precision.

Gains per joint group. Arms: the stiffness of the paper's released code (shoulder pitch/roll 1089, shoulder yaw 372,
elbow 1000 N·m/rad) with damping re-tuned to a damping ratio ζ ≈ 0.8, K_d = 2ζ√(K_p M_ii), from the joint-space
inertia M_ii of our model at the nominal pose (Pinocchio CRBA: 1.30, 1.36, 0.14, 0.16 kg·m²), shoulder pitch raised
further to 80 after measuring its step response on the standing robot (the body's sway adds to its inertia) —
the paper's K_d (10.9, 10.9, 1, 2) leaves the arms ringing (ζ ≈ 0.15). Legs and torso: K_p = 10·effort, K_d = 0.1·effort
(the paper's learning rule for K_p; its hand-tuned leg gains — hip pitch 1000/5, knee 1000/10 — let the knees of
our model give way under the 137 kg body: measured, the robot sits down and falls after 3.3 s). K_d is half the
paper's learning rule (0.2·effort) to keep the explicit 2 ms loop well damped on a swinging foot (≈ 0.07 kg·m²).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aihgm.body.valkyrie_table import JOINTS
from aihgm.messages.gaussian import reflex_torque

# Arm gains (K_p N·m/rad, K_d N·m·s/rad) by joint-name suffix: the paper's K_p, K_d for ζ ≈ 0.8.
ARM_GAINS = {"ShoulderPitch": (1089.0, 80.0), "ShoulderRoll": (1089.0, 62.0), "ShoulderYaw": (372.0, 11.5), "ElbowPitch": (1000.0, 20.5)}
STIFFNESS_PER_EFFORT, DAMPING_PER_EFFORT = 10.0, 0.1  # legs and torso, per N·m of effort limit


@dataclass(frozen=True)
class ImpedanceGains:
    joints: tuple[str, ...]
    kp: np.ndarray
    kd: np.ndarray

    def scaled(self, stiffness: float = 1.0, damping: float = 1.0) -> "ImpedanceGains":
        return ImpedanceGains(self.joints, self.kp * stiffness, self.kd * damping)


def default_gains(joints: tuple[str, ...]) -> ImpedanceGains:
    """Per-joint gains for the named joints (see the module docstring for where each comes from)."""
    effort = {j.name: j.effort for j in JOINTS}
    kp, kd = [], []
    for name in joints:
        if name not in effort:
            raise KeyError(f"unknown joint {name!r}")
        suffix = name.removeprefix("left").removeprefix("right")
        p, d = ARM_GAINS.get(suffix, (STIFFNESS_PER_EFFORT * effort[name], DAMPING_PER_EFFORT * effort[name]))
        kp.append(p), kd.append(d)
    return ImpedanceGains(tuple(joints), np.array(kp), np.array(kd))


def impedance_torque(q_set: np.ndarray, q_hat: np.ndarray, dq_hat: np.ndarray, kp: np.ndarray, kd: np.ndarray,
                     effort: np.ndarray) -> np.ndarray:
    """τ = clip(K_p (q_d − q̂) − K_d q̂̇, −τ_max, τ_max): :func:`aihgm.messages.gaussian.reflex_torque` in the
    argument order of a set point and a joint-state belief (NumPy or JAX arrays)."""
    return reflex_torque(q_hat, dq_hat, q_set, kp, kd, effort)
