"""Kalman filtering against dynamax; Laplace / predictive coding against the exact linear-Gaussian update."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.messages.free_energy import gaussian_free_energy, gaussian_prediction_errors
from aihgm.components.impedance import impedance_torque
from aihgm.messages.gaussian import LinearGaussianParams, action_gradient, kalman_filter, laplace_update, reflex_torque

lgssm = pytest.importorskip("dynamax.linear_gaussian_ssm.inference")

NZ, NY, NU, T = 3, 2, 2, 20


def _spd(rng, n, scale=1.0):
    M = rng.normal(size=(n, n))
    return jnp.asarray((M @ M.T / n + 0.5 * np.eye(n)) * scale, dtype=jnp.float32)


def _params(seed=0, inputs=True):
    rng = np.random.default_rng(seed)
    f32 = lambda x: jnp.asarray(x, dtype=jnp.float32)  # noqa: E731
    F = f32(0.9 * np.linalg.qr(rng.normal(size=(NZ, NZ)))[0])
    return LinearGaussianParams(
        f32(rng.normal(size=NZ)), _spd(rng, NZ), F, _spd(rng, NZ, 0.3), f32(rng.normal(size=(NY, NZ))), _spd(rng, NY, 0.5),
        f32(rng.normal(size=(NZ, NU))) * inputs, f32(rng.normal(size=NZ)), f32(rng.normal(size=(NY, NU))) * inputs,
        f32(rng.normal(size=NY)),
    )


def _dynamax(p):
    return lgssm.ParamsLGSSM(
        lgssm.ParamsLGSSMInitial(p.initial_mean, p.initial_cov),
        lgssm.ParamsLGSSMDynamics(p.F, p.b, p.B, p.Q),
        lgssm.ParamsLGSSMEmissions(p.H, p.d, p.D, p.R),
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_kalman_filter_matches_dynamax(seed):
    p = _params(seed)
    rng = np.random.default_rng(seed + 5)
    y = jnp.asarray(rng.normal(size=(T, NY)), dtype=jnp.float32)
    u = jnp.asarray(rng.normal(size=(T, NU)), dtype=jnp.float32)
    ours, ref = kalman_filter(p, y, u), lgssm.lgssm_filter(_dynamax(p), y, u)
    np.testing.assert_allclose(np.asarray(ours.filtered_means), np.asarray(ref.filtered_means), atol=1e-4)
    np.testing.assert_allclose(np.asarray(ours.filtered_covariances), np.asarray(ref.filtered_covariances), atol=1e-4)
    np.testing.assert_allclose(float(ours.marginal_loglik), float(ref.marginal_loglik), atol=1e-4, rtol=1e-6)


@pytest.mark.parametrize("method,kw", [("gauss_newton", dict(num_iter=2)), ("gradient", dict(num_iter=600, step_size=0.05))])
def test_laplace_update_is_the_kalman_update_for_a_linear_likelihood(method, kw):
    p = _params(2, inputs=False)
    y = jnp.asarray(np.random.default_rng(0).normal(size=(1, NY)), dtype=jnp.float32)
    ref = lgssm.lgssm_filter(_dynamax(p), y, jnp.zeros((1, NU)))
    g = lambda x: p.H @ x + p.d  # noqa: E731
    res = laplace_update(g, y[0], p.initial_mean, jnp.linalg.inv(p.initial_cov), jnp.linalg.inv(p.R), method=method, **kw)
    np.testing.assert_allclose(np.asarray(res.mean), np.asarray(ref.filtered_means[0]), atol=1e-4)
    np.testing.assert_allclose(np.asarray(jnp.linalg.inv(res.precision)), np.asarray(ref.filtered_covariances[0]), atol=1e-4)
    # the Laplace free energy of a linear-Gaussian model is exactly -ln p(y)
    np.testing.assert_allclose(float(res.free_energy), -float(ref.marginal_loglik), atol=1e-3)


def test_predictive_coding_finds_a_stationary_point_of_free_energy_for_a_nonlinear_likelihood():
    g = lambda x: jnp.stack([jnp.sin(x[0]) + x[1] ** 2, jnp.tanh(x[0] * x[1])])  # noqa: E731
    eta, Pi_x, Pi_y = jnp.array([0.3, -0.2]), jnp.eye(2) * 2.0, jnp.diag(jnp.array([10.0, 5.0]))
    y = jnp.array([0.8, -0.1])
    gn = laplace_update(g, y, eta, Pi_x, Pi_y, num_iter=30)
    pc = laplace_update(g, y, eta, Pi_x, Pi_y, num_iter=3000, method="gradient", step_size=0.01)
    F = lambda mu: gaussian_free_energy(mu, [y], [g], [Pi_y], eta, Pi_x)  # noqa: E731
    assert float(jnp.abs(jax.grad(F)(gn.mean)).max()) < 1e-4
    np.testing.assert_allclose(np.asarray(pc.mean), np.asarray(gn.mean), atol=1e-3)
    errs = gaussian_prediction_errors(gn.mean, [y], [g], [Pi_y], eta, Pi_x)
    np.testing.assert_allclose(np.asarray(errs.errors[0]), np.asarray(gn.sensory_error), atol=1e-6)
    np.testing.assert_allclose(np.asarray(errs.weighted[0]), np.asarray(Pi_y @ gn.sensory_error), atol=1e-5)


def test_reflex_is_impedance_control_with_precisions_as_gains():
    rng = np.random.default_rng(0)
    q, qd, q_set = (jnp.asarray(rng.normal(size=5), dtype=jnp.float32) for _ in range(3))
    kp, kd = jnp.asarray(rng.uniform(10, 300, size=5), dtype=jnp.float32), jnp.asarray(rng.uniform(1, 20, size=5), dtype=jnp.float32)
    tau = reflex_torque(q, qd, q_set, kp, kd)
    np.testing.assert_allclose(np.asarray(tau), np.asarray(kp * (q_set - q) - kd * qd), rtol=1e-5, atol=1e-4)
    # it is -dF/da at a = 0 of the precision-weighted proprioceptive free energy (the active-inference reading)
    F = lambda a: 0.5 * jnp.sum(kp * (q + a - q_set) ** 2) + 0.5 * jnp.sum(kd * (qd + a) ** 2)  # noqa: E731
    np.testing.assert_allclose(np.asarray(action_gradient(F, jnp.zeros(5))), np.asarray(tau), rtol=1e-5, atol=1e-3)
    # doubling the position precision doubles the stiffness term
    tau2 = reflex_torque(q, jnp.zeros(5), q_set, 2 * kp, kd)
    np.testing.assert_allclose(np.asarray(tau2), np.asarray(2 * kp * (q_set - q)), rtol=1e-5, atol=1e-4)
    # with an effort limit it is the joint level's component, clipped, in NumPy as in JAX
    effort = np.full(5, 20.0, dtype=np.float32)
    clipped = reflex_torque(q, qd, q_set, kp, kd, effort)
    np.testing.assert_allclose(np.asarray(clipped), np.clip(np.asarray(tau), -20.0, 20.0), rtol=1e-6)
    assert np.any(np.abs(np.asarray(tau)) > 20.0)  # the clip is exercised
    ref = impedance_torque(np.asarray(q_set), np.asarray(q), np.asarray(qd), np.asarray(kp), np.asarray(kd), effort)
    np.testing.assert_allclose(np.asarray(clipped), ref, rtol=1e-6)
    assert isinstance(jax.jit(reflex_torque)(q, qd, q_set, kp, kd), jax.Array)

