"""Sample statistics against analytic values, and multi-rate bookkeeping (periods 20 and 50)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.model import (
    Ascending, Categorical, CategoricalPolicy, CategoricalPrior, CategoricalTransition, ComponentPolicy, Continuous,
    Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussian, LinearGaussianLikelihood,
    LinearGaussianTransition, ModelSpecificationError, sample,
)


def test_categorical_transition_and_initial_frequencies():
    B = np.array([[0.7, 0.1, 0.3], [0.2, 0.6, 0.3], [0.1, 0.3, 0.4]])
    D = np.array([0.2, 0.5, 0.3])
    lv = Level("chain", states=[Categorical("s", 3)], transitions={"s": CategoricalTransition(B, ["s"])},
               initial_states={"s": CategoricalPrior(D)})
    model = HierarchicalModel([lv])
    keys = jax.random.split(jax.random.PRNGKey(11), 400)
    s = np.asarray(jax.vmap(lambda k: sample(model, k, 50))(keys)["chain"]["s"])  # (400, 50)
    n0 = np.bincount(s[:, 0], minlength=3)
    se0 = np.sqrt(D * (1 - D) / len(s))
    assert np.all(np.abs(n0 / len(s) - D) < 4 * se0)
    prev, nxt = s[:, :-1].ravel(), s[:, 1:].ravel()
    for i in range(3):
        n_i = np.sum(prev == i)
        freq = np.bincount(nxt[prev == i], minlength=3) / n_i
        se = np.sqrt(B[:, i] * (1 - B[:, i]) / n_i)
        assert np.all(np.abs(freq - B[:, i]) < 4 * se), (i, freq, B[:, i])


def test_gaussian_means_and_variances_match_analytic():
    a, p, m0, p0, py = 0.8, 4.0, 2.0, 1.0, 25.0
    lv = Level("ar", states=[Continuous("x", 1)], transitions={"x": LinearGaussianTransition("x", [[a]], p)},
               initial_states={"x": GaussianPrior([m0], p0)}, sees=[Continuous("y", 1)],
               likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0]]}, py)})
    model = HierarchicalModel([lv])
    N, T = 4000, 8
    tr = jax.jit(jax.vmap(lambda k: sample(model, k, T)))(jax.random.split(jax.random.PRNGKey(5), N))
    x, y = np.asarray(tr["ar"]["x"][..., 0]), np.asarray(tr["ar"]["y"][..., 0])
    t = np.arange(T)
    mean = a**t * m0
    var = a ** (2 * t) / p0 + (1 - a ** (2 * t)) / (1 - a**2) / p
    assert np.all(np.abs(x.mean(0) - mean) < 4 * np.sqrt(var / N))
    # the sample variance of a Gaussian has standard error var * sqrt(2 / (N - 1))
    assert np.all(np.abs(x.var(0, ddof=1) - var) < 4 * var * np.sqrt(2 / (N - 1)))
    vy = var + 1 / py
    assert np.all(np.abs(y.var(0, ddof=1) - vy) < 4 * vy * np.sqrt(2 / (N - 1)))
    lag = np.mean((x[:, 1:] - mean[1:]) * (x[:, :-1] - mean[:-1]), axis=0)
    assert np.all(np.abs(lag - a * var[:-1]) < 5 * np.sqrt(var[1:] * var[:-1] * 2 / N))


def three_level_model():
    """planning (0.5 Hz) -> stability (25 Hz) -> joint (500 Hz): periods 50 and 20."""
    planning = Level("planning", states=[Categorical("task", 3)], actions=[Categorical("target", 3)],
                     transitions={"task": CategoricalTransition(np.full((3, 3), 1 / 3), ["task"])},
                     initial_states={"task": CategoricalPrior(np.full(3, 1 / 3))},
                     policies={"target": CategoricalPolicy(np.full((3, 3), 1 / 3), ["task"])}, period=50)
    stability = Level("stability", states=[Continuous("pelvis", 1)], actions=[Continuous("q_d", 1)],
                      transitions={"pelvis": LinearGaussian({"pelvis": [[0.5]], "target": [[-1.0, 0.0, 1.0]]}, 1e4)},
                      initial_states={"pelvis": GaussianPrior([0.0], 1.0)},
                      policies={"q_d": ComponentPolicy(lambda b, c: b["pelvis"] * 2.0, 1.0)},
                      sees=[Continuous("joint_state", 1)], period=20)
    joint = Level("joint", states=[Continuous("q", 1)], actions=[Continuous("tau", 1)],
                  transitions={"q": LinearGaussian({"q_d": [[1.0]]}, 1e6)},  # q tracks the held set point
                  initial_states={"q": LinearGaussian({"q_d": [[1.0]]}, 1e6)},
                  policies={"tau": ComponentPolicy(lambda b, c: 10.0 * (c["q_d"] - b["q"]), 1.0)})
    links = [Descending("planning", "stability"), Descending("stability", "joint"),
             Ascending("joint", "stability", "joint_state", LinearGaussianLikelihood({"q": [[1.0]]}, 1e6))]
    return HierarchicalModel([joint, stability, planning], links)


def test_multi_rate_bookkeeping_periods_20_and_50():
    model = three_level_model()
    assert model.strides == (1, 20, 1000)
    T = 2000
    assert model.ticks(T) == {"joint": 2000, "stability": 100, "planning": 2}
    tr = sample(model, jax.random.PRNGKey(2), T)
    assert tr["planning"]["target"].shape == (2,)
    assert tr["stability"]["q_d"].shape == (100, 1) and tr["stability"]["target"].shape == (100,)
    assert tr["joint"]["q"].shape == (2000, 1) and tr["joint"]["q_d"].shape == (2000, 1)
    # the context a level sees is the upper action held constant over the upper level's period ...
    target_held = np.asarray(tr["stability"]["target"]).reshape(2, 50)
    np.testing.assert_array_equal(target_held, np.repeat(np.asarray(tr["planning"]["target"])[:, None], 50, 1))
    qd_held = np.asarray(tr["joint"]["q_d"][:, 0]).reshape(100, 20)
    np.testing.assert_array_equal(qd_held, np.repeat(np.asarray(tr["stability"]["q_d"][:, 0])[:, None], 20, 1))
    # ... and changes only on the upper level's ticks (continuous actions change at every tick of their own)
    changes = np.flatnonzero(np.diff(np.asarray(tr["joint"]["q_d"][:, 0]))) + 1
    assert np.all(changes % 20 == 0) and len(changes) == 99
    # the fast level really follows the held context at every tick, including the shared tick 20 k
    np.testing.assert_allclose(tr["joint"]["q"], tr["joint"]["q_d"], atol=0.01)
    # the slow level's dynamics use the planning action: pelvis_k = 0.5 pelvis_{k-1} + (target_k - 1)
    p, tgt = np.asarray(tr["stability"]["pelvis"][:, 0]), np.asarray(tr["stability"]["target"])
    np.testing.assert_allclose(p[1:], 0.5 * p[:-1] + tgt[1:] - 1.0, atol=0.06)
    # ascending: stability tick k observes the joint state at the shared tick 20 k (after its update)
    np.testing.assert_allclose(tr["stability"]["joint_state"], tr["joint"]["q"][::20], atol=0.01)


def test_sample_is_jittable_and_vmappable_and_reproducible():
    model = three_level_model()
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    batch = jax.jit(jax.vmap(lambda k: sample(model, k, 1000)))(keys)
    assert batch["joint"]["q"].shape == (3, 1000, 1)
    one = sample(model, keys[1], 1000)
    np.testing.assert_array_equal(batch["planning"]["task"][1], one["planning"]["task"])
    np.testing.assert_allclose(batch["joint"]["q"][1], one["joint"]["q"], rtol=1e-5, atol=1e-5)
    assert not np.allclose(batch["joint"]["q"][0], batch["joint"]["q"][1])


def test_T_must_be_multiple_of_product_of_periods():
    model = three_level_model()
    with pytest.raises(ModelSpecificationError, match=r"T=1500 ticks of level 'joint' must be a positive multiple of 1000"):
        sample(model, jax.random.PRNGKey(0), 1500)
