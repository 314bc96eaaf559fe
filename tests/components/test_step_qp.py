"""The capture step's QP (location and timing from the DCM) on hand-made DCM states."""

import numpy as np
import pytest

from aihgm.components.locomotion.step_qp import StepWeights, _box_qp, choose_step, reach_regions, solve_step

OMEGA = 3.3  # 1/s, √(g/z) at z ≈ 0.9 m
U0 = np.zeros(2)  # the stance foot (its frame)
U_NOM, T_NOM = np.array([0.3, 0.25]), 0.6  # the left foot's nominal step, landing in 0.6 s
B_NOM = np.array([-0.05, -0.08])  # the nominal DCM offset at touchdown
LEFT = reach_regions(+1.0, forward=0.6, backward=0.4, width_min=0.18, width_max=0.55, cross=0.25, cross_clearance=0.2)


def nominal_dcm():
    """The DCM now that makes the nominal step viable: u_nom + b_nom = u0 + (ξ − u0) e^{ωT}."""
    return U0 + (U_NOM + B_NOM - U0) * np.exp(-OMEGA * T_NOM)


def test_the_box_qp_is_exact_against_a_dense_grid():
    rng = np.random.default_rng(0)
    for _ in range(20):
        A = rng.normal(size=(3, 3))
        H, g = A @ A.T + 0.1 * np.eye(3), rng.normal(size=3) * 3
        lower, upper = -rng.uniform(0.1, 1, 3), rng.uniform(0.1, 1, 3)
        z, value = _box_qp(H, g, lower, upper)
        grid = np.stack(np.meshgrid(*[np.linspace(lower[i], upper[i], 41) for i in range(3)]), -1).reshape(-1, 3)
        values = 0.5 * np.einsum("ni,ij,nj->n", grid, H, grid) + grid @ g
        assert np.all((lower - 1e-12 <= z) & (z <= upper + 1e-12))
        assert value <= values.min() + 1e-12  # no grid point beats it


def test_an_undisturbed_dcm_keeps_the_nominal_step_and_timing():
    step = solve_step(nominal_dcm(), U0, U_NOM, B_NOM, T_NOM, OMEGA, (0.25, 1.0), LEFT[0])
    assert np.allclose(step.location, U_NOM, atol=1e-9) and step.time == pytest.approx(T_NOM, abs=1e-9)
    assert np.allclose(step.offset, B_NOM, atol=1e-9) and step.cost == pytest.approx(0.0, abs=1e-9)


def test_a_push_from_behind_lands_the_step_further_and_sooner_with_the_offset_kept():
    xi = nominal_dcm() + np.array([0.12, 0.0])  # Δv ≈ 0.4 m/s forward: ξ moves Δv/ω
    step = solve_step(xi, U0, U_NOM, B_NOM, T_NOM, OMEGA, (0.25, 1.0), LEFT[0])
    assert step.location[0] > U_NOM[0] + 0.05 and step.time < T_NOM - 0.05  # further and sooner
    assert np.linalg.norm(step.offset - B_NOM) < 0.02  # a viable touchdown
    # sooner, the lateral DCM has run out less: the foot lands further in, where the same lateral offset needs it
    assert 0.18 <= step.location[1] < U_NOM[1]


def test_a_step_beyond_the_legs_reach_is_clipped_and_the_rest_left_in_the_offset():
    xi = nominal_dcm() + np.array([0.5, 0.0])  # far more than one step can take
    step = solve_step(xi, U0, U_NOM, B_NOM, T_NOM, OMEGA, (0.25, 1.0), LEFT[0])
    assert step.location[0] == pytest.approx(0.6) and step.time == pytest.approx(0.25)  # as far and as soon as it can
    assert step.offset[0] - B_NOM[0] > 0.2  # the next steps must take the rest


def test_a_push_toward_the_stance_side_takes_a_crossing_step_when_it_may():
    """The left foot swings while the robot is pushed to the right (toward the stance foot): its own side can only
    land left of the stance foot; a crossing step lands in front of it, on its right."""
    xi = nominal_dcm() + np.array([0.0, -0.2])
    own = choose_step(xi, U0, U_NOM, B_NOM, T_NOM, OMEGA, (0.25, 1.0), LEFT[:1])
    crossing = choose_step(xi, U0, U_NOM, B_NOM, T_NOM, OMEGA, (0.25, 1.0), LEFT)
    assert own.region == 0 and own.location[1] == pytest.approx(0.18)  # against the inner limit
    assert crossing.region in (1, 2) and crossing.location[1] < 0.0 and abs(crossing.location[0]) >= 0.2 - 1e-9
    assert crossing.cost < own.cost and np.linalg.norm(crossing.offset - B_NOM) < np.linalg.norm(own.offset - B_NOM)


def test_bad_timing_is_named():
    with pytest.raises(ValueError, match="T_min <= T_max"):
        solve_step(nominal_dcm(), U0, U_NOM, B_NOM, T_NOM, OMEGA, (1.0, 0.5), LEFT[0])


def test_the_nearest_reachable_foothold_is_the_plain_clip_without_crossing_and_may_cross_with_it():
    from aihgm.components.locomotion.step_qp import nearest_in_regions

    own = reach_regions(+1.0, forward=0.55, backward=0.4, width_min=0.17, width_max=0.45)
    wanted = np.array([0.35, -0.1])  # the left foot wanted right of the stance foot, ahead of it
    assert np.allclose(nearest_in_regions(wanted, own), [0.35, 0.17])  # against the inner limit
    crossing = reach_regions(+1.0, 0.55, 0.4, 0.17, 0.45, cross=0.1, cross_clearance=0.25)
    assert np.allclose(nearest_in_regions(wanted, crossing), [0.35, -0.1])  # in front of the stance foot, crossed
    assert np.allclose(nearest_in_regions(np.array([0.05, 0.05]), crossing), [0.05, 0.17])  # beside it: not crossed
    assert np.allclose(nearest_in_regions(np.array([0.6, 0.3]), own), [0.55, 0.3])
