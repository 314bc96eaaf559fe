"""The gait timeline: footholds → a piecewise-linear ZMP reference and the swing feet's trajectories.

A walk is a sequence of steps. Step i swings foot s_i onto foothold f_i while the other foot supports: a double
support of ``ds_time`` in which the ZMP travels linearly from the previous stance foot to the stance foot of
step i, then a single support of ``ss_time`` with the ZMP held on that stance foot. After the last step a final
double support brings the ZMP to the midpoint of the feet, where it stays. The first double support (from standing)
lasts ``start_time``.

The reference is stored as knots (t, x, y), so sampling it at many instants is one ``np.interp`` per axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aihgm.components.locomotion.small_linalg import solve


@dataclass(frozen=True)
class Timing:
    ss_time: float = 0.70  # s, single support
    ds_time: float = 0.15  # s, double support between steps
    start_time: float = 0.5  # s, the first weight shift from standing
    end_time: float = 0.4  # s, the last weight shift back to the midpoint
    swing_height: float = 0.07  # m
    lift_fraction: float = 0.15  # of the swing spent lifting (and landing) before (after) moving horizontally


@dataclass
class Step:
    side: str  # the swinging foot
    start: np.ndarray  # (x, y, z, yaw) where the swing foot starts
    end: np.ndarray  # (x, y, z, yaw) its foothold
    stance: np.ndarray  # (x, y) the supporting foot's sole centre (where the ZMP is held)
    t_lift: float
    t_land: float
    v0: np.ndarray | None = None  # (ẋ, ẏ, ψ̇) at t_lift of a step re-targeted in the air (None: from rest)
    airborne: bool = False  # the step starts mid-swing (a re-target): no lift phase, horizontal motion at once
    normal_start: np.ndarray | None = None  # ground normal under the foot at lift-off (None: level)
    normal_end: np.ndarray | None = None  # ground normal expected at the foothold
    stance_end: np.ndarray | None = None  # (x, y) where the ZMP is at the landing, moving linearly from ``stance``
    # over the single support (None: held at ``stance``)
    ds_end: np.ndarray | None = None  # (x, y) where the double support before the step brings the ZMP, from where it
    # jumps to ``stance`` at the lift (None: ``stance``)


def retarget(step: Step, t: float, end, t_land: float, height: float, lift_fraction: float = 0.15) -> Step:
    """The step re-aimed at ``end`` to land at ``t_land``, starting at time ``t`` from where its swing foot is then.

    If the foot has not lifted yet, it is only the foothold and the landing time that change. Mid-swing, the new step
    starts from the current swing pose and its horizontal velocity (so the reference stays continuous in position and
    velocity), moves horizontally at once and lands vertically.
    """
    end = np.array(end, float)
    if t <= step.t_lift:
        return Step(step.side, step.start, end, step.stance, step.t_lift, t_land, step.v0, step.airborne,
                    step.normal_start, step.normal_end, step.stance_end, step.ds_end)
    dt = 1e-3
    here = swing_pose(step, t, height, lift_fraction)
    before = swing_pose(step, t - dt, height, lift_fraction)
    v = (here - before) / dt
    v[3] = ((here[3] - before[3] + np.pi) % (2 * np.pi) - np.pi) / dt
    stance = step.stance
    if step.stance_end is not None:  # the rolling ZMP from where it is now
        a = min(max((t - step.t_lift) / (step.t_land - step.t_lift), 0.0), 1.0)
        stance = (1 - a) * np.asarray(step.stance) + a * np.asarray(step.stance_end)
    return Step(step.side, here, end, stance, t, t_land, v[[0, 1, 3]], True, step.normal_start, step.normal_end,
                step.stance_end)  # (in the air: its double support is over)


def minimum_jerk(s):
    """s ↦ 10s³ − 15s⁴ + 6s⁵ on [0, 1] (clamped) and its derivative (scalar s)."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2


def swing_yaw(step: Step, t: float, lift_fraction: float) -> float:
    """A yaw that turns with the swing, a[3] + mj((s − m)/(1 − 2m)) Δψ, phase s = (t − t_lift)/(t_land − t_lift),
    m = ``lift_fraction`` (the swing foot's own yaw at the timing's m; smaller m spreads the turn over more of the
    swing: its peak yaw acceleration 5.77 Δψ / ((1 − 2m) T)²)."""
    s = (t - step.t_lift) / (step.t_land - step.t_lift)
    dyaw = (step.end[3] - step.start[3] + np.pi) % (2 * np.pi) - np.pi
    return float(step.start[3] + minimum_jerk((s - lift_fraction) / (1 - 2 * lift_fraction))[0] * dyaw)


