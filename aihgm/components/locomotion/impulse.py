"""The external-impulse observer: what pushed the robot from outside, from its momentum and its feet's F/T.

Newton for the whole robot, m c̈ = F_ground + F_ext: over a window the momentum change that the measured ground
reaction does not explain came from outside. The gait's own sway (its phase-locked DCM tracking error) is explained
by the ground reaction and reads near zero; a push does not.
"""

from __future__ import annotations

from collections import deque

import numpy as np


def external_impulse(mass: float, velocities, forces, dt: float) -> np.ndarray:
    """The horizontal impulse from outside the robot over a window of ticks ``dt`` apart.

    J_ext = m (ċ(t_n) − ċ(t₀)) − ∫ F_ground dt over [t₀, t_n], the integral by the trapezoid rule over the sampled
    forces. ``velocities`` (CoM, estimated) and ``forces`` (ground reaction on the robot) are the window's samples,
    oldest first.
    """
    v, f = np.asarray(velocities, float), np.asarray(forces, float)
    return mass * (v[-1] - v[0]) - dt * (f[1:-1].sum(0) + 0.5 * (f[0] + f[-1]))


class ImpulseObserver:
    """:func:`external_impulse` over the last ``window`` s, sampled every ``dt``; a push is an impulse above
    ``threshold`` N·s. ``growing(t, wait)``: the push grew in the last update and was first seen at most ``wait`` ago."""

    def __init__(self, mass: float, dt: float, window: float, threshold: float):
        self.mass, self.dt, self.window, self.threshold = mass, dt, window, threshold
        self._log = deque(maxlen=max(1, int(round(window / dt))) + 1)  # (ċ_xy, ground reaction F_xy)
        self.impulse = np.zeros(2)  # N·s, the last estimate
        self._grew = False
        self._last = -np.inf  # s, when an impulse above the threshold was last seen
        self._first = -np.inf  # s, when the current one was first seen
        self._size = (None, 0.0)

    def update(self, t: float, com_velocity, ground_force) -> None:
        self._log.append((np.array(com_velocity[:2], float), np.array(ground_force[:2], float)))
        if len(self._log) < self._log.maxlen:
            return
        # (the last update's size, kept: the same number as recomputing it)
        before = self._size[1] if self._size[0] is self.impulse else np.hypot(*self.impulse)
        self.impulse = external_impulse(self.mass, [v for v, _ in self._log], [f for _, f in self._log], self.dt)
        size = np.hypot(*self.impulse)
        self._size = (self.impulse, size)
        self._grew = size > self.threshold and size > before
        if size > self.threshold:
            if t - self._last > self.window:
                self._first = t
            self._last = t

    def growing(self, t: float, wait: float) -> bool:
        return bool(self._grew and t - self._first <= wait + 1e-9)
