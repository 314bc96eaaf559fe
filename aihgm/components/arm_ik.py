r"""Inverse kinematics of the hands (Pinocchio): palm positions in the pelvis frame → the 8 arm joints.

Damped least squares with joint limits, per iteration

.. math::

    \Delta q = J^\top (J J^\top + \lambda^2 I)^{-1} e + (I - J^+ J)\,k_0 (q_0 - q),\qquad
    q \leftarrow \operatorname{clip}(q + \Delta q,\ q_{lo}, q_{hi}),

with ``e`` the hand position errors, ``λ`` the damping that keeps steps bounded near singularities (Nakamura &
Hanafusa 1986; Wampler 1986) and a pull towards the nominal posture ``q0`` projected on the null space of the
hand task (``J^+`` the Moore–Penrose pseudo-inverse), which resolves each arm's one redundant degree of freedom. Clipping is a projection onto the joint box, so limits hold at every iterate.
An unreachable target yields the nearest configuration the iteration finds and ``reachable = False``.

**The reachable workspace** (:meth:`HandIK.residuals`) is judged by the kinematics, not a box: the same iteration from
the nominal posture and from ``WORKSPACE_STARTS`` spread over the joint box (a fixed Halton set, so the answer is
reproducible), keeping each hand's smallest remaining error. A target whose residual exceeds a few millimetres lies
outside what the arm, within its joint limits and with the torso where it is, can reach.

The pelvis is the root frame (free flyer at identity); the torso joints are inputs (the current belief) unless
``use_torso_yaw`` lets the solver move torso yaw too (the conveyor task).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aihgm.body.pinocchio_model import joint_indices, load_pinocchio
from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE

SIDES = ("right", "left")
WORKSPACE_STARTS = 12  # joint-box starts, besides the nominal posture, of the workspace check
ARM_JOINTS = {side: tuple(f"{side}{j}" for j in ("ShoulderPitch", "ShoulderRoll", "ShoulderYaw", "ElbowPitch")) for side in SIDES}
TORSO_JOINTS = ("torsoYaw", "torsoPitch", "torsoRoll")


@dataclass(frozen=True)
class IKResult:
    joints: tuple[str, ...]
    q: np.ndarray  # solution, ``joints`` order
    error_m: dict[str, float]  # remaining hand position error per side
    reachable: bool
    iterations: int


class HandIK:
    """Position IK for both palms; ``solve(targets, torso, q_start)`` with targets in the pelvis frame."""

    def __init__(self, use_torso_yaw: bool = False, damping: float = 0.02, posture_gain: float = 0.05,
                 tolerance: float = 1e-4, max_iterations: int = 100, max_step: float = 0.2):
        self.model, self.data = load_pinocchio()
        self.joints: tuple[str, ...] = (("torsoYaw",) if use_torso_yaw else ()) + ARM_JOINTS["right"] + ARM_JOINTS["left"]
        self._iq, self._iv = joint_indices(self.model, self.joints)
        self._torso_q = dict(zip(TORSO_JOINTS, joint_indices(self.model, TORSO_JOINTS)[0]))
        limits = {j.name: (j.lower, j.upper) for j in JOINTS}
        self.lower = np.array([limits[n][0] for n in self.joints])
        self.upper = np.array([limits[n][1] for n in self.joints])
        self.nominal = np.array([NOMINAL_POSE[n] for n in self.joints])
        self._frames = {side: self.model.getFrameId(f"{side}_hand") for side in SIDES}
        if max_iterations < 1 or damping < 0 or tolerance <= 0 or max_step <= 0:
            raise ValueError("HandIK needs max_iterations >= 1, damping >= 0, tolerance > 0 and max_step > 0")
        self.damping, self.posture_gain, self.tolerance = damping, posture_gain, tolerance
        self.max_iterations, self.max_step = max_iterations, max_step
        self._q = pin.neutral(self.model)  # pelvis at the origin with identity orientation

    def _configure(self, q_joints: np.ndarray, torso: dict[str, float] | None) -> np.ndarray:
        q = self._q.copy()
        for name, value in (torso or {}).items():
            if name not in self._torso_q:
                raise KeyError(f"unknown torso joint {name!r}; known: {', '.join(TORSO_JOINTS)}")
            q[self._torso_q[name]] = value
        q[self._iq] = q_joints
        return q

    def hand_positions(self, q_joints: np.ndarray, torso: dict[str, float] | None = None) -> dict[str, np.ndarray]:
        """Forward kinematics: palm positions in the pelvis frame."""
        q = self._configure(np.asarray(q_joints, float), torso)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {side: self.data.oMf[f].translation.copy() for side, f in self._frames.items()}

    def solve(self, targets: dict[str, np.ndarray], torso: dict[str, float] | None = None,
              q_start: np.ndarray | None = None) -> IKResult:
        if not targets:
            raise ValueError("solve needs at least one hand target ('right' and/or 'left')")
        unknown = set(targets) - set(SIDES)
        if unknown:
            raise KeyError(f"unknown hand(s) {sorted(unknown)}; use 'right' and/or 'left'")
        goal = {}
        for side, target in targets.items():
            target = np.asarray(target, dtype=float)
            if target.shape != (3,) or not np.all(np.isfinite(target)):
                raise ValueError(f"{side} hand target must be 3 finite numbers (x, y, z in metres), got {target!r}")
            goal[side] = target
        q_joints = np.clip(self.nominal if q_start is None else np.asarray(q_start, float), self.lower, self.upper)
        n = len(self.joints)
        for iteration in range(1, self.max_iterations + 1):
            q = self._configure(q_joints, torso)
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            errors, rows = [], []
            for side, target in goal.items():
                frame = self._frames[side]
                errors.append(target - self.data.oMf[frame].translation)
                jac = pin.getFrameJacobian(self.model, self.data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                rows.append(jac[:3, self._iv])
            e, J = np.concatenate(errors), np.vstack(rows)
            if np.abs(e).max() < self.tolerance:
                break
            step = J.T @ np.linalg.solve(J @ J.T + self.damping**2 * np.eye(len(e)), e)
            step += (np.eye(n) - np.linalg.pinv(J) @ J) @ (self.posture_gain * (self.nominal - q_joints))
            scale = max(1.0, np.abs(step).max() / self.max_step)
            q_joints = np.clip(q_joints + step / scale, self.lower, self.upper)
        final = self.hand_positions(q_joints, torso)
        error = {side: float(np.linalg.norm(goal[side] - final[side])) for side in goal}
        return IKResult(self.joints, q_joints, error, bool(max(error.values()) < 1e-3), iteration)

    def residuals(self, targets: dict[str, np.ndarray], torso: dict[str, float] | None = None) -> dict[str, float]:
        """Per hand, the smallest palm position error (m) the IK reaches from the nominal posture and from
        ``WORKSPACE_STARTS`` starts spread over the joint box: about zero inside the arm's reachable workspace, the
        distance to its boundary outside it."""
        best = {side: np.inf for side in targets}
        for q_start in (self.nominal, *_halton_box(self.lower, self.upper, WORKSPACE_STARTS)):
            result = self.solve(targets, torso, q_start)
            best = {side: min(best[side], result.error_m[side]) for side in targets}
            if max(best.values()) < self.tolerance:
                break
        return best


def _halton_box(lower: np.ndarray, upper: np.ndarray, count: int) -> np.ndarray:
    """``count`` points of the Halton sequence (Halton 1960) scaled to the box ``[lower, upper]``."""
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37][:len(lower)]
    points = np.empty((count, len(lower)))
    for k in range(count):
        for d, base in enumerate(primes):
            f, r, i = 1.0, 0.0, k + 1
            while i:
                f /= base
                r += f * (i % base)
                i //= base
            points[k, d] = r
    return lower + points * (upper - lower)
