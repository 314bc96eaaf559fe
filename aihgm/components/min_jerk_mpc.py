r"""Receding-horizon minimum-jerk MPC with bounds on position, velocity and acceleration (the arm level, 25 Hz).

The seed's formulation, per Cartesian axis (a hand is 3 axes, two hands 6, all solved in one call):

.. math::

    \min_u \int_0^T u^2\,dt \ \text{ s.t. }\ \dddot p = u,\ x(0) = x_0,\ x(T) = x_1,\
    lo \le x(t_k) \le hi \ \text{at the knots } t_1..t_{n-1},\qquad x = (p, \dot p, \ddot p).

**What is solved exactly.** The jerk is *not* restricted to be piecewise constant: given the knot states the
optimal jerk on each segment is the segment's quintic (:mod:`aihgm.components.min_jerk`), so the problem is a QP
in the interior knot states alone with cost :math:`J_f + \delta^\top\Lambda\delta` (:math:`\Lambda` the block
tridiagonal precision of the knots, :math:`\delta` the deviation from the unconstrained optimum) and the bounds
as simple bounds. Consequences, each tested:

* with no bound active, the plan *is* the continuous minimum-jerk quintic (Flash & Hogan 1985) at every knot and
  in between (:meth:`Plan.sample`), to rounding error; it is computed by the Gramian form (gains cached per
  horizon), vectorised over axes: the fast path, no QP;
* with a bound active, the axes whose unconstrained plan violates a bound are re-solved by a primal-dual
  active-set method on the cached inverse precision (:func:`~aihgm.components.min_jerk.box_qp`), warm started
  from the previous tick's active set, or, with ``qp_solver="qpoases"`` (any CasADi ``conic`` plugin), by CasADi
  with a cached solver per horizon; CasADi qpOASES is also the fallback should the active set not converge
  (measured here: qpOASES agrees with the active set to 1e-10; daqp and osqp to only 1e-4 and 2e-5 on the
  ill-conditioned knot precision, cond ~ 1e9 at 50 knots; qrqp and proxqp failed);
* bounds hold at the knots (every 40 ms, the points sent down as set points), not in between.

**Knots.** The first knot is always at ``dt`` (the applied step); the remaining time to go ``T - dt`` is split
in ``n - 1`` equal segments, ``n = clip(round(T/dt), 1, horizon_max)``: uniform ``dt`` steps when ``T`` is a
multiple of ``dt`` and ``T <= horizon_max dt``, coarser knots beyond (the target time is never moved).
``time_to_go`` below ``dt`` is raised to ``dt``; at the target at rest the plan is identically zero: it holds.

**Infeasibility.** The interior knot states are free variables, so with ``lo <= hi`` and the target inside the
bounds the QP is always feasible (a too-short time to go gives a large cost, not an empty set): no relaxation is
needed. Bounds with ``lo > hi``, a target outside the bounds, or non-finite inputs raise ``ValueError`` naming the
problem; a start state outside the bounds is allowed and pulled back inside by the first knot.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from scipy.linalg import cho_solve_banded, cholesky_banded

from aihgm.components.min_jerk import box_qp, interior_precision, min_jerk_gains, segment_costs

_NAMES = ("position", "velocity", "acceleration")
_ATOL = 1e-9  # SI units: a knot within this of a bound counts as on it


@contextlib.contextmanager
def _without_c_stdout():
    """File descriptor 1 sent to /dev/null: the PyPI CasADi's qpOASES prints its licence banner on stdout each time a
    solver is built, whatever its ``printLevel``."""
    libc = ctypes.CDLL(None)
    libc.fflush(None)
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved, 1)
        os.close(saved), os.close(null)


@dataclass(frozen=True)
class Plan:
    """A minimum-jerk plan for ``m`` axes over knots ``times`` (``n + 1`` of them, ``times[0] = 0``).

    ``positions``, ``velocities``, ``accelerations``: ``(n+1, m)`` knot states; ``jerk``: ``(n, m)`` mean jerk of
    each segment, :math:`(a_{k+1} - a_k)/h_k` (the exact jerk within a segment is a quadratic, see
    :meth:`sample`); ``axis_cost``: :math:`\\int u^2 dt` per axis, ``cost`` their sum; ``active_bounds``:
    ``(n+1, m, 3)`` which (p, v, a) bounds hold with equality at which knot; ``constrained_axes``: axes that went
    through the QP; ``solver``: ``"closed_form"``, or the solvers the constrained axes used, joined by ``+``
    (``"active_set"``, a CasADi plugin, or ``"active_set+qpoases"`` when one axis fell back).
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    jerk: np.ndarray
    axis_cost: np.ndarray
    active_bounds: np.ndarray
    constrained_axes: tuple
    solver: str
    iterations: int = 0

    @property
    def cost(self) -> float:
        return float(self.axis_cost.sum())

    @property
    def states(self) -> np.ndarray:
        """Knot states ``(n+1, m, 3)``."""
        return np.stack([self.positions, self.velocities, self.accelerations], axis=-1)

    def sample(self, t):
        """Exact state ``(..., m, 3)`` at times ``t`` (clipped to ``[0, T]``): the quintic of each segment."""
        t = np.clip(np.asarray(t, float), 0.0, self.times[-1])
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        h = self.times[k + 1] - self.times[k]
        F, G = min_jerk_gains(np.ravel(t - self.times[k]), np.ravel(h))
        X = self.states
        kk = np.ravel(k)
        out = np.einsum("sij,smj->smi", F, X[kk]) + np.einsum("sij,smj->smi", G, X[kk + 1])
        return out.reshape(np.shape(t) + out.shape[1:])


