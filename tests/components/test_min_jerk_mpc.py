"""Minimum-jerk MPC: closed forms agree, bounds hold, references agree, the receding horizon arrives and holds."""

import numpy as np
import pytest

from aihgm.components.min_jerk import (
    box_qp,
    interior_precision,
    min_jerk_states,
    quintic,
    quintic_coefficients,
    segment_costs,
)
from aihgm.components.min_jerk_mpc import MinimumJerkMPC, knot_segments

DT = 0.04


def _random_states(rng, m=6):
    return rng.normal(size=(m, 3)) * [0.3, 0.5, 2.0]


def test_quintic_rest_to_rest_is_flash_hogan_and_meets_boundary_conditions():
    rng = np.random.default_rng(0)
    T, tau = 1.3, np.linspace(0, 1, 41)
    p, *_ = quintic([[0.2, 0, 0]], [[0.7, 0, 0]], T, tau * T)
    np.testing.assert_allclose(p[:, 0], 0.2 + 0.5 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), atol=1e-12)
    x0, x1 = _random_states(rng), _random_states(rng)
    for t, x in ((0.0, x0), (T, x1)):
        p, v, a, _ = quintic(x0, x1, T, t)
        np.testing.assert_allclose(np.stack([p, v, a], -1), x, atol=1e-10)
    assert quintic_coefficients(x0, x1, T).shape == (6, 6)


def test_gramian_form_and_cost_equal_the_quintic():
    rng = np.random.default_rng(1)
    x0, x1, T = _random_states(rng), _random_states(rng), 0.9
    t = np.linspace(0, T, 37)
    p, v, a, _ = quintic(x0, x1, T, t)
    np.testing.assert_allclose(min_jerk_states(x0, x1, T, t), np.stack([p, v, a], -1), atol=1e-10)
    tt = np.linspace(0, T, 400001)
    *_, j = quintic(x0, x1, T, tt)
    np.testing.assert_allclose(segment_costs(x0, x1, T), np.trapezoid(j**2, tt, axis=0), rtol=1e-8)


@pytest.mark.parametrize("time_to_go", [1.2, 0.8, 1.01, 0.05, 3.7])  # multiple of dt, not, shorter than 2 dt, capped
def test_unbounded_plan_is_the_minimum_jerk_quintic(time_to_go):
    rng = np.random.default_rng(2)
    x0, x1 = _random_states(rng), _random_states(rng)
    loose = MinimumJerkMPC(dt=DT, p_bounds=(-50, 50), v_bounds=(-500, 500), a_bounds=(-5e3, 5e3))
    for mpc in (MinimumJerkMPC(dt=DT), loose):
        plan = mpc.plan(x0, x1, time_to_go)
        assert plan.solver == "closed_form" and not plan.active_bounds.any()
        assert plan.times[-1] == pytest.approx(time_to_go)
        assert len(plan.times) - 1 == min(max(round(time_to_go / DT), 1), 50)
        p, v, a, j = quintic(x0, x1, time_to_go, plan.times)
        np.testing.assert_allclose(plan.states, np.stack([p, v, a], -1), atol=1e-6, rtol=0)
        t = np.linspace(0, time_to_go, 97)  # between the knots too
        p, v, a, _ = quintic(x0, x1, time_to_go, t)
        np.testing.assert_allclose(plan.sample(t), np.stack([p, v, a], -1), atol=1e-6, rtol=0)
        np.testing.assert_allclose(plan.axis_cost, segment_costs(x0, x1, time_to_go), rtol=1e-8)


def _fast_reach():
    # a 0.4 m reach in 1.2 s peaks at 0.625 m/s; 0.4 m/s clips it
    x0 = np.zeros((6, 3))
    target = np.array([0.4, -0.1, 0.2, 0.35, 0.0, 0.05])
    return x0, target, 1.2, (-0.4, 0.4)


def test_velocity_bound_is_respected_and_costs_no_less():
    x0, target, T, vb = _fast_reach()
    free = MinimumJerkMPC(dt=DT).plan(x0, target, T)
    plan = MinimumJerkMPC(dt=DT, v_bounds=vb).plan(x0, target, T)
    assert np.abs(free.velocities).max() > 0.6
    assert set(plan.constrained_axes) == {0, 3} and plan.solver == "active_set"
    assert np.abs(plan.velocities).max() <= vb[1] + 1e-9
    assert plan.active_bounds[:, [0, 3], 1].any() and not plan.active_bounds[:, [1, 2, 4, 5]].any()
    assert np.all(plan.axis_cost >= free.axis_cost - 1e-9 * free.axis_cost)
    assert plan.axis_cost[0] > 1.5 * free.axis_cost[0]
    np.testing.assert_allclose(plan.axis_cost[[1, 2, 4, 5]], free.axis_cost[[1, 2, 4, 5]], rtol=1e-12)
    np.testing.assert_allclose(plan.states[[0, -1]], free.states[[0, -1]], atol=1e-12)
    assert np.isfinite(plan.states).all()


