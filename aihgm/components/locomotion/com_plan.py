"""Centre-of-mass planning with the linear inverted pendulum (LIPM) and its divergent component of motion (DCM).

The LIPM at constant height z_c with the zero-moment point (ZMP) z:

    c̈ = ω² (c − z),   ω = √(g / z_c).

The DCM (capture point) ξ = c + ċ/ω obeys the first-order unstable system ξ̇ = ω (ξ − z) while the CoM
converges to it, ċ = ω (ξ − c). With the ZMP held at a foothold u for a step of duration T the DCM moves along

    ξ(t) = u + (ξ(0) − u) e^{ωt},

so the step that captures a DCM at the end of the current step is placed at u_next = ξ(T) − b, where b is the
DCM offset of the nominal periodic gait (Englsberger et al. 2015, "Three-dimensional bipedal walking control
based on divergent component of motion"; Khadiv et al. 2016, "Step timing adjustment"):

    b_x = L / (e^{ωT} − 1),   b_y = ± W / (e^{ωT} + 1)

for step length L and step width W (the sign follows the side the next stance foot is on). All functions are
pure and work on 2-vectors (horizontal plane) or arrays of them.
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81


def omega(com_height: float) -> float:
    """Natural frequency ω = √(g / z_c) of the LIPM (1/s)."""
    return float(np.sqrt(GRAVITY / com_height))


def dcm(c: np.ndarray, v: np.ndarray, w: float) -> np.ndarray:
    """ξ = c + ċ / ω."""
    return np.asarray(c) + np.asarray(v) / w


def lipm_step(c: np.ndarray, v: np.ndarray, zmp: np.ndarray, w: float, dt: float,
              zmp_rate: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exact LIPM flow over ``dt`` with the ZMP moving linearly, z(t) = zmp + zmp_rate·t.

    With y = c − z (and z̈ = 0), ÿ = ω² y: y(t) = y₀ cosh ωt + ẏ₀/ω sinh ωt, ẏ₀ = ċ₀ − ż.
    """
    zr = np.zeros_like(c) if zmp_rate is None else np.asarray(zmp_rate)
    y0, dy0 = np.asarray(c) - zmp, np.asarray(v) - zr
    ch, sh = np.cosh(w * dt), np.sinh(w * dt)
    y, dy = y0 * ch + dy0 / w * sh, y0 * w * sh + dy0 * ch
    return y + zmp + zr * dt, dy + zr


def dcm_at(xi: np.ndarray, zmp: np.ndarray, w: float, t: float) -> np.ndarray:
    """ξ(t) = z + (ξ(0) − z) e^{ωt} for a ZMP held at ``zmp``."""
    return zmp + (np.asarray(xi) - zmp) * np.exp(w * t)


def dcm_offset(step_length: float, step_width: float, w: float, step_time: float, side_sign: float,
               lateral_shift: float = 0.0) -> np.ndarray:
    """Nominal DCM offset b (in the frame of the next foothold) of a periodic gait.

    ``side_sign`` is +1 when the next stance foot is the left one: the DCM then ends on its inner (right) side,
    b_y = −W/(e^{ωT}+1). ``step_width`` is the lateral distance between the footholds; ``lateral_shift`` a net
    sideways advance per step.
    """
    e = np.exp(w * step_time)
    bx = step_length / (e - 1.0)
    by = -side_sign * step_width / (e + 1.0) + lateral_shift / (e - 1.0)
    return np.array([bx, by])


def capture_footstep(xi: np.ndarray, stance: np.ndarray, w: float, time_left: float, offset: np.ndarray) -> np.ndarray:
    """Foothold u = ξ(T) − b that captures the DCM predicted at the end of the step (ZMP at ``stance``)."""
    return dcm_at(xi, stance, w, max(time_left, 0.0)) - offset


def dcm_start_of_step(stance: np.ndarray, next_foot: np.ndarray, offset: np.ndarray, w: float, step_time: float) -> np.ndarray:
    """The DCM that a step on ``stance`` must start with to end at ``next_foot + offset`` (backward recursion)."""
    return stance + (next_foot + offset - stance) * np.exp(-w * step_time)


def clip_to_polygon(point: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Nearest point of a convex polygon (vertices counter-clockwise) to ``point`` (itself when inside)."""
    p = np.asarray(point, float)
    n = len(vertices)
    inside = True
    best, best_d = p, np.inf
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        e = b - a
        if e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0:
            inside = False
        s = np.clip(np.dot(p - a, e) / max(np.dot(e, e), 1e-12), 0.0, 1.0)
        q = a + s * e
        d = np.dot(p - q, p - q)
        if d < best_d:
            best, best_d = q, d
    return p if inside else best


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])
