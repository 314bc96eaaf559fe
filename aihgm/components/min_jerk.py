r"""Minimum-jerk trajectories: closed forms for the triple integrator (pure NumPy functions).

The problem (Flash & Hogan 1985, "The coordination of arm movements", J. Neurosci. 5(7)), per Cartesian axis:

.. math::

    \min_u \int_0^T u(t)^2\,dt \quad \text{s.t.}\quad \dddot p = u,\;
    x(0) = x_0,\; x(T) = x_1,\qquad x = (p, \dot p, \ddot p).

As a linear system :math:`\dot x = A x + B u` (A the 3x3 shift, B = e_3) it has two closed forms, computed here
by independent code paths so that each checks the other:

* the **quintic** (Euler--Lagrange gives :math:`p^{(6)} = 0`): :math:`p(t) = \sum_{i=0}^5 c_i t^i` with the six
  coefficients fixed by the boundary conditions (:func:`quintic_coefficients`); rest to rest it is
  :math:`p = p_0 + (p_1 - p_0)(10\tau^3 - 15\tau^4 + 6\tau^5)`, :math:`\tau = t/T`;
* the **Gramian form** (minimum-energy control): with :math:`\Phi(t) = e^{At}` (:func:`transition`) and
  :math:`W(t) = \int_0^t e^{As}BB^\top e^{A^\top s} ds` (:func:`gramian`),

  .. math::
      x(t) = \Phi(t) x_0 + W(t)\,\Phi(T-t)^\top W(T)^{-1} d,\quad d = x_1 - \Phi(T) x_0,\quad
      \int_0^T u^2 = d^\top W(T)^{-1} d.

The Gramian form is also Gaussian-process conditioning: :math:`W` is the covariance of the triple-integrated
Wiener process, and the minimum-jerk trajectory is its posterior mean given both end states. The same view gives
the bounded problem's structure: for states :math:`x_k` at knots :math:`t_0 < \dots < t_n`, the minimum of
:math:`\int u^2` over all jerk functions that pass through them is the sum of segment costs
:math:`\sum_k d_k^\top W(h_k)^{-1} d_k`, :math:`d_k = x_{k+1} - \Phi(h_k) x_k` (each segment a quintic), a
Gauss--Markov chain whose precision is block tridiagonal (:func:`interior_precision`). Bounds on the knot states
are then *simple bounds* on the QP's variables, solved by :func:`box_qp`.
"""

from __future__ import annotations

import numpy as np

#: :math:`W(1)^{-1}`; :math:`W(h)^{-1}_{ij} = \tilde W^{-1}_{ij} h^{i+j-5}` (exact rationals).
_W1_INV = np.array([[720.0, -360.0, 60.0], [-360.0, 192.0, -36.0], [60.0, -36.0, 9.0]])
_POW = np.add.outer(np.arange(3), np.arange(3))


def transition(h):
    r"""State transition :math:`\Phi(h) = e^{Ah}` of the triple integrator, shape ``h.shape + (3, 3)``."""
    h = np.asarray(h, dtype=float)
    out = np.zeros(h.shape + (3, 3))
    out[..., 0, 0] = out[..., 1, 1] = out[..., 2, 2] = 1.0
    out[..., 0, 1] = out[..., 1, 2] = h
    out[..., 0, 2] = 0.5 * h * h
    return out


def gramian(h):
    r"""Controllability Gramian :math:`W(h)_{ij} = h^{5-i-j} / ((2-i)!(2-j)!(5-i-j))`, shape ``h.shape + (3, 3)``."""
    h = np.asarray(h, dtype=float)[..., None, None]
    coef = np.array([[1 / 20, 1 / 8, 1 / 6], [1 / 8, 1 / 3, 1 / 2], [1 / 6, 1 / 2, 1.0]])
    return coef * h ** (5 - _POW)


def gramian_inv(h):
    r""":math:`W(h)^{-1}`, from the exact rational inverse of :math:`W(1)` (no numerical inversion)."""
    h = np.asarray(h, dtype=float)[..., None, None]
    return _W1_INV * h ** (_POW - 5)


