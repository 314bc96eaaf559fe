"""The next step's location and timing from the DCM: a small QP (Khadiv, Herzog, Moosavian & Righetti, "Walking
control based on step timing adaptation", IEEE T-RO 36(3), 2020).

With the ZMP held at the stance foot ``u0`` until touchdown in T, the divergent component of motion
ξ = c + ċ/ω runs away as ξ_T = u0 + (ξ − u0) e^{ωT}. Landing the swing foot at ``u`` leaves the DCM offset
b = ξ_T − u at touchdown; the nominal gait has offset ``b_nom`` there, so a step is viable when b is near ``b_nom``.
In the variables (u, τ = e^{ωT}) the offset b = u0 + (ξ − u0)τ − u is linear, and the choice is the convex QP

    min  α_u ‖u − u_nom‖² + α_τ (τ − τ_nom)² + α_b ‖u0 + (ξ − u0)τ − u − b_nom‖²
    s.t. u ∈ [u_min, u_max] (the leg's reach, in the stance foot's frame), τ ∈ [e^{ωT_min}, e^{ωT_max}],

solved exactly over the box by enumerating its faces: the minimiser lies in the relative interior of one face, where
it is the unconstrained minimiser over that face's affine hull (3 variables: 27 faces, each a ≤ 3×3 solve). The leg's
reach is not convex once the swing foot may cross in front of or behind the stance foot (a crossing step, for a push
toward the stance side), so it is a union of boxes, each solved, the cheapest kept (:func:`choose_step`).

Everything here is in the stance foot's frame (x forward, y left), pure and allocation-light.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepWeights:
    """The QP's weights: the step's distance from the nominal foothold, its timing's, the touchdown DCM offset's."""

    location: float = 1.0
    timing: float = 0.1
    offset: float = 1000.0


@dataclass(frozen=True)
class StepChoice:
    """A step: where it lands (stance frame, m), in how long (s), the DCM offset it leaves (m), the QP's cost and the
    reach region it lies in (0: the swing leg's own side; ≥ 1: a crossing region)."""

    location: np.ndarray
    time: float
    offset: np.ndarray
    cost: float
    region: int


def _box_qp(H: np.ndarray, g: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, float]:
    """argmin ½ zᵀHz + gᵀz over lower ≤ z ≤ upper (H positive definite), exactly, by the box's faces."""
    n = len(g)
    best, best_value = None, np.inf
    for pattern in itertools.product((0, -1, 1), repeat=n):  # per variable: free, on its lower or its upper bound
        z = np.where(np.array(pattern) < 0, lower, upper).astype(float)
        free = np.array([p == 0 for p in pattern])
        if free.any():
            fixed = ~free
            rhs = -(g[free] + H[np.ix_(free, fixed)] @ z[fixed])
            z[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
            if np.any(z[free] < lower[free] - 1e-12) or np.any(z[free] > upper[free] + 1e-12):
                continue
        value = 0.5 * z @ H @ z + g @ z
        if value < best_value:
            best, best_value = z, value
    return best, float(best_value)


def solve_step(xi: np.ndarray, u0: np.ndarray, u_nom: np.ndarray, b_nom: np.ndarray, t_nom: float, omega: float,
               t_range: tuple[float, float], u_box: tuple[np.ndarray, np.ndarray], weights: StepWeights = StepWeights(),
               region: int = 0) -> StepChoice:
    """The QP over one reach box ``u_box = (u_min, u_max)``: the step (location, time to touchdown) and its cost."""
    xi, u0, u_nom, b_nom = (np.asarray(a, float) for a in (xi, u0, u_nom, b_nom))
    t_min, t_max = t_range
    if not 0.0 <= t_min <= t_max:
        raise ValueError(f"step timing range must be 0 <= T_min <= T_max, got {t_range}")
    d = xi - u0  # b = u0 + d τ − u
    r = u0 - b_nom  # b − b_nom = d τ − u + r
    tau_nom = np.exp(omega * np.clip(t_nom, t_min, t_max))
    wu, wt, wb = weights.location, weights.timing, weights.offset
    # ½ zᵀHz + gᵀz for z = (u_x, u_y, τ), the QP's cost (its constant dropped)
    H = np.zeros((3, 3))
    H[:2, :2] = 2 * (wu + wb) * np.eye(2)
    H[:2, 2] = H[2, :2] = -2 * wb * d
    H[2, 2] = 2 * (wt + wb * d @ d)
    g = np.concatenate([-2 * wu * u_nom - 2 * wb * r, [-2 * wt * tau_nom + 2 * wb * d @ r]])
    lower = np.concatenate([u_box[0], [np.exp(omega * t_min)]])
    upper = np.concatenate([u_box[1], [np.exp(omega * t_max)]])
    z, _ = _box_qp(H, g, lower, upper)
    u, tau = z[:2], z[2]
    b = u0 + d * tau - u
    cost = wu * np.sum((u - u_nom) ** 2) + wt * (tau - tau_nom) ** 2 + wb * np.sum((b - b_nom) ** 2)
    return StepChoice(u, float(np.log(tau) / omega), b, float(cost), region)


def reach_regions(side_sign: float, forward: float, backward: float, width_min: float, width_max: float,
                  cross: float = 0.0, cross_clearance: float = 0.0, behind: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
    """The swing foot's reach as boxes in the stance foot's frame: its own side (``side_sign`` +1 for the left
    foot swinging, −1 for the right) at ``width_min`` … ``width_max`` from the stance foot; with ``cross`` > 0 also
    crossing boxes, up to ``cross`` past the stance foot's centre line, in front of or (``behind``) behind it by at
    least ``cross_clearance`` (the feet must not collide)."""
    own = np.sort(side_sign * np.array([width_min, width_max]))
    regions = [(np.array([-backward, own[0]]), np.array([forward, own[1]]))]
    if cross > 0:
        lateral = np.sort(side_sign * np.array([-cross, width_min]))
        regions.append((np.array([cross_clearance, lateral[0]]), np.array([forward, lateral[1]])))
        if behind:
            regions.append((np.array([-backward, lateral[0]]), np.array([-cross_clearance, lateral[1]])))
    return regions


def choose_step(xi, u0, u_nom, b_nom, t_nom: float, omega: float, t_range, regions, weights: StepWeights = StepWeights()) -> StepChoice:
    """The cheapest step over the reach ``regions`` (:func:`reach_regions`): :func:`solve_step` in each."""
    choices = [solve_step(xi, u0, u_nom, b_nom, t_nom, omega, t_range, box, weights, k) for k, box in enumerate(regions)]
    return min(choices, key=lambda c: c.cost)


def nearest_in_regions(point, regions) -> np.ndarray:
    """The point of the union of boxes ``regions`` (:func:`reach_regions`) nearest to ``point``: each box's clip, the
    nearest kept (with one box, the plain clip)."""
    candidates = [np.clip(np.asarray(point, float), lo, hi) for lo, hi in regions]
    return min(candidates, key=lambda c: float(np.sum((c - point) ** 2)))
