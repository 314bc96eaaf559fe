"""Benchmark: the structure-exploiting minimum-jerk MPC against a naive CasADi Opti formulation of the same problem.

Both solve, tick by tick, the identical problems of a receding-horizon reach sequence of two hands (6 axes,
25 Hz, time to go shrinking to each target and then holding), with the same knot grid and bounds. Some reaches are
fast enough that the velocity bound clips them, so the QP path is part of the distribution; the report gives the
whole distribution and, for ``aihgm``, the closed-form and bounded ticks separately.

The naive formulation is the problem as a user would write it in ``casadi.Opti``: multiple shooting over all 6
axes, states at the knots and a quadratic jerk per segment as decision variables (so its optimum is the same
continuous one), exact integration as equality constraints, the bounds at the knots, solved by IPOPT. It is built
once per horizon length and re-solved with parameters (the cheaper of "rebuild" and "re-solve", so the speed-up
is conservative). All timings are on one thread (``OMP_NUM_THREADS=1`` etc. set before NumPy loads, when run
from a fresh process) with ``time.perf_counter``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import sys
import time

import numpy as np

from aihgm.components.min_jerk_mpc import MinimumJerkMPC, knot_segments

DT = 0.04
HORIZON_MAX = 50
P_BOUNDS = (-1.0, 1.0)  # m, hand position in the pelvis frame (a generous box)
V_BOUNDS = (-0.6, 0.6)  # m/s: clips the fast reaches
A_BOUNDS = (-4.0, 4.0)  # m/s^2

# (duration s, right hand xyz, left hand xyz) relative to a start pose; the short ones exceed V_BOUNDS
REACHES = [
    (1.2, (0.45, -0.25, 0.30), (0.45, 0.25, 0.30)),
    (0.8, (0.25, -0.45, 0.05), (0.20, 0.35, 0.10)),
    (2.4, (0.55, -0.10, 0.40), (0.50, 0.10, 0.45)),
    (0.6, (0.30, -0.30, 0.10), (0.35, 0.30, 0.05)),
]
HOLD_TICKS = 5


def problems(repeats: int = 1):
    """The reach sequence as the list of (state, target, time_to_go) the MPC sees, states from the MPC itself."""
    mpc = MinimumJerkMPC(dt=DT, horizon_max=HORIZON_MAX, p_bounds=P_BOUNDS, v_bounds=V_BOUNDS, a_bounds=A_BOUNDS)
    state, out = np.zeros((6, 3)), []
    for _ in range(repeats):
        for duration, right, left in REACHES + [(1.0, (0.0,) * 3, (0.0,) * 3)]:
            target = np.array(right + left)
            ticks = int(round(duration / DT))
            for k in range(ticks + HOLD_TICKS):
                ttg = max(duration - k * DT, 0.0)
                out.append((state.copy(), target, ttg))
                state, _ = mpc.step(state, target, ttg)
    return out


class NaiveOpti:
    """The same problem written directly in ``casadi.Opti`` (multiple shooting, IPOPT), cached per horizon."""

    def __init__(self, dt=DT, horizon_max=HORIZON_MAX):
        self.dt, self.horizon_max, self._built = dt, horizon_max, {}

    def _build(self, h):
        import casadi as ca

        opti = ca.Opti()
        n = h.size
        x0, x1 = opti.parameter(6, 3), opti.parameter(6, 3)
        hk = opti.parameter(1, n)
        h2, h3, h4, h5 = hk**2, hk**3, hk**4, hk**5
        cost, states = 0, []
        for axis in range(6):
            X, C = opti.variable(3, n + 1), opti.variable(3, n)
            p, v, a = X[0, :n], X[1, :n], X[2, :n]
            c0, c1, c2 = C[0, :], C[1, :], C[2, :]
            opti.subject_to(X[:, 0] == x0[axis, :].T)
            opti.subject_to(X[:, n] == x1[axis, :].T)
            # exact integration of the jerk c0 + c1 t + c2 t^2 over each segment
            opti.subject_to(X[0, 1:] == p + v * hk + a * h2 / 2 + c0 * h3 / 6 + c1 * h4 / 24 + c2 * h5 / 60)
            opti.subject_to(X[1, 1:] == v + a * hk + c0 * h2 / 2 + c1 * h3 / 6 + c2 * h4 / 12)
            opti.subject_to(X[2, 1:] == a + c0 * hk + c1 * h2 / 2 + c2 * h3 / 3)
            cost += ca.sum2(c0**2 * hk + c0 * c1 * h2 + (c1**2 + 2 * c0 * c2) * h3 / 3 + c1 * c2 * h4 / 2 + c2**2 * h5 / 5)
            if n > 1:
                for row, (lo, hi) in enumerate((P_BOUNDS, V_BOUNDS, A_BOUNDS)):
                    opti.subject_to(opti.bounded(lo, X[row, 1:n], hi))
            states.append(X)
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
        return opti, x0, x1, hk, states

    def prepare(self, time_to_go):
        """Build (once per horizon) the Opti problem for ``time_to_go``; returns its build time in seconds."""
        h = knot_segments(time_to_go, self.dt, self.horizon_max)
        key = (h.size, round(h[-1] / self.dt, 12))
        if key in self._built:
            return 0.0
        t0 = time.perf_counter()
        self._built[key] = self._build(h)
        return time.perf_counter() - t0

    def plan(self, state, target, time_to_go):
        """Knot states ``(n+1, 6, 3)``."""
        self.prepare(time_to_go)
        h = knot_segments(time_to_go, self.dt, self.horizon_max)
        opti, x0, x1, hs, states = self._built[(h.size, round(h[-1] / self.dt, 12))]
        tgt = np.asarray(target, float)
        if tgt.ndim == 1:
            tgt = np.stack([tgt, 0 * tgt, 0 * tgt], axis=-1)
        opti.set_value(x0, state)
        opti.set_value(x1, tgt)
        opti.set_value(hs, h[None, :])
        sol = opti.solve()
        return np.stack([np.asarray(sol.value(X)).T for X in states], axis=1)


def _stats(times):
    t = np.asarray(times) * 1e3
    if t.size == 0:
        return {"median_ms": None, "p99_ms": None, "n": 0}
    return {"median_ms": round(float(np.median(t)), 4), "p99_ms": round(float(np.percentile(t, 99)), 4),
            "max_ms": round(float(t.max()), 4), "n": int(t.size)}


def run(quick: bool = False) -> dict:
    """Time both formulations on the same problems; returns the JSON-able report."""
    repeats = 1 if quick else 5
    seq = problems(repeats)
    naive_seq = seq[:: 15 if quick else 3]
    log = sys.stderr

    mpc = MinimumJerkMPC(dt=DT, horizon_max=HORIZON_MAX, p_bounds=P_BOUNDS, v_bounds=V_BOUNDS, a_bounds=A_BOUNDS)
    mpc.prepare()  # start-up, not timed: gains and factorisations for the uniform horizons 1..horizon_max
    print(f"aihgm: {len(seq)} solves ...", file=log)
    fast, bounded, plans = [], [], []
    for state, target, ttg in seq:
        t0 = time.perf_counter()
        plan = mpc.plan(state, target, ttg)
        dt = time.perf_counter() - t0
        (bounded if plan.constrained_axes else fast).append(dt)
        plans.append(plan)

    print("aihgm with CasADi qpOASES for the bounded axes ...", file=log)
    casadi_mpc = MinimumJerkMPC(dt=DT, horizon_max=HORIZON_MAX, p_bounds=P_BOUNDS, v_bounds=V_BOUNDS, a_bounds=A_BOUNDS,
                                qp_solver="qpoases").prepare()
    casadi_times, casadi_err = [], 0.0
    for (state, target, ttg), plan in zip(seq, plans):
        if not plan.constrained_axes:
            continue
        t0 = time.perf_counter()
        other = casadi_mpc.plan(state, target, ttg)
        casadi_times.append(time.perf_counter() - t0)
        casadi_err = max(casadi_err, float(np.abs(other.positions - plan.positions).max()))

    print(f"naive Opti: {len(naive_seq)} solves ...", file=log)
    naive = NaiveOpti()
    naive_times, builds, err = [], [], 0.0
    index = {id(p): i for i, p in enumerate(seq)}
    for item in naive_seq:
        state, target, ttg = item
        build = naive.prepare(ttg)  # not timed: reported apart
        if build:
            builds.append(build)
        t0 = time.perf_counter()
        X = naive.plan(state, target, ttg)
        naive_times.append(time.perf_counter() - t0)
        err = max(err, float(np.abs(X[:, :, 0] - plans[index[id(item)]].positions).max()))

    ours = _stats(fast + bounded)
    baseline = _stats(naive_times)
    return {
        "problem": {"axes": 6, "dt": DT, "horizon_max": HORIZON_MAX, "p_bounds": P_BOUNDS, "v_bounds": V_BOUNDS,
                    "a_bounds": A_BOUNDS, "reaches": len(REACHES) + 1, "repeats": repeats,
                    "bounded_fraction": round(len(bounded) / len(seq), 3), "threads": 1},
        "aihgm": {**ours, "solver": "closed form + active set (numpy)"},
        "aihgm_closed_form": _stats(fast),
        "aihgm_bounded": {**_stats(bounded), "qp_iterations_max": max(p.iterations for p in plans),
                          "solvers": sorted({p.solver for p in plans})},
        "aihgm_bounded_casadi_qpoases": {**_stats(casadi_times), "max_position_difference_m": casadi_err,
                                         "solver": "same condensed QP, solved by CasADi conic/qpOASES (cached solver)"},
        "naive_opti": {**baseline, "solver": "casadi.Opti + ipopt, multiple shooting, built once per horizon (build not timed)",
                       "build_median_ms": round(1e3 * float(np.median(builds)), 1) if builds else None},
        "speedup_median": round(baseline["median_ms"] / ours["median_ms"], 1),
        "speedup_p99": round(baseline["p99_ms"] / ours["p99_ms"], 1),
        "max_position_difference_m": err,
        "quick": quick,
    }

