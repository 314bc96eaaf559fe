"""The sole on the ground: its edges, its centre of pressure from the ankle F/T, and the sole admittance.

Sole admittance is foot damping after Kajita et al. (2010), "Biped walking stabilization based on linear inverted
pendulum tracking" (IROS): a loaded sole's commanded attitude yields to the moment the ground puts on it, so a sole
landing toe-first on a ramp turns onto the ramp instead of levering the stiff body back.
"""

from __future__ import annotations

import numpy as np

from aihgm.body.valkyrie_table import SOLE_BOX, SOLE_DEPTH

SOLE_CENTRE_X = 0.0189  # m, the sole centre frame ahead of the ankle's F/T frame (SOLE_DEPTH above the sole)
_SOLE_HALF = np.array(SOLE_BOX[0][:2]) / 2
SOLE_MIN = np.array(SOLE_BOX[1][:2]) - _SOLE_HALF - [SOLE_CENTRE_X, 0.0]  # m, heel and right edge from the centre
SOLE_MAX = np.array(SOLE_BOX[1][:2]) + _SOLE_HALF - [SOLE_CENTRE_X, 0.0]  # m, toe and left edge
_SOLE_MIN, _SOLE_MAX = SOLE_MIN.tolist(), SOLE_MAX.tolist()


def sole_cop(force, torque) -> np.ndarray:
    """Centre of pressure (x, y) relative to the sole centre, in the foot frame, from the ankle F/T reading.

    The sensor sits ``SOLE_DEPTH`` above the sole, so with the contact wrench (f, τ) at the ankle and the ground force
    acting at (p_x, p_y, −d): τ_x = p_y f_z + d f_y, τ_y = −d f_x − p_x f_z.
    """
    f, t = np.asarray(force, float), np.asarray(torque, float)
    if f[2] == 0.0:  # (no load: NumPy's inf/nan)
        return np.array([(-SOLE_DEPTH * f[0] - t[1]) / f[2] - SOLE_CENTRE_X, (t[0] - SOLE_DEPTH * f[1]) / f[2]])
    f0, f1, f2 = f.tolist()[:3]  # (plain floats: the same arithmetic)
    t0, t1 = t.tolist()[:2]
    return np.array([(-SOLE_DEPTH * f0 - t1) / f2 - SOLE_CENTRE_X, (t0 - SOLE_DEPTH * f1) / f2])


def admit_sole_tilt(tilt, cop, planned_cop, load: float, measured, dt: float, *, damping: float, band: float,
                    deadband: float, follow: float, follow_margin: float, max_tilt: float) -> np.ndarray:
    """One tick of the sole admittance: the loaded sole's commanded (roll, pitch) ``tilt`` against its planned ground.

    With p = ``cop`` and p_d = ``planned_cop`` (sole frame; p_d clipped to the sole less the band, since the plan's ZMP
    may lie off this sole) the moment beyond the band, M = F_z (p − clip(p, p_d − b, p_d + b)), is what a sole not
    lying on its ground puts on it: the pitch turns the toe up (roll: that side up) at M / D rad/s. The tilt only
    grows (a CoP behind on a sole resting on a ramp says the body is behind, not that the ground is level) and stays
    between level and the measured tilt θ_m (0 inside ``deadband``): δ ∈ [min(0, θ_m), max(0, θ_m)], so a heel
    strike or a toe-off on level ground reads an edge CoP but turns nothing. A sole resting flat (CoP
    ``follow_margin`` inside its edges) moves toward θ_m by ``follow``. The result is clipped at ±``max_tilt``.
    """
    # (in plain floats, element by element: the same IEEE operations in the same order as the 2-vector arithmetic,
    # np.minimum/np.maximum/np.where's choices included (:func:`_min`, :func:`_max`), without NumPy's per-call cost)
    if not damping:  # (NumPy's inf/nan)
        return _admit_sole_tilt_arrays(tilt, cop, planned_cop, load, measured, dt, damping=damping, band=band,
                                       deadband=deadband, follow=follow, follow_margin=follow_margin, max_tilt=max_tilt)
    t0, t1 = np.asarray(tilt, float).tolist()
    c0, c1 = np.asarray(cop, float).tolist()
    p0, p1 = np.asarray(planned_cop, float).tolist()
    m0, m1 = np.asarray(measured, float).tolist()
    w0 = _min(_max(p0, _SOLE_MIN[0] + band), _SOLE_MAX[0] - band)
    w1 = _min(_max(p1, _SOLE_MIN[1] + band), _SOLE_MAX[1] - band)
    e0 = c0 - _min(_max(c0, w0 - band), w0 + band)
    e1 = c1 - _min(_max(c1, w1 - band), w1 + band)
    r0, r1 = load * e0 / damping, load * e1 / damping  # (about x: the +y side up; about y: the toe up is −pitch)
    n0, n1 = t0 + dt * r1, t1 + dt * -r0
    n0 = t0 if abs(n0) < abs(t0) else n0
    n1 = t1 if abs(n1) < abs(t1) else n1
    m0 = 0.0 if abs(m0) < deadband else m0  # (level ground reads 0.5–1°)
    m1 = 0.0 if abs(m1) < deadband else m1
    n0 = _min(_max(n0, _min(m0, 0.0)), _max(m0, 0.0))
    n1 = _min(_max(n1, _min(m1, 0.0)), _max(m1, 0.0))
    if follow and (c0 > _SOLE_MIN[0] + follow_margin) and (c1 > _SOLE_MIN[1] + follow_margin) and \
            (c0 < _SOLE_MAX[0] - follow_margin) and (c1 < _SOLE_MAX[1] - follow_margin):
        n0, n1 = n0 + follow * (m0 - n0), n1 + follow * (m1 - n1)
    return np.array([_min(_max(n0, -max_tilt), max_tilt), _min(_max(n1, -max_tilt), max_tilt)])


def _max(a: float, b: float) -> float:
    """np.maximum of two floats: NaN propagates, and of two equal values (±0) the second."""
    return a if (a > b or a != a) else b


def _min(a: float, b: float) -> float:
    """np.minimum of two floats: NaN propagates, and of two equal values (±0) the second."""
    return a if (a < b or a != a) else b


def _admit_sole_tilt_arrays(tilt, cop, planned_cop, load: float, measured, dt: float, *, damping: float, band: float,
                            deadband: float, follow: float, follow_margin: float, max_tilt: float) -> np.ndarray:
    """:func:`admit_sole_tilt` in 2-vector arithmetic (for a zero ``damping``)."""
    tilt, cop = np.asarray(tilt, float), np.asarray(cop, float)
    want = np.minimum(np.maximum(planned_cop, SOLE_MIN + band), SOLE_MAX - band)
    excess = cop - np.minimum(np.maximum(cop, want - band), want + band)
    rate = load * excess / damping
    new = tilt + dt * np.array([rate[1], -rate[0]])
    new = np.where(np.abs(new) < np.abs(tilt), tilt, new)
    measured = np.where(np.abs(measured) < deadband, 0.0, measured)
    new = np.minimum(np.maximum(new, np.minimum(measured, 0.0)), np.maximum(measured, 0.0))
    if follow and ((cop > SOLE_MIN + follow_margin) & (cop < SOLE_MAX - follow_margin)).all():
        new = new + follow * (measured - new)
    return np.minimum(np.maximum(new, -max_tilt), max_tilt)
