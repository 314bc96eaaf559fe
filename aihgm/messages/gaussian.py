r"""Belief updates for Gaussian (continuous) state factors, and action as a gradient of free energy.

- :func:`kalman_filter` -- exact filtering for linear-Gaussian levels
  :math:`z_{t} = F z_{t-1} + B u_t + b + w`, :math:`y_t = H z_t + D u_t + d + v`, with the marginal log likelihood
  :math:`\ln p(y_{1:T} \mid u_{1:T})` (Kalman 1960; Särkkä 2013, "Bayesian Filtering and Smoothing", §4.3). The
  conventions are those of dynamax's ``lgssm_filter`` (the first step conditions the initial prior directly).
- :func:`laplace_update` -- for nonlinear likelihoods :math:`y = g(x) + v`, the Laplace (variational Gaussian)
  update of a Gaussian prior :math:`N(\eta, \Pi_x^{-1})`. ``method="gradient"`` is predictive coding: gradient
  descent of the free energy on precision-weighted prediction errors (Rao & Ballard 1999; Friston 2005;
  Bogacz 2017),

  .. math:: \dot\mu = -\partial_\mu F = J^\top \Pi_y (y - g(\mu)) - \Pi_x (\mu - \eta),

  ``method="gauss_newton"`` takes Newton steps with the Gauss-Newton Hessian :math:`J^\top \Pi_y J + \Pi_x`
  (the iterated extended Kalman update; exact in one step when ``g`` is linear). The posterior precision is
  that Hessian at the mode (Friston et al. 2007).
- :func:`action_gradient` / :func:`reflex_torque` -- active inference: action changes sensations so as to
  descend the same free energy, :math:`\dot a = -\partial_a F = -(\partial_a y)^\top \Pi_y \varepsilon_y`
  (Friston et al. 2010, "Action and behavior: a free-energy formulation", Biol. Cybern. 102:227). For a joint whose
  proprioceptive prediction is a set point :math:`q_d` (and zero velocity) with precisions :math:`\pi_q, \pi_{\dot q}`
  and a torque that moves the sensed state along itself, this is exactly impedance control
  :math:`\tau = \pi_q (q_d - q) - \pi_{\dot q}\,\dot q`: stiffness and damping *are* precisions (Adams, Shipp &
  Friston 2013, "Predictions not commands").
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

__all__ = [
    "LinearGaussianParams",
    "KalmanFiltered",
    "kalman_filter",
    "kalman_predict",
    "kalman_update",
    "LaplaceResult",
    "laplace_update",
    "action_gradient",
    "reflex_torque",
]


class LinearGaussianParams(NamedTuple):
    r"""A time-invariant linear-Gaussian level (dynamax's ``ParamsLGSSM`` in flat form).

    :math:`z_1 \sim N(m_0, P_0)`, :math:`z_{t} = F z_{t-1} + B u_{t} + b + N(0, Q)`,
    :math:`y_t = H z_t + D u_t + d + N(0, R)`.
    """

    initial_mean: jax.Array
    initial_cov: jax.Array
    F: jax.Array
    Q: jax.Array
    H: jax.Array
    R: jax.Array
    B: jax.Array | None = None
    b: jax.Array | None = None
    D: jax.Array | None = None
    d: jax.Array | None = None


class KalmanFiltered(NamedTuple):
    marginal_loglik: jax.Array  #: :math:`\ln p(y_{1:T} \mid u_{1:T})`
    filtered_means: jax.Array  #: ``(T, state_dim)``
    filtered_covariances: jax.Array  #: ``(T, state_dim, state_dim)``
    predicted_means: jax.Array  #: ``(T, state_dim)``, prior mean of ``z_t`` before seeing ``y_t``
    predicted_covariances: jax.Array
    innovations: jax.Array  #: ``(T, emission_dim)``, :math:`y_t - \hat y_t` (the sensory prediction error)


def _sym(P):
    return 0.5 * (P + P.T)


def kalman_predict(mean, cov, F, Q, Bu_b):
    r"""Prediction :math:`N(F m + Bu + b,\; F P F^\top + Q)`."""
    return F @ mean + Bu_b, _sym(F @ cov @ F.T + Q)


def kalman_update(mean, cov, H, R, Du_d, y):
    r"""Conditioning on :math:`y` : returns ``(mean, cov, log p(y | past), innovation)``.

    :math:`S = H P H^\top + R`, :math:`K = P H^\top S^{-1}`, :math:`m' = m + K(y - Hm - Du - d)`,
    :math:`P' = P - K S K^\top`.
    """
    y_hat = H @ mean + Du_d
    e = y - y_hat
    S = _sym(H @ cov @ H.T + R)
    L = jnp.linalg.cholesky(S)
    HP = H @ cov
    K = jax.scipy.linalg.cho_solve((L, True), HP).T
    new_mean = mean + K @ e
    new_cov = _sym(cov - K @ S @ K.T)
    white = jax.scipy.linalg.solve_triangular(L, e, lower=True)
    ll = -0.5 * (white @ white) - jnp.log(jnp.diag(L)).sum() - 0.5 * e.shape[0] * jnp.log(2.0 * jnp.pi)
    return new_mean, new_cov, ll, e


def kalman_filter(params: LinearGaussianParams, emissions: jax.Array, inputs: jax.Array | None = None) -> KalmanFiltered:
    """Kalman filter over ``emissions`` (``(T, emission_dim)``) with optional ``inputs`` (``(T, input_dim)``).

    Returns filtered and predicted moments, innovations and the marginal log likelihood.
    """
    T, ny = emissions.shape
    nz = params.initial_mean.shape[0]
    if params.F.shape != (nz, nz) or params.H.shape != (ny, nz):
        raise ValueError(f"kalman_filter: F must be {(nz, nz)} and H {(ny, nz)}; got {params.F.shape}, {params.H.shape}")
    if inputs is None:
        inputs = jnp.zeros((T, 0), dtype=emissions.dtype)
    nu = inputs.shape[1]
    Bm = params.B if params.B is not None else jnp.zeros((nz, nu))
    Dm = params.D if params.D is not None else jnp.zeros((ny, nu))
    b = params.b if params.b is not None else jnp.zeros((nz,))
    d = params.d if params.d is not None else jnp.zeros((ny,))

    def step(carry, xs):
        ll, m, P = carry
        y, u, u_next = xs
        m_f, P_f, ll_t, e = kalman_update(m, P, params.H, params.R, Dm @ u + d, y)
        m_p, P_p = kalman_predict(m_f, P_f, params.F, params.Q, Bm @ u_next + b)
        return (ll + ll_t, m_p, P_p), (m_f, P_f, m, P, e)

    u_next = jnp.concatenate([inputs[1:], inputs[-1:]], axis=0)
    carry0 = (jnp.zeros((), emissions.dtype), params.initial_mean, params.initial_cov)
    (ll, _, _), (mf, Pf, mp, Pp, es) = lax.scan(step, carry0, (emissions, inputs, u_next))
    return KalmanFiltered(ll, mf, Pf, mp, Pp, es)


class LaplaceResult(NamedTuple):
    mean: jax.Array  #: posterior mode :math:`\mu`
    precision: jax.Array  #: :math:`J^\top \Pi_y J + \Pi_x` at the mode
    free_energy: jax.Array  #: Laplace free energy at the mode (with the log-determinant of the posterior)
    sensory_error: jax.Array  #: :math:`\varepsilon_y = y - g(\mu)`
    prior_error: jax.Array  #: :math:`\varepsilon_x = \mu - \eta`


def _laplace_free_energy(mu, y, g, Pi_y, eta, Pi_x):
    e_y = y - g(mu)
    e_x = mu - eta
    return 0.5 * e_y @ Pi_y @ e_y + 0.5 * e_x @ Pi_x @ e_x


def laplace_update(
    g: Callable[[jax.Array], jax.Array],
    y: jax.Array,
    prior_mean: jax.Array,
    prior_precision: jax.Array,
    obs_precision: jax.Array,
    num_iter: int = 16,
    method: str = "gauss_newton",
    step_size: float = 0.1,
    init: jax.Array | None = None,
) -> LaplaceResult:
    r"""Laplace / predictive-coding posterior for a Gaussian factor with a nonlinear prediction ``g``.

    Minimises :math:`F(\mu) = \tfrac12 \varepsilon_y^\top \Pi_y \varepsilon_y + \tfrac12 \varepsilon_x^\top \Pi_x
    \varepsilon_x` (plus constants), :math:`\varepsilon_y = y - g(\mu)`, :math:`\varepsilon_x = \mu - \eta`.

    Args:
        g: prediction of the observation from the state (jax-differentiable).
        y: observation; prior_mean: :math:`\eta`; prior_precision: :math:`\Pi_x`; obs_precision: :math:`\Pi_y`.
        num_iter: iterations; method: ``"gauss_newton"`` or ``"gradient"`` (predictive coding, with ``step_size``).
        init: starting point (default: the prior mean).
    """
    if method not in ("gauss_newton", "gradient"):
        raise ValueError(f"laplace_update: method must be 'gauss_newton' or 'gradient', not {method!r}")
    Pi_x = jnp.asarray(prior_precision)
    Pi_y = jnp.asarray(obs_precision)
    mu0 = prior_mean if init is None else init

    def body(mu, _):
        J = jax.jacfwd(g)(mu)
        e_y = y - g(mu)
        grad = -(J.T @ Pi_y @ e_y) + Pi_x @ (mu - prior_mean)  # dF/dmu
        if method == "gradient":
            return mu - step_size * grad, None
        Hess = J.T @ Pi_y @ J + Pi_x
        return mu - jnp.linalg.solve(Hess, grad), None

    mu, _ = lax.scan(body, mu0, None, length=num_iter)
    J = jax.jacfwd(g)(mu)
    prec = _sym(J.T @ Pi_y @ J + Pi_x)
    energy = (
        _laplace_free_energy(mu, y, g, Pi_y, prior_mean, Pi_x)
        + 0.5 * jnp.linalg.slogdet(prec)[1]
        - 0.5 * jnp.linalg.slogdet(Pi_y)[1]
        - 0.5 * jnp.linalg.slogdet(Pi_x)[1]
        + 0.5 * y.shape[0] * jnp.log(2.0 * jnp.pi)
    )
    return LaplaceResult(mu, prec, energy, y - g(mu), mu - prior_mean)


def action_gradient(
    free_energy: Callable[[jax.Array], jax.Array], action: jax.Array, step_size: float = 1.0
) -> jax.Array:
    r"""One step of active inference on action: :math:`a - \kappa\, \partial_a F(a)`.

    ``free_energy(a)`` must express how action changes the (predicted) sensations, e.g.
    ``lambda a: 0.5 * (s(a) - g(mu)) @ Pi @ (s(a) - g(mu))``. Returns the updated action; with ``step_size=1`` and
    ``action=0`` this is :math:`-\partial_a F(0)`, the reflex command.
    """
    return action - step_size * jax.grad(free_energy)(action)


def reflex_torque(
    q: Any, qdot: Any, q_set: Any, pi_q: Any, pi_qdot: Any, effort: Any = jnp.inf, qdot_set: Any = 0.0,
    feedforward: Any = 0.0,
) -> Any:
    r"""The active-inference reflex arc for joints: :math:`\tau = -\partial_a F` with proprioceptive free energy

    .. math:: F(a) = \tfrac12 \pi_q (q + a - q_d)^2 + \tfrac12 \pi_{\dot q} (\dot q + a - \dot q_d)^2

    (sensed position and velocity both move along the torque), evaluated at :math:`a = 0`:
    :math:`\tau = \pi_q (q_d - q) + \pi_{\dot q} (\dot q_d - \dot q) + \tau_{ff}`, i.e. impedance control with
    stiffness :math:`K_p = \pi_q` and damping :math:`K_d = \pi_{\dot q}`, plus a feedforward torque sent down with
    the set point, clipped at the actuator's ``effort`` limit (none by default: the gradient itself is unbounded).
    ``q`` and ``qdot`` are the posterior means of the level's joint states.

    This is the one home of the law: the joint level's component
    (:func:`aihgm.components.impedance.impedance_torque`) and the robot's 500 Hz loop call it. Array-generic:
    NumPy in, NumPy out; JAX in, JAX out. ``tests/messages/test_gaussian.py`` checks the identity with
    :func:`action_gradient` of ``F``.
    """
    tau = pi_q * (q_set - q) + pi_qdot * (qdot_set - qdot) + feedforward
    return tau.clip(-effort, effort)