def knot_segments(time_to_go: float, dt: float, horizon_max: int) -> np.ndarray:
    """Segment lengths ``h`` (n,) for a horizon ``time_to_go`` (see the module docstring)."""
    T = max(float(time_to_go), dt)
    n = int(np.clip(round(T / dt), 1, horizon_max))
    if n == 1 or T <= dt * (1 + 1e-9):
        return np.array([T])
    return np.concatenate([[dt], np.full(n - 1, (T - dt) / (n - 1))])


def _bounds(name, value, n_axes):
    if value is None:
        value = (-np.inf, np.inf)
    b = np.asarray(value, float)
    if b.shape == (2,):
        b = np.tile(b, (n_axes or 1, 1))
    if b.ndim != 2 or b.shape[1] != 2 or (n_axes and b.shape[0] != n_axes):
        raise ValueError(f"{name}: expected shape (2,) or ({n_axes or 'n_axes'}, 2), got {b.shape}")
    if np.isnan(b).any():
        raise ValueError(f"{name}: NaN in bounds")
    bad = np.flatnonzero(b[:, 0] > b[:, 1])
    if bad.size:
        raise ValueError(f"{name}: lower bound above upper bound on axis {int(bad[0])}: {b[bad[0]].tolist()}")
    return b


class _Grid:
    """Everything that depends only on the knot segments: times, Gramian gains, the factorised knot precision."""

    def __init__(self, h: np.ndarray, dt: float):
        self.h, self.n, self._dt = h, h.size, dt
        self.times = np.concatenate([[0.0], np.cumsum(h)])
        self.times[-1] = h.sum()
        self.F, self.G = min_jerk_gains(self.times, self.times[-1])
        self._chol = None
        self._cols: dict = {}
        self.casadi: dict = {}

    @property
    def H(self):
        """Knot precision in scaled units (time unit ``dt``: state (p, dt v, dt^2 a)), dense."""
        return interior_precision(self.h / self._dt)

    def factorise(self):
        """Banded Cholesky factor of the scaled precision (cached) and ``1/diag``."""
        if self._chol is None:
            ab = interior_precision(self.h / self._dt, banded=True)
            self._chol = (cholesky_banded(ab), 1.0 / ab[-1])
        return self._chol

    def columns(self, idx):
        """Columns ``idx`` of the inverse precision, from the cached factor; each column is solved once."""
        missing = [i for i in idx.tolist() if i not in self._cols]
        if missing:
            E = np.zeros((self.factorise()[1].size, len(missing)))
            E[missing, np.arange(len(missing))] = 1.0
            X = cho_solve_banded((self._chol[0], False), E)
            for k, i in enumerate(missing):
                self._cols[i] = X[:, k]
        return np.stack([self._cols[i] for i in idx.tolist()], axis=1)


