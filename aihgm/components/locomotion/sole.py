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


def sole_cop(force, torque) -> np.ndarray:
    """Centre of pressure (x, y) relative to the sole centre, in the foot frame, from the ankle F/T reading.

    The sensor sits ``SOLE_DEPTH`` above the sole, so with the contact wrench (f, τ) at the ankle and the ground force
    acting at (p_x, p_y, −d): τ_x = p_y f_z + d f_y, τ_y = −d f_x − p_x f_z.
    """
    f, t = np.asarray(force, float), np.asarray(torque, float)
    return np.array([(-SOLE_DEPTH * f[0] - t[1]) / f[2] - SOLE_CENTRE_X, (t[0] - SOLE_DEPTH * f[1]) / f[2]])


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
    tilt, cop = np.asarray(tilt, float), np.asarray(cop, float)
    # (clips as np.minimum(np.maximum(·)): the same numbers, without np.clip's wrapper at 25 Hz)
    want = np.minimum(np.maximum(planned_cop, SOLE_MIN + band), SOLE_MAX - band)
    excess = cop - np.minimum(np.maximum(cop, want - band), want + band)
    rate = load * excess / damping  # (about x: the +y side up; about y: the toe up is −pitch)
    new = tilt + dt * np.array([rate[1], -rate[0]])
    new = np.where(np.abs(new) < np.abs(tilt), tilt, new)
    measured = np.where(np.abs(measured) < deadband, 0.0, measured)  # (level ground reads 0.5–1°)
    new = np.minimum(np.maximum(new, np.minimum(measured, 0.0)), np.maximum(measured, 0.0))
    if follow and ((cop > SOLE_MIN + follow_margin) & (cop < SOLE_MAX - follow_margin)).all():
        new = new + follow * (measured - new)
    return np.minimum(np.maximum(new, -max_tilt), max_tilt)
