"""ZMP preview control of the cart-table model (Kajita et al. 2003, "Biped walking pattern generation by using
preview control of zero-moment point").

Per horizontal axis the CoM is a triple integrator driven by its jerk u, sampled at ``dt``:

    x_{k+1} = A x_k + B u_k,   x = (c, ċ, c̈),   p_k = C x_k = c_k − (z_c / g) c̈_k   (the cart-table ZMP).

Minimising Σ Q (p_k − p^ref_k)² + R u_k² over an infinite horizon, with the reference known ``N`` samples ahead,
gives the LQR-with-preview law

    u_k = −K x_k + Σ_{j=1..N} f_j p^ref_{k+j},   K = (R + BᵀPB)⁻¹ BᵀPA,
    f_j = (R + BᵀPB)⁻¹ Bᵀ (A − BK)ᵀ^{j−1} Cᵀ Q,

with P the solution of the discrete algebraic Riccati equation for the state cost CᵀQC. The law is applied in
coordinates relative to the last previewed reference point, so a truncated preview (Σ f_j ≠ K₀) cannot bias the CoM
by an amount proportional to its absolute position. Both axes share the gains;
the state of the two axes is one (3, 2) array. All functions are pure except :meth:`PreviewController.advance`,
which updates the state it holds.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are

GRAVITY = 9.81


def cart_table(dt: float, com_height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The discrete cart-table model (A, B, C) of one axis."""
    A = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([[dt**3 / 6], [dt * dt / 2], [dt]])
    C = np.array([[1.0, 0.0, -com_height / GRAVITY]])
    return A, B, C


def preview_gains(dt: float, com_height: float, horizon: int, q: float = 1.0, r: float = 1e-6):
    """State feedback K (3,) and preview gains f (horizon,) of the LQR-with-preview ZMP tracker."""
    A, B, C = cart_table(dt, com_height)
    Qx = q * C.T @ C
    P = solve_discrete_are(A, B, Qx, np.array([[r]]))
    S = float((r + B.T @ P @ B).item())
    K = (B.T @ P @ A / S).ravel()
    Ac = A - B @ K[None, :]
    f = np.empty(horizon)
    v = C.T * q  # (A − BK)ᵀ^{j−1} Cᵀ Q
    for j in range(horizon):
        f[j] = float((B.T @ v).item()) / S
        v = Ac.T @ v
    return K, f


class PreviewController:
    """CoM (x and y) tracking a previewed ZMP reference; ``advance`` moves it one sample ``dt`` along."""

    def __init__(self, dt: float, com_height: float, preview_time: float = 1.6, q: float = 1.0, r: float = 1e-6):
        self.dt, self.com_height = float(dt), float(com_height)
        self.horizon = int(round(preview_time / dt))
        self.A, self.B, self.C = cart_table(dt, com_height)
        self.K, self.f = preview_gains(dt, com_height, self.horizon, q, r)
        self.x = np.zeros((3, 2))  # rows c, ċ, c̈; columns x, y
        self._minus_K = (None, None)

    def reset(self, com_xy, velocity=(0.0, 0.0), acceleration=(0.0, 0.0)) -> None:
        self.x = np.array([com_xy, velocity, acceleration], float)

    @property
    def com(self) -> np.ndarray:
        return self.x[0].copy()

    @property
    def zmp(self) -> np.ndarray:
        return (self.C @ self.x).ravel()

    def advance(self, reference: np.ndarray) -> np.ndarray:
        """One sample with the ZMP reference ``reference[j]`` at k + 1 + j (shape (≥ horizon, 2)); returns the CoM."""
        self.step(reference)
        return self.x[0].copy()

    def step(self, reference: np.ndarray) -> None:
        """:meth:`advance` without its return value."""
        ref = reference[: self.horizon]
        origin = ref[-1]  # translation invariance: the truncated preview (Σf ≠ K₀) would bias by the absolute position
        rel = self.x.copy()
        rel[0] -= origin
        K = self.K
        if self._minus_K[0] is not K:  # (−K, negated once: the same numbers)
            self._minus_K = (K, -K)
        u = self._minus_K[1] @ rel + self.f @ (ref - origin)
        self.x = self.A @ self.x + self.B @ u[None, :]


class DCMPlanTracker(PreviewController):
    """A drop-in for :class:`PreviewController` whose reference is the ZMP plan's own (bounded) DCM,
    ξ(t) = ω ∫ e^{−ω(s−t)} z(s) ds over the preview (the last sample held beyond it), and the CoM follows it,
    ċ = ω (ξ − c): the reference's ZMP is then exactly the planned one (on a point contact nothing else is possible)."""

    def __init__(self, dt: float, com_height: float, preview_time: float = 1.6):
        self.dt, self.com_height = float(dt), float(com_height)
        self.horizon = int(round(preview_time / dt))
        self.A, self.B, self.C = cart_table(dt, com_height)
        self.w = np.sqrt(GRAVITY / com_height)
        j = np.arange(self.horizon)
        self.weights = np.exp(-self.w * dt * j) - np.exp(-self.w * dt * (j + 1))
        self.weights[-1] += np.exp(-self.w * dt * self.horizon)
        self.x = np.zeros((3, 2))

    def advance(self, reference: np.ndarray) -> np.ndarray:
        ref = reference[: self.horizon]
        xi = self.weights @ ref
        c = xi + (self.x[0] - xi) * np.exp(-self.w * self.dt)
        self.x = np.array([c, self.w * (xi - c), self.w**2 * (c - ref[0])])
        return c.copy()

    def step(self, reference: np.ndarray) -> None:
        self.advance(reference)
