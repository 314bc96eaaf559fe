"""An amputee's way to its target (:class:`AmputeeApproach`): the crab compensation (the capture lands the foot inward,
so the walk runs at an angle γ to its heading) and the approach on a held heading that ends in the stop."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aihgm.components.locomotion.footsteps import Foothold, StepLimits, rot, wrap
from aihgm.components.locomotion.params import AmputeeConfig


class AmputeeApproach:
    """The planner's goal for an amputee's steps (:meth:`goal`) and its crab estimate γ (:meth:`update_crab`).

    ``yaw``: the approach's held heading (None until the feet's midpoint comes within ``approach`` of the target);
    ``crab``: γ, rad, positive walking right of the yaw. A walker without a stump plans to its target unchanged."""

    def __init__(self, params: AmputeeConfig, stump: tuple[str, ...]):
        self.p = params
        self.stump = stump
        self.yaw: float | None = None
        self.crab = 0.0
        self._crab_mid = None  # the feet's midpoint and mean yaw at the foot's last landing

    def start(self) -> None:
        """At the walk's first tick: the crab toward the stump (positive, right of the yaw, for a right stump)."""
        if self.stump:
            self.crab = self.p.crab * (1.0 if self.stump[0] == "right" else -1.0)

    def release(self) -> None:
        """A new target: the approach's heading is chosen again."""
        self.yaw = None

    @property
    def stopping(self) -> bool:
        """On an approach whose end is the stop on the resting point (``stop_radius``)."""
        return bool(self.stump) and self.p.stop_radius is not None and self.yaw is not None

    def goal(self, stance: Foothold, lim: StepLimits, target, heading, midpoint):
        """The planner's (target, heading, limits) for a step from ``stance``: the target itself (for an amputee
        turned by its crab estimate γ, :meth:`crabbed`), or on an amputee's approach its projection on the held
        heading's line through the centre c the step starts from,
        p = c + e m·(g − c) + n clip(m⊥·(g − c), ±a), m = R(−γ) e the walking direction (e without a crab estimate),
        with the heading held and no facing. ``midpoint``: a callable giving the feet's midpoint now."""
        p = self.p
        if not self.stump or p.approach is None:
            return target, heading, lim
        if self.yaw is None:
            d = target - midpoint()
            if np.hypot(*d) > p.approach:  # the bearing turned by the crab: the target turned about the centre
                return self.crabbed(stance, lim, target), heading, lim
            self.yaw = float(np.arctan2(d[1], d[0])) + self.crab if heading is None else heading
        c = self.step_centre(stance, lim)
        e = np.array([np.cos(self.yaw), np.sin(self.yaw)])
        n = np.array([-e[1], e[0]])
        g = target - c
        if self.crab:  # the walk goes along m, γ right of the heading: the target's distance along it and across
            m = rot(-self.crab) @ e
            along, across = m @ g, np.array([-m[1], m[0]]) @ g
        else:
            along, across = e @ g, n @ g
        goal = c + e * along + n * np.clip(across, -p.approach_lateral, p.approach_lateral)
        arrive = lim.arrive_distance if p.approach_arrive is None else p.approach_arrive
        return goal, self.yaw, replace(lim, face_distance=np.inf, arrive_distance=arrive)

    def crabbed(self, stance: Foothold, lim: StepLimits, target) -> np.ndarray:
        """The target turned by the crab estimate γ about the centre c the step starts from, c + R(γ) (g − c): facing
        it, the walk's direction (γ right of the heading) points at the target."""
        if not self.crab:
            return target
        c = self.step_centre(stance, lim)
        return c + rot(self.crab) @ (target - c)

    @staticmethod
    def step_centre(stance: Foothold, lim: StepLimits) -> np.ndarray:
        """The centre a step from ``stance`` starts from: half the nominal width toward the swing side."""
        sgn = 1.0 if stance.side == "right" else -1.0
        return stance.xy + rot(stance.yaw) @ np.array([0.0, sgn * lim.width / 2])

    def update_crab(self, mid, yaw: float) -> None:
        """At the foot's landing, the feet's midpoint ``mid`` and mean yaw ``yaw``: γ ← γ + k (wrap(ψ̄ − atan2(Δm)) − γ),
        Δm the midpoint's travel since the foot's previous landing, ψ̄ the mean yaw over it, clipped to 0 … 0.6 rad
        toward the stump (``crab_gain``; travel under 5 cm is not used)."""
        last, self._crab_mid = self._crab_mid, (mid, yaw)
        if last is None or not self.p.crab_gain:
            return
        d = mid - last[0]
        if np.hypot(*d) < 0.05:
            return
        mean_yaw = last[1] + wrap(yaw - last[1]) / 2
        sgn = 1.0 if self.stump[0] == "right" else -1.0  # toward the stump: 0 … 0.6 rad (a catch step's travel says
        gamma = sgn * np.clip(sgn * wrap(mean_yaw - float(np.arctan2(d[1], d[0]))), 0.0, 0.6)  # nothing of the crab)
        self.crab += self.p.crab_gain * (gamma - self.crab)