def test_active_set_agrees_with_casadi_qpoases():
    # position (overshoot), velocity and acceleration bounds active; PDAS cycles on axis 0 and the primal
    # active-set fallback finishes it
    x0 = np.array([[0.3, 0.4, 0.0], [0.0, 0.0, 0.0], [0.3, -0.5, 1.0]])
    target = np.array([0.37, 0.36, 0.0])
    bounds = dict(p_bounds=(-0.05, 0.38), v_bounds=(-0.45, 0.45), a_bounds=(-1.2, 1.2))
    ours = MinimumJerkMPC(dt=DT, **bounds).plan(x0, target, 1.2)
    ref = MinimumJerkMPC(dt=DT, qp_solver="qpoases", **bounds).plan(x0, target, 1.2)
    assert ref.solver == "qpoases" and ours.solver == "active_set"
    assert ours.active_bounds.any(axis=(0, 1)).all()
    np.testing.assert_allclose(ours.states, ref.states, atol=1e-8)
    np.testing.assert_allclose(ours.axis_cost, ref.axis_cost, rtol=1e-8)


def test_bounded_plan_agrees_with_a_naive_multiple_shooting_reference():
    from aihgm.bench.mpc import A_BOUNDS, P_BOUNDS, V_BOUNDS, NaiveOpti

    mpc = MinimumJerkMPC(dt=DT, p_bounds=P_BOUNDS, v_bounds=V_BOUNDS, a_bounds=A_BOUNDS)
    naive = NaiveOpti(dt=DT)
    x0 = np.zeros((6, 3))
    target = np.array([0.9, -0.85, 0.3, 0.8, 0.1, -0.9])
    for T in (0.8, 2.6):  # uniform knots, and coarser knots beyond the capped horizon
        plan = mpc.plan(x0, target, T)
        assert plan.constrained_axes
        np.testing.assert_allclose(plan.states, naive.plan(x0, target, T), atol=1e-6)


def test_receding_horizon_reaches_the_target_and_holds():
    mpc = MinimumJerkMPC(dt=DT, p_bounds=(-1, 1), v_bounds=(-0.5, 0.5), a_bounds=(-3, 3))
    state, target, T = np.zeros((6, 3)), np.array([0.45, -0.25, 0.3, 0.45, 0.25, 0.3]), 1.0
    ticks, bounded = int(round(T / DT)), 0
    for k in range(ticks + 10):
        state, plan = mpc.step(state, target, max(T - k * DT, 0.0))
        bounded += bool(plan.constrained_axes)
        assert np.isfinite(state).all()
        assert np.all(np.abs(state[:, 1]) <= 0.5 + 1e-9) and np.all(np.abs(state[:, 2]) <= 3 + 1e-9)
        if k >= ticks - 1:  # arrived: exactly at rest on the target, and stays there
            np.testing.assert_allclose(state, np.stack([target, 0 * target, 0 * target], -1), atol=1e-9)
    assert bounded > 0


def test_unbounded_receding_horizon_follows_the_first_quintic():
    """Bellman: re-planning from the state the plan predicted reproduces the same quintic, tick by tick."""
    rng = np.random.default_rng(4)
    x0, x1, T = _random_states(rng), _random_states(rng), 1.0
    mpc, state = MinimumJerkMPC(dt=DT), x0
    for k in range(1, 25):
        state, _ = mpc.step(state, x1, T - (k - 1) * DT)
        p, v, a, _ = quintic(x0, x1, T, k * DT)
        np.testing.assert_allclose(state, np.stack([p, v, a], -1), atol=1e-8)


def test_short_remainder_step_samples_the_quintic():
    rng = np.random.default_rng(5)
    x0, x1 = _random_states(rng), _random_states(rng)
    state, plan = MinimumJerkMPC(dt=DT).step(x0, x1, 0.05)  # one segment of 50 ms; the step is 40 ms of it
    assert len(plan.times) == 2
    p, v, a, _ = quintic(x0, x1, 0.05, DT)
    np.testing.assert_allclose(state, np.stack([p, v, a], -1), atol=1e-9)


