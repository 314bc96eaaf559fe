"""Swing-foot trajectories: a quintic in the horizontal plane that can be re-targeted mid-swing, and a lift profile.

Horizontal (and yaw): from the current reference state (p, ṗ, p̈) to the target with zero end velocity and
acceleration over the time left — re-solved every 25 Hz tick, so a step adjusted by the DCM feedback bends the
swing smoothly. Height: a fifth-order bump h(s) = 64 h_max s³ (1 − s)³, zero velocity at lift-off and touch-down,
plus an optional end depth (the foot reaches slightly below the expected ground so it lands on time).
"""

from __future__ import annotations

import numpy as np


def quintic(p0, v0, a0, p1, duration: float, t: float):
    """Position, velocity, acceleration at ``t`` of the quintic from (p0, v0, a0) to (p1, 0, 0) over ``duration``."""
    p0, v0, a0, p1 = (np.asarray(x, float) for x in (p0, v0, a0, p1))
    T = max(duration, 1e-6)
    t = min(max(t, 0.0), T)
    d = p1 - p0 - v0 * T - 0.5 * a0 * T**2
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    rhs = np.stack([d, -v0 - a0 * T, -a0 * np.ones_like(p0)])
    c = np.linalg.solve(A, rhs.reshape(3, -1)).reshape((3,) + p0.shape)
    c3, c4, c5 = c
    p = p0 + v0 * t + 0.5 * a0 * t**2 + c3 * t**3 + c4 * t**4 + c5 * t**5
    v = v0 + a0 * t + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
    a = a0 + 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
    return p, v, a


def lift_height(s: float, height: float) -> tuple[float, float]:
    """Height and its derivative with respect to the phase s ∈ [0, 1] of the swing bump."""
    s = min(max(s, 0.0), 1.0)
    return 64 * height * s**3 * (1 - s) ** 3, 64 * height * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2)


class SwingFoot:
    """A foot in the air: horizontal state (x, y, yaw) following re-targeted quintics, height from the lift profile."""

    def __init__(self, start_xyyaw, start_z: float, target_z: float, duration: float, height: float):
        self.p = np.array(start_xyyaw, float)
        self.v = np.zeros(3)
        self.a = np.zeros(3)
        self.z0, self.z1 = float(start_z), float(target_z)
        self.duration, self.height, self.t = float(duration), float(height), 0.0

    def advance(self, target_xyyaw, dt: float, target_z: float | None = None) -> np.ndarray:
        """Step the reference ``dt`` toward the (possibly moved) target; returns (x, y, z, yaw)."""
        if target_z is not None:
            self.z1 = float(target_z)
        left = self.duration - self.t
        if left > 1e-9:
            self.p, self.v, self.a = quintic(self.p, self.v, self.a, target_xyyaw, left, min(dt, left))
        self.t += dt
        return self.pose()

    def pose(self) -> np.ndarray:
        s = self.t / self.duration
        bump, _ = lift_height(s, self.height)
        z = self.z0 + (self.z1 - self.z0) * (3 * min(s, 1) ** 2 - 2 * min(s, 1) ** 3) + bump
        return np.array([self.p[0], self.p[1], z, self.p[2]])