def quintic_coefficients(x0, x1, T):
    r"""Coefficients :math:`c_0..c_5` (last axis) of the minimum-jerk quintic from ``x0`` to ``x1`` in time ``T``.

    ``x0``, ``x1``: ``(..., 3)`` arrays of (p, v, a). With :math:`\Delta = p_1 - p_0`:
    :math:`c_0 = p_0,\ c_1 = v_0,\ c_2 = a_0/2`,
    :math:`c_3 = [20\Delta - (8v_1 + 12v_0)T - (3a_0 - a_1)T^2] / (2T^3)`,
    :math:`c_4 = [-30\Delta + (14v_1 + 16v_0)T + (3a_0 - 2a_1)T^2] / (2T^4)`,
    :math:`c_5 = [12\Delta - 6(v_1 + v_0)T + (a_1 - a_0)T^2] / (2T^5)`.
    """
    x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
    p0, v0, a0 = np.moveaxis(x0, -1, 0)
    p1, v1, a1 = np.moveaxis(x1, -1, 0)
    dp = p1 - p0
    c3 = (20 * dp - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    c4 = (-30 * dp + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
    c5 = (12 * dp - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
    return np.stack([p0, v0, 0.5 * a0, c3, c4, c5], axis=-1)


def quintic(x0, x1, T, t):
    r"""Evaluate the minimum-jerk quintic: returns ``(p, v, a, j)``, each of shape ``t.shape + x0.shape[:-1]``."""
    c = quintic_coefficients(x0, x1, T)
    t = np.asarray(t, float)[(...,) + (None,) * (c.ndim - 1)]
    c0, c1, c2, c3, c4, c5 = np.moveaxis(c, -1, 0)
    p = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))))
    v = c1 + t * (2 * c2 + t * (3 * c3 + t * (4 * c4 + t * 5 * c5)))
    a = 2 * c2 + t * (6 * c3 + t * (12 * c4 + t * 20 * c5))
    j = 6 * c3 + t * (24 * c4 + t * 60 * c5)
    return p, v, a, j


def min_jerk_gains(times, T):
    r"""Linear maps of the Gramian form at ``times``: ``x(t) = F(t) x0 + G(t) x1``; returns ``(F, G)``, ``(k, 3, 3)``.

    :math:`G(t) = W(t)\Phi(T-t)^\top W(T)^{-1}` and :math:`F(t) = \Phi(t) - G(t)\Phi(T)`.
    """
    times = np.asarray(times, float)
    G = gramian(times) @ np.swapaxes(transition(T - times), -1, -2) @ gramian_inv(T)
    F = transition(times) - G @ transition(T)
    return F, G


def min_jerk_states(x0, x1, T, times):
    """Unconstrained minimum-jerk states at ``times`` (Gramian form); ``x0, x1``: ``(m, 3)``; returns ``(k, m, 3)``."""
    F, G = min_jerk_gains(times, T)
    return np.einsum("kij,mj->kmi", F, np.asarray(x0, float)) + np.einsum("kij,mj->kmi", G, np.asarray(x1, float))


def segment_costs(xa, xb, h):
    r"""Exact :math:`\int u^2` of the minimum-jerk segment from ``xa`` to ``xb`` over ``h``: :math:`d^\top W(h)^{-1} d`.

    ``xa, xb``: ``(..., 3)``; ``h`` broadcastable to ``xa.shape[:-1]``.
    """
    d = xb - np.einsum("...ij,...j->...i", transition(h), xa)
    return np.einsum("...i,...ij,...j->...", d, gramian_inv(h), d)


def interior_precision(h, banded=False):
    r"""Precision :math:`\Lambda` of the interior knot states :math:`z = (x_1..x_{n-1})` for segments ``h`` (n,).

    :math:`\sum_k d_k^\top W(h_k)^{-1} d_k = z^\top \Lambda z + \text{(linear in } z) + \text{const}`, so for the
    unconstrained optimum :math:`z_f`, the cost of any :math:`z` is :math:`J(z_f) + (z-z_f)^\top\Lambda(z-z_f)`.
    Block tridiagonal: :math:`\Lambda_{jj} = M_{j-1} + \Phi_j^\top M_j \Phi_j`,
    :math:`\Lambda_{j,j+1} = -\Phi_j^\top M_j`, :math:`M_k = W(h_k)^{-1}`. Dense ``(3(n-1), 3(n-1))``, or with
    ``banded=True`` the upper band in LAPACK storage ``(6, 3(n-1))`` (``ab[5 + i - j, j] = \Lambda_{ij}``).
    """
    h = np.asarray(h, float)
    n = h.size
    M, P = gramian_inv(h), transition(h)
    PtM = np.swapaxes(P, -1, -2) @ M
    diag = M[:-1] + PtM[1:] @ P[1:]  # (n-1, 3, 3)
    off = -PtM[1:-1]  # (n-2, 3, 3): block (j, j+1)
    m = 3 * (n - 1)
    dense = np.zeros((n - 1, 3, n - 1, 3))
    j = np.arange(n - 1)
    dense[j, :, j, :] = diag
    dense[j[:-1], :, j[:-1] + 1, :] = off
    dense[j[:-1] + 1, :, j[:-1], :] = np.swapaxes(off, -1, -2)
    dense = dense.reshape(m, m)
    if not banded:
        return dense
    ab = np.zeros((6, m))
    for u in range(6):
        ab[5 - u, u:] = np.diagonal(dense, u)
    return ab