class MinimumJerkMPC:
    """Minimum-jerk MPC for ``n_axes`` decoupled Cartesian axes with knot bounds on p, v, a.

    ``p_bounds``, ``v_bounds``, ``a_bounds``: ``(lo, hi)`` for all axes or ``(n_axes, 2)``; ``None`` = unbounded.
    ``qp_solver``: ``"active_set"`` (default) or a CasADi ``conic`` plugin (``"qpoases"``, ``"osqp"``, ...). The object holds only caches (gains per horizon, CasADi solvers, the last active sets as warm starts);
    a plan is a function of its arguments.
    """

    def __init__(self, dt=0.04, horizon_max=50, p_bounds=None, v_bounds=None, a_bounds=None, n_axes=None,
                 qp_solver="active_set", warm_start=True, cache_size=256):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive and finite, got {dt}")
        if int(horizon_max) < 1:
            raise ValueError(f"horizon_max must be >= 1, got {horizon_max}")
        self.dt, self.horizon_max, self.n_axes = float(dt), int(horizon_max), n_axes
        b = [_bounds(n, v, n_axes) for n, v in (("p_bounds", p_bounds), ("v_bounds", v_bounds), ("a_bounds", a_bounds))]
        rows = max(x.shape[0] for x in b)
        if any(x.shape[0] not in (1, rows) for x in b):
            raise ValueError(f"bounds disagree on the number of axes: {[x.shape[0] for x in b]}")
        b = [np.broadcast_to(x, (rows, 2)) for x in b]
        self.lo = np.stack([x[:, 0] for x in b], axis=-1)  # (rows, 3)
        self.hi = np.stack([x[:, 1] for x in b], axis=-1)
        self.qp_solver, self.warm_start = qp_solver, warm_start
        self._grids: OrderedDict = OrderedDict()
        self._cache_size = cache_size
        self._warm: dict = {}

    def prepare(self) -> "MinimumJerkMPC":
        """Build the caches of the uniform horizons ``k dt``, ``k = 1..horizon_max`` (start-up work; optional)."""
        for k in range(1, self.horizon_max + 1):
            grid = self._grid(k * self.dt)
            if grid.n > 1:
                grid.factorise()
        return self

    # -- caches -------------------------------------------------------------------------------------------------
    def _grid(self, time_to_go) -> _Grid:
        h = knot_segments(time_to_go, self.dt, self.horizon_max)
        key = (h.size, round(float(h[-1]) / self.dt, 12), round(float(h[0]) / self.dt, 12))
        grid = self._grids.get(key)
        if grid is None:
            grid = self._grids[key] = _Grid(h, self.dt)
            if len(self._grids) > self._cache_size:
                self._grids.popitem(last=False)
        else:
            self._grids.move_to_end(key)
        return grid

    def _casadi_solve(self, grid: _Grid, lo, hi, plugin):
        import casadi as ca

        solver = grid.casadi.get(plugin)
        if solver is None:
            H = ca.DM(grid.H)
            opts = {"error_on_fail": False}
            opts.update({"qrqp": {"print_iter": False, "print_header": False, "print_info": False},
                         "qpoases": {"printLevel": "none"},
                         "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000}}
                         }.get(plugin, {}))
            with _without_c_stdout():
                solver = ca.conic("min_jerk", plugin, {"h": H.sparsity(), "a": ca.Sparsity(0, lo.size)}, opts)
            grid.casadi[plugin] = solver
        res = solver(h=grid.H, g=np.zeros(lo.size), lbx=lo, ubx=hi, lba=ca.DM(0, 1), uba=ca.DM(0, 1))
        if not solver.stats().get("success", False):
            raise RuntimeError(f"CasADi {plugin} failed on the minimum-jerk QP: {solver.stats().get('return_status')}")
        return np.clip(np.asarray(res["x"]).ravel(), lo, hi)

    # -- the solve ----------------------------------------------------------------------------------------------
    def plan(self, state, target, time_to_go) -> Plan:
        """Plan from ``state`` ``(m, 3)`` (p, v, a per axis) to ``target`` (``(m,)`` positions at rest, or ``(m, 3)``)
        arriving after ``time_to_go`` seconds."""
        x0 = np.array(state, dtype=float, ndmin=2)
        if x0.ndim != 2 or x0.shape[1] != 3:
            raise ValueError(f"state: expected shape (n_axes, 3) of (p, v, a), got {np.shape(state)}")
        m = x0.shape[0]
        x1 = np.asarray(target, dtype=float)
        if x1.shape == (m,):
            x1 = np.stack([x1, np.zeros(m), np.zeros(m)], axis=-1)
        if x1.shape != (m, 3):
            raise ValueError(f"target: expected shape ({m},) or ({m}, 3), got {x1.shape}")
        if not (np.isfinite(x0).all() and np.isfinite(x1).all() and np.isfinite(time_to_go)):
            raise ValueError("state, target and time_to_go must be finite")
        if self.lo.shape[0] not in (1, m):
            raise ValueError(f"state has {m} axes but the bounds are for {self.lo.shape[0]}")
        lo, hi = np.broadcast_to(self.lo, (m, 3)), np.broadcast_to(self.hi, (m, 3))
        out = (x1 < lo - _ATOL) | (x1 > hi + _ATOL)
        if out.any():
            i, c = map(int, np.argwhere(out)[0])
            raise ValueError(f"target {_NAMES[c]} {x1[i, c]:g} on axis {i} is outside its bounds "
                             f"[{lo[i, c]:g}, {hi[i, c]:g}]")

        grid = self._grid(time_to_go)
        X = np.einsum("kij,mj->kmi", grid.F, x0) + np.einsum("kij,mj->kmi", grid.G, x1)
        X[0], X[-1] = x0, x1
        used, iterations, constrained = set(), 0, ()
        if grid.n > 1:
            inner = X[1:-1]
            viol = ((inner < lo - _ATOL) | (inner > hi + _ATOL)).any(axis=(0, 2))
            constrained = tuple(int(a) for a in np.flatnonzero(viol))
            scale = np.array([1.0, self.dt, self.dt**2])
            for a in constrained:
                zf = (inner[:, a, :] * scale).ravel()
                lo_s = np.tile(lo[a] * scale, grid.n - 1) - zf
                hi_s = np.tile(hi[a] * scale, grid.n - 1) - zf
                delta, it = None, 0
                if self.qp_solver == "active_set":
                    guess = self._warm_guess(a, grid.n) if self.warm_start else None
                    delta, active, it, ok = box_qp(grid.columns, lo_s, hi_s, grid.factorise()[1], guess)
                    if ok:
                        delta = np.clip(delta, lo_s, hi_s)
                        self._warm[a] = active
                        used.add("active_set")
                    else:
                        delta = None
                if delta is None:
                    plugin = "qpoases" if self.qp_solver == "active_set" else self.qp_solver
                    delta = self._casadi_solve(grid, lo_s, hi_s, plugin)
                    used.add(plugin)
                    self._warm.pop(a, None)
                iterations += it
                X[1:-1, a, :] = (zf + delta).reshape(grid.n - 1, 3) / scale
            for a in set(self._warm) - set(constrained):
                del self._warm[a]
        on = np.zeros(X.shape, bool)
        on[1:-1] = (np.abs(X[1:-1] - lo) <= _ATOL) | (np.abs(X[1:-1] - hi) <= _ATOL)
        axis_cost = segment_costs(X[:-1], X[1:], grid.h[:, None]).sum(axis=0)
        return Plan(times=grid.times, positions=X[..., 0], velocities=X[..., 1], accelerations=X[..., 2],
                    jerk=np.diff(X[..., 2], axis=0) / grid.h[:, None], axis_cost=axis_cost, active_bounds=on,
                    constrained_axes=constrained, solver="+".join(sorted(used)) or "closed_form", iterations=iterations)

    def _warm_guess(self, axis, n):
        prev = self._warm.get(axis)
        if prev is None:
            return None
        guess = np.zeros(3 * (n - 1), np.int8)
        shifted = prev[3:]  # the previous plan's knots, one tick later
        k = min(guess.size, shifted.size)
        guess[:k] = shifted[:k]
        return guess

    def step(self, state, target, time_to_go):
        """One receding-horizon tick: plan, apply the first ``dt`` of it exactly; returns ``(next_state, plan)``."""
        plan = self.plan(state, target, time_to_go)
        if abs(plan.times[1] - self.dt) <= 1e-12 * self.dt:
            return plan.states[1], plan
        return plan.sample(self.dt), plan
