"""Lesions: the intact model reproduces itself bit for bit; each lesion changes its part, and what follows from it."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.lesions import Lesion, apply, cut, noise, replace, scale
from aihgm.messages.hierarchy import HierarchicalAgent, rollout
from aihgm.model import (
    Ascending, Categorical, CategoricalPolicy, CategoricalPrior, CategoricalTransition, ComponentPolicy, Continuous,
    Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussianLikelihood, LinearGaussianTransition, sample,
)

P, T = 4, 16


class SetPoint:
    def __init__(self, gain, points):
        self.gain, self.points = gain, jnp.asarray(points)

    def __call__(self, belief, context):
        return self.gain * (self.points[context["goal"]] - belief["x"])


def build():
    slow = Level("context", states=[Categorical("regime", 2)], actions=[Categorical("goal", 2)],
                 transitions={"regime": CategoricalTransition(np.array([[0.9, 0.1], [0.1, 0.9]]), ["regime"])},
                 initial_states={"regime": CategoricalPrior([0.6, 0.4])},
                 policies={"goal": CategoricalPolicy(np.array([[0.95, 0.05], [0.05, 0.95]]), ["regime"])},
                 sees=[Continuous("x_hat", 1)], period=P)
    fast = Level("position", states=[Continuous("x", 1)], actions=[Continuous("u", 1)],
                 transitions={"x": LinearGaussianTransition("x", F=[[0.9]], precision=400.0, inputs={"u": [[0.1]]})},
                 initial_states={"x": GaussianPrior([0.0], 10.0)},
                 policies={"u": ComponentPolicy(SetPoint(5.0, [[-1.0], [1.0]]), precision=1e4)},
                 sees=[Continuous("y", 1)],
                 likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0]]}, precision=100.0)})
    return HierarchicalModel([fast, slow], [
        Descending("context", "position"),
        Ascending("position", "context", "x_hat", LinearGaussianLikelihood({"x": [[1.0]]}, precision=25.0),
                  prediction=LinearGaussianLikelihood({"regime": [[-0.8, 0.8]]}, precision=4.0))])


@pytest.fixture(scope="module")
def model():
    return build()


@pytest.fixture(scope="module")
def obs(model):
    traj = sample(model, jax.random.PRNGKey(0), T)
    return {"position": {"y": traj["position"]["y"]}, "context": {}}


def run(model, obs, seed=0):
    return rollout(HierarchicalAgent(model), obs, jax.random.PRNGKey(seed))[1]


def assert_identical(a, b):
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert jax.tree.structure(a) == jax.tree.structure(b)
    for x, y in zip(la, lb):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def differs(a, b) -> bool:
    return any(not np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


def same(x, y) -> bool:
    if x is y:
        return True
    if dataclasses.is_dataclass(x) and type(x) is type(y):
        return all(same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x))
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
    if isinstance(x, (np.ndarray, jax.Array, float, int, list)) and not isinstance(x, bool):
        try:
            return np.array_equal(np.asarray(x), np.asarray(y))
        except (TypeError, ValueError):
            return False
    return x == y


def changed_parts(before, after):
    pa, pb = before.parts(), after.parts()
    assert set(pa) == set(pb)
    return {path for path in pa if not same(pa[path], pb[path])}


def test_intact_model_reproduces_bit_for_bit(model, obs):
    ref = run(model, obs)
    assert_identical(ref, run(model, obs))
    assert apply(model, []) is model
    assert_identical(ref, run(scale(model, "position/precision/y", 1.0), obs))
    assert_identical(ref, run(scale(model, "position->context", 1.0), obs))
    assert_identical(ref, run(build(), obs))  # a freshly built, equal model


@pytest.mark.parametrize("lesion, expected", [
    (Lesion("weak proprioception", "position/precision/y", "scale", 0.01),
     {"position/precision/y", "position/likelihood/y"}),
    (Lesion("disconnection", "position->context", "cut"), {"position->context", "position->context/gain"}),
    (Lesion("noisy evidence", "position->context", "noise", 0.3, 1), {"position->context", "position->context/noise"}),
    (Lesion("loose context", "context/B/regime", "scale", 0.0), {"context/B/regime", "context/transition/regime"}),
    (Lesion("paralysis", "position/component/u", "cut"), {"position/component/u", "position/policy/u"}),
])
def test_each_lesion_changes_its_part_only(model, lesion, expected):
    before = model.parts()
    lesioned = lesion(model)
    assert changed_parts(model, lesioned) == expected
    assert all(before[p] is v for p, v in model.parts().items())  # the intact model is untouched
    assert lesion.as_dict()["path"] == lesion.path


def test_lower_precision_widens_the_posterior(model, obs):
    ref, les = run(model, obs), run(scale(model, "position/precision/y", 0.01), obs)
    var_ref = np.asarray(ref["position"]["posterior"]["cov"])[:, 0, 0]
    var_les = np.asarray(les["position"]["posterior"]["cov"])[:, 0, 0]
    assert np.all(var_les > 3 * var_ref)
    np.testing.assert_allclose(les["position"]["weighted_errors"]["y"], 1.0 * les["position"]["errors"]["y"], rtol=1e-5)


def test_noise_on_the_ascending_message(model, obs):
    ref = run(model, obs)
    a = run(noise(model, "position->context", 0.5, jax.random.PRNGKey(1)), obs)
    b = run(noise(model, "position->context", 0.5, jax.random.PRNGKey(1)), obs)
    c = run(noise(model, "position->context", 0.5, jax.random.PRNGKey(2)), obs)
    assert_identical(a, b)  # same key, same numbers
    assert differs(a, c)
    x_ref, x_a = np.asarray(ref["context"]["observations"]["x_hat"]), np.asarray(a["context"]["observations"]["x_hat"])
    assert np.abs(x_a - x_ref).max() > 0.05
    # the fast level is untouched until the slow level's first noisy evidence can come down (second slow tick)
    for x, y in zip(jax.tree.leaves(ref["position"]), jax.tree.leaves(a["position"])):
        np.testing.assert_array_equal(np.asarray(x)[:P], np.asarray(y)[:P])


def test_cut_descending_message_gives_a_uniform_context(model, obs):
    rec = run(cut(model, "context->position"), obs)
    np.testing.assert_allclose(rec["position"]["context"]["goal"], 0.5, atol=1e-6)


def test_tempered_table_and_noisy_precision(model):
    flat = scale(model, "context/B/regime", 0.0)
    np.testing.assert_allclose(flat.get("context/B/regime"), 0.5)
    noisy = noise(model, "position/precision/y", 0.1, jax.random.PRNGKey(0))
    value = float(np.asarray(noisy.get("position/precision/y")))
    assert value > 0 and value != 100.0


def test_replaced_component_changes_the_actions(model, obs):
    class Still:
        def __call__(self, belief, context):
            return jnp.zeros((1,))

    ref, les = run(model, obs), run(replace(model, "position/component/u", Still()), obs)
    np.testing.assert_array_equal(np.asarray(les["position"]["action"]["u"]), 0.0)
    assert np.abs(np.asarray(ref["position"]["action"]["u"])).max() > 0.1
    np.testing.assert_array_equal(np.asarray(ref["position"]["posterior"]["mean"])[0],
                                  np.asarray(les["position"]["posterior"]["mean"])[0])
    with pytest.raises(ValueError):
        Lesion("bad", "x", "ablate")