def box_qp(columns, lo, hi, scale, active=None, max_iter=12, tol=1e-12):
    r"""Solve :math:`\min_\delta \tfrac12 \delta^\top \Lambda \delta` s.t. :math:`lo \le \delta \le hi` (``Λ`` SPD).

    Primal-dual active set (Hintermüller, Ito & Kunisch 2002, SIAM J. Optim. 13(3)) on the inverse
    :math:`S = \Lambda^{-1}`, of which only the columns of active bounds are needed (``columns(idx)`` returns
    :math:`S_{:,idx}`, e.g. from a cached banded Cholesky factor): for an active set :math:`\mathcal A` with bound
    values :math:`b`, stationarity :math:`\Lambda\delta = \lambda`, :math:`\lambda_{\bar{\mathcal A}} = 0` gives
    :math:`\lambda_{\mathcal A} = S_{\mathcal A\mathcal A}^{-1} b`, :math:`\delta = S_{:,\mathcal A}\lambda_{\mathcal A}`.
    The set is updated with :math:`c_i\lambda_i + (lo_i - \delta_i) > 0` (lower) and
    :math:`c_i\lambda_i + (hi_i - \delta_i) < 0` (upper), ``c = scale`` (``1/diag(Λ)`` suits); when it no longer
    changes, the KKT conditions hold (multiplier signs and feasibility), so the result is the unique optimum.

    PDAS can cycle when :math:`\Lambda` is not an M-matrix (it is not here); after ``max_iter`` iterations the
    last iterate, clipped to the box, starts a primal active-set method (Nocedal & Wright 2006, Alg. 16.3), which
    decreases the cost monotonically and terminates finitely.

    ``active``: initial guess (int8, +1 lower, -1 upper, 0 free), e.g. a warm start; default the bounds that
    :math:`\delta = 0` violates. Returns ``(delta, active, iterations, converged)``.
    """
    delta, active, it, ok = _pdas(columns, lo, hi, scale, active, max_iter, tol)
    if ok:
        return delta, active, it, ok
    delta, active, it2, ok = _primal_active_set(columns, lo, hi, np.clip(delta, lo, hi), 20 * lo.size, tol)
    return delta, active, it + it2, ok


def _eqp(columns, active, lo, hi, n):
    """Minimiser of the cost with the bounds in ``active`` held: ``(delta, lambda on active indices, idx)``."""
    idx = np.flatnonzero(active)
    if not idx.size:
        return np.zeros(n), np.zeros(0), idx
    b = np.where(active[idx] > 0, lo[idx], hi[idx])
    cols = columns(idx)
    lam = np.linalg.solve(cols[idx], b)
    return cols @ lam, lam, idx


def _primal_active_set(columns, lo, hi, delta, max_iter, tol):
    active = np.where(delta <= lo + tol, 1, np.where(delta >= hi - tol, -1, 0)).astype(np.int8)
    for it in range(1, max_iter + 1):
        target, lam, idx = _eqp(columns, active, lo, hi, lo.size)
        step = target - delta
        free = active == 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(step > 0, (hi - delta) / step, np.where(step < 0, (lo - delta) / step, np.inf))
        ratio[~free] = np.inf
        blocking = int(np.argmin(ratio))
        alpha = min(1.0, max(float(ratio[blocking]), 0.0))
        delta = delta + alpha * step
        if alpha < 1.0:
            active[blocking] = 1 if step[blocking] < 0 else -1
            delta[blocking] = lo[blocking] if step[blocking] < 0 else hi[blocking]
            continue
        wrong = lam * active[idx]  # must be >= 0: lower bounds push up (lam > 0), upper down (lam < 0)
        if not wrong.size or wrong.min() >= -tol * max(1.0, np.abs(lam).max()):
            return target, active, it, True
        active[idx[int(np.argmin(wrong))]] = 0
    return delta, active, max_iter, False


def _pdas(columns, lo, hi, scale, active, max_iter, tol):
    if active is None:
        active = np.where(lo > tol, 1, np.where(hi < -tol, -1, 0)).astype(np.int8)
    active = active.copy()
    for it in range(1, max_iter + 1):
        idx = np.flatnonzero(active)
        lam = np.zeros_like(lo)
        delta = np.zeros_like(lo)
        if idx.size:
            b = np.where(active[idx] > 0, lo[idx], hi[idx])
            cols = columns(idx)
            lam[idx] = np.linalg.solve(cols[idx], b)
            delta = cols @ lam[idx]
        with np.errstate(invalid="ignore"):  # infinite bounds compare cleanly
            new = np.where(scale * lam + (lo - delta) > tol, 1, np.where(scale * lam + (hi - delta) < -tol, -1, 0))
        new = new.astype(np.int8)
        if np.array_equal(new, active):
            return delta, active, it, True
        active = new
    return delta, active, max_iter, False
