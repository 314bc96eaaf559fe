"""The NumPyro model: Predictive, agreement with log_joint, SVI recovering precisions."""

import jax
import jax.numpy as jnp
import numpy as np
import numpyro
import pytest
from numpyro.infer import SVI, Predictive, Trace_ELBO
from numpyro.infer.util import log_density

from aihgm.model import (
    Categorical, CategoricalPolicy, CategoricalPrior, CategoricalTransition, Continuous, Descending, GaussianPrior,
    HierarchicalModel, Level, LinearGaussian, LinearGaussianLikelihood, LinearGaussianTransition, log_joint,
    numpyro_model, sample, site_name, stack_sites,
)


def two_level(p_x=4.0, p_y=25.0, d=1):
    slow = Level("ctx", states=[Categorical("c", 2)], actions=[Categorical("g", 2)],
                 transitions={"c": CategoricalTransition(np.array([[0.9, 0.2], [0.1, 0.8]]), ["c"])},
                 initial_states={"c": CategoricalPrior(np.array([0.3, 0.7]))},
                 policies={"g": CategoricalPolicy(np.eye(2) * 0.8 + 0.1, ["c"])}, period=5)
    fast = Level("pos", states=[Continuous("x", d)],
                 transitions={"x": LinearGaussian({"x": 0.5 * np.eye(d), "g": np.tile([[-1.0, 1.0]], (d, 1))}, p_x)},
                 initial_states={"x": GaussianPrior(np.zeros(d), 1.0)},
                 sees=[Continuous("y", d)], likelihoods={"y": LinearGaussianLikelihood({"x": np.eye(d)}, p_y)})
    return HierarchicalModel([fast, slow], [Descending("ctx", "pos")])


def test_predictive_sites_and_statistics():
    model = two_level()
    T = 10
    fn = numpyro_model(model, T)
    samples = Predictive(fn, num_samples=3000)(jax.random.PRNGKey(0))
    assert site_name("pos", "x", 3) in samples and site_name("ctx", "g", 1) in samples
    assert len(samples) == 10 * 2 + 2 * 2  # x, y per fast tick; c, g per slow tick
    tr = stack_sites(model, T, samples)
    c0 = np.asarray(tr["ctx"]["c"][:, 0])
    assert abs(c0.mean() - 0.7) < 4 * np.sqrt(0.21 / len(c0))
    # x_0 ~ N(0, 1): y_0 = x_0 + N(0, 1/25)
    y0 = np.asarray(tr["pos"]["y"][:, 0, 0])
    assert abs(y0.var() - 1.04) < 4 * 1.04 * np.sqrt(2 / len(y0))
    # x_1 = 0.5 x_0 + (2 g_0 - 1) + noise: E[x_1 | g_0] = 2 g_0 - 1
    g0, x1 = np.asarray(tr["ctx"]["g"][:, 0]), np.asarray(tr["pos"]["x"][:, 1, 0])
    for g in (0, 1):
        sel = x1[g0 == g]
        assert abs(sel.mean() - (2 * g - 1)) < 4 * np.sqrt((0.25 + 0.25) / len(sel))


def test_numpyro_log_density_equals_log_joint():
    model = two_level(d=2)
    T = 10
    traj = sample(model, jax.random.PRNGKey(4), T)
    fn = numpyro_model(model, T)
    values = {site_name(L, n, k): v[k] for L, d in traj.items() for n, v in d.items()
              for k in range(len(v)) if n not in model.context_specs[L]}
    lp, _ = log_density(fn, (), {}, values)
    assert float(lp) == pytest.approx(float(log_joint(model, traj)["total"]), rel=1e-5)


def test_svi_recovers_precisions_from_sampled_data():
    true_px, true_py, d, T = 4.0, 25.0, 3, 60
    model = two_level(true_px, true_py, d)
    traj = sample(model, jax.random.PRNGKey(1), T)
    data = {L: {n: v for n, v in dd.items() if n not in model.context_specs[L]} for L, dd in traj.items()}

    def fit(data):
        px = numpyro.param("px", 1.0, constraint=numpyro.distributions.constraints.positive)
        py = numpyro.param("py", 1.0, constraint=numpyro.distributions.constraints.positive)
        m = model.replace({"pos/precision/x": px, "pos/precision/y": py})
        numpyro_model(m, T)(data)

    svi = SVI(fit, lambda data: None, numpyro.optim.Adam(0.05), Trace_ELBO())
    result = svi.run(jax.random.PRNGKey(0), 1500, data, progress_bar=False)
    px, py = float(result.params["px"]), float(result.params["py"])
    # closed-form maximum-likelihood precisions from the residuals
    x, y, g = (np.asarray(traj[L][n], float) for L, n in (("pos", "x"), ("pos", "y"), ("pos", "g")))
    rx = x[1:] - 0.5 * x[:-1] - (2 * g[1:, None] - 1)
    mle_px = rx.size / np.sum(rx**2)
    mle_py = (y - x).size / np.sum((y - x) ** 2)
    assert px == pytest.approx(mle_px, rel=0.02)
    assert py == pytest.approx(mle_py, rel=0.02)
    # and the truth lies within 4 standard errors (relative s.e. of a precision estimate: sqrt(2 / n))
    assert abs(px / true_px - 1) < 4 * np.sqrt(2 / rx.size)
    assert abs(py / true_py - 1) < 4 * np.sqrt(2 / (y - x).size)