def swing_pose(step: Step, t: float, height: float, lift_fraction: float = 0.15,
               yaw_fraction: float | None = None) -> np.ndarray:
    """The swing foot's (x, y, z, yaw) at time ``t``.

    Phase s = (t − t_lift)/(t_land − t_lift). Height: a minimum-jerk rise to ``height`` above the higher of the two
    ground heights over s ∈ [0, 0.45], and a minimum-jerk descent onto the foothold over [0.55, 1]; horizontal
    position and yaw (the short way round): minimum jerk over [m, 1 − m], m = ``lift_fraction``, so the foot
    leaves and meets the ground vertically; the yaw over [m_ψ, 1 − m_ψ], m_ψ = ``yaw_fraction`` (None: m).
    """
    T = step.t_land - step.t_lift
    s = (t - step.t_lift) / T
    m = lift_fraction
    a, b = step.start, step.end
    if step.airborne:  # a re-target: horizontal quintic from the current velocity, then the vertical landing
        top = max(a[2], b[2] + 0.5 * height)
        z = a[2] + minimum_jerk(s / 0.3)[0] * (top - a[2]) if s < 0.5 else \
            top + minimum_jerk((s - 0.5) / 0.5)[0] * (b[2] - top)
        p0 = np.array([a[0], a[1], 0.0])
        p1 = np.array([b[0], b[1], (b[3] - a[3] + np.pi) % (2 * np.pi) - np.pi])  # the yaw the short way round
        v0 = np.zeros(3) if step.v0 is None else np.asarray(step.v0, float)
        th = (1 - m) * T
        tau = min(max(t - step.t_lift, 0.0), th)
        c = _quintic_coefficients(p0, v0, p1, th)
        h = p0 + v0 * tau + c[0] * tau**3 + c[1] * tau**4 + c[2] * tau**5
        return np.array([h[0], h[1], z, a[3] + h[2]])
    sh, _ = minimum_jerk((s - m) / (1 - 2 * m))
    top = max(a[2], b[2]) + height
    if s < 0.5:
        z = a[2] + minimum_jerk(s / 0.45)[0] * (top - a[2])
    else:
        z = top + minimum_jerk((s - 0.55) / 0.45)[0] * (b[2] - top)
    yaw = swing_yaw(step, t, m if yaw_fraction is None else yaw_fraction)
    return np.array([a[0] + sh * (b[0] - a[0]), a[1] + sh * (b[1] - a[1]), z, yaw])


def _quintic_coefficients(p0, v0, p1, T):
    """c3, c4, c5 of p(τ) = p0 + v0 τ + c3 τ³ + c4 τ⁴ + c5 τ⁵ reaching p1 at rest (zero velocity, acceleration) at T."""
    T = max(T, 1e-6)
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    rhs = np.stack([p1 - p0 - v0 * T, -v0, np.zeros_like(p0)])
    return solve(A, rhs)


def zmp_knots(t0: float, zmp_now, steps: list[Step], final_midpoint, end_time: float) -> np.ndarray:
    """Knots (t, x, y) of the ZMP reference from ``t0`` (where it is ``zmp_now``) on.

    Each step holds the ZMP on its stance foot's centre from lift to landing (it travels linearly in the double
    supports in between); after the last step it moves to ``final_midpoint`` over ``end_time`` and stays.
    """
    knots = [(t0, *np.asarray(zmp_now)[:2])]
    t = t0
    for st in steps:
        if st.t_lift > t + 1e-9:
            if st.ds_end is not None:  # the double support stops short; the ZMP jumps onto the stance at the lift
                knots.append((st.t_lift - 1e-3, *st.ds_end[:2]))
            knots.append((st.t_lift, *st.stance[:2]))
        knots.append((st.t_land, *(st.stance if st.stance_end is None else st.stance_end)[:2]))
        t = st.t_land
    knots.append((t + end_time, *np.asarray(final_midpoint)[:2]))
    knots.append((t + end_time + 1e3, *np.asarray(final_midpoint)[:2]))
    return np.array(knots)


def sample(knots: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The reference at ``times`` (held constant beyond the knots): shape (len(times), 2)."""
    out = np.empty((len(times), 2))  # (filled in place: np.stack's numbers)
    out[:, 0] = np.interp(times, knots[:, 0], knots[:, 1])
    out[:, 1] = np.interp(times, knots[:, 0], knots[:, 2])
    return out