def test_infeasible_inputs_raise_clear_errors():
    mpc = MinimumJerkMPC(dt=DT, p_bounds=(-0.5, 0.5), v_bounds=(-1, 1))
    x0 = np.zeros((3, 3))
    with pytest.raises(ValueError, match="target position 0.8 on axis 1 is outside"):
        mpc.plan(x0, [0.0, 0.8, 0.0], 1.0)
    with pytest.raises(ValueError, match="target velocity"):
        mpc.plan(x0, [[0, 2, 0], [0, 0, 0], [0, 0, 0]], 1.0)
    with pytest.raises(ValueError, match="lower bound above upper"):
        MinimumJerkMPC(v_bounds=(1.0, -1.0))
    with pytest.raises(ValueError, match="finite"):
        mpc.plan(np.full((3, 3), np.nan), [0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="finite"):
        mpc.plan(x0, [0, 0, 0], float("nan"))
    with pytest.raises(ValueError, match="axes"):
        MinimumJerkMPC(p_bounds=[(-1, 1)] * 6).plan(x0, [0, 0, 0], 1.0)


def test_too_short_time_and_state_outside_bounds_stay_finite_and_bounded_at_the_knots():
    """The knot states are free variables: these are feasible QPs (large cost), never NaN or an exception."""
    mpc = MinimumJerkMPC(dt=DT, p_bounds=(-0.5, 0.5), v_bounds=(-0.2, 0.2), a_bounds=(-1, 1))
    plan = mpc.plan(np.zeros((3, 3)), [0.5, -0.5, 0.1], 0.12)  # 0.5 m in 0.12 s at 0.2 m/s: impossible continuously
    assert np.isfinite(plan.states).all() and np.isfinite(plan.cost)
    assert np.abs(plan.velocities[1:-1]).max() <= 0.2 + 1e-9
    outside = np.array([[0.9, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    plan = mpc.plan(outside, [0.0, 0.0, 0.0], 1.0)
    assert np.isfinite(plan.states).all() and np.all(np.abs(plan.positions[1:]) <= 0.5 + 1e-9)


def test_hold_at_the_target_is_identically_zero():
    mpc = MinimumJerkMPC(dt=DT, v_bounds=(-0.5, 0.5))
    at = np.stack([np.array([0.1, 0.2, 0.3]), np.zeros(3), np.zeros(3)], -1)
    state, plan = mpc.step(at, at[:, 0], 0.0)
    np.testing.assert_array_equal(state, at)
    assert plan.cost == 0.0


def test_box_qp_kkt_on_a_random_problem():
    rng = np.random.default_rng(6)
    h = knot_segments(1.0, DT, 50) / DT
    S = np.linalg.inv(interior_precision(h))
    lo, hi = rng.uniform(-1, 0.3, S.shape[0]), rng.uniform(0.5, 2, S.shape[0])
    lo[::7], hi[1::5] = -np.inf, np.inf
    delta, active, _, ok = box_qp(lambda i: S[:, i], lo, hi, 1 / np.diag(interior_precision(h)))
    assert ok and np.all(delta >= lo - 1e-12) and np.all(delta <= hi + 1e-12)
    lam = interior_precision(h) @ delta  # stationarity: multipliers only on active bounds, with the right sign
    scale = np.abs(lam).max()
    assert np.all(np.abs(lam[active == 0]) <= 1e-7 * scale)
    assert np.all(lam[active > 0] >= -1e-7 * scale) and np.all(lam[active < 0] <= 1e-7 * scale)
    assert np.any(active != 0)  # the problem does bind
    np.testing.assert_allclose(delta[active > 0], lo[active > 0], atol=1e-12)  # +1: on the lower bound
    np.testing.assert_allclose(delta[active < 0], hi[active < 0], atol=1e-12)  # -1: on the upper bound


def test_bench_quick_reports_both_formulations():
    from aihgm.bench.mpc import run

    out = run(quick=True)
    for key in ("aihgm", "naive_opti"):
        assert {"median_ms", "p99_ms", "n"} <= set(out[key]) and out[key]["n"] > 0
    assert out["speedup_median"] == round(out["naive_opti"]["median_ms"] / out["aihgm"]["median_ms"], 1)
    assert 0 < out["problem"]["bounded_fraction"] < 1
    assert out["max_position_difference_m"] < 1e-6
