"""The hierarchy scheduler against reference filters, and its multi-rate bookkeeping."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.interop.pymdp import Agent
from aihgm.lesions import cut
from aihgm.messages.gaussian import LinearGaussianParams, kalman_filter
from aihgm.messages.hierarchy import HierarchicalAgent, LevelOptions, OnlineAgent, on_own_clock, rollout
from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition,
    ComponentPolicy, Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussianLikelihood,
    LinearGaussianTransition, sample,
)


# -- models ----------------------------------------------------------------------------------------------------------
def tracking_model(process=100.0, sensor=25.0, init=1.0, dt=0.1):
    F = np.array([[1.0, dt], [0.0, 1.0]], np.float32)
    lv = Level("track", states=[Continuous("x", 2)],
               transitions={"x": LinearGaussianTransition("x", F=F, precision=process)},
               initial_states={"x": GaussianPrior([0.0, 0.0], init)},
               sees=[Continuous("y", 1)],
               likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0, 0.0]]}, precision=sensor)})
    return HierarchicalModel([lv])


class SetPoint:
    def __init__(self, gain, points):
        self.gain, self.points = gain, jnp.asarray(points)

    def __call__(self, belief, context):
        return self.gain * (self.points[context["goal"]] - belief["x"])


def two_level(period=4, stay=0.9):
    B = np.array([[stay, 1 - stay], [1 - stay, stay]])
    slow = Level("context", states=[Categorical("regime", 2)], actions=[Categorical("goal", 2)],
                 transitions={"regime": CategoricalTransition(B, dependencies=["regime"])},
                 initial_states={"regime": CategoricalPrior([0.7, 0.3])},
                 policies={"goal": CategoricalPolicy(np.array([[0.95, 0.05], [0.05, 0.95]]), dependencies=["regime"])},
                 sees=[Continuous("x_hat", 1)], period=period)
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


def _data(model, T, seed=0):
    traj = sample(model, jax.random.PRNGKey(seed), T)
    return {lv.name: {m: traj[lv.name][m] for m in lv.likelihoods} for lv in model.levels}


# -- single levels against references --------------------------------------------------------------------------------
def test_linear_gaussian_level_equals_kalman_filter():
    model = tracking_model()
    obs = _data(model, 40)
    _, rec = rollout(model, obs)
    dt = 0.1
    params = LinearGaussianParams(jnp.zeros(2), jnp.eye(2), jnp.array([[1.0, dt], [0.0, 1.0]]), jnp.eye(2) / 100.0,
                                  jnp.array([[1.0, 0.0]]), jnp.eye(1) / 25.0)
    ref = kalman_filter(params, obs["track"]["y"])
    r = rec["track"]
    np.testing.assert_allclose(r["posterior"]["mean"], ref.filtered_means, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(r["posterior"]["cov"], ref.filtered_covariances, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(r["prior"]["mean"], ref.predicted_means, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(r["errors"]["y"], ref.innovations, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(r["weighted_errors"]["y"], 25.0 * ref.innovations, rtol=1e-4, atol=1e-4)
    # F = complexity - accuracy, and for an exact posterior F_t = -ln p(y_t | y_<t): sum F = -ln p(y_1:T)
    np.testing.assert_allclose(r["free_energy"], r["complexity"] - r["accuracy"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r["free_energy"].sum(), -ref.marginal_loglik, rtol=1e-4)


def _random_categorical(seed):
    rng = np.random.default_rng(seed)

    def norm(shape):
        x = rng.gamma(0.7, size=shape) + 1e-3
        return (x / x.sum(0, keepdims=True)).astype(np.float32)

    A0, A1 = norm((4, 3)), norm((3, 2, 3))
    B0, B1 = norm((3, 3, 3)), norm((2, 2))
    D0, D1 = norm((3,)), norm((2,))
    C0, C1 = rng.normal(size=4).astype(np.float32), rng.normal(size=3).astype(np.float32)
    level = Level(
        "maze", states=[Categorical("s0", 3), Categorical("s1", 2)], actions=[Categorical("a0", 3)],
        transitions={"s0": CategoricalTransition(B0, ["s0"], control="a0"), "s1": CategoricalTransition(B1, ["s1"])},
        initial_states={"s0": CategoricalPrior(D0), "s1": CategoricalPrior(D1)},
        policies={"a0": CategoricalPolicy(np.full(3, 1 / 3))},
        sees=[Categorical("o0", 4), Categorical("o1", 3)],
        likelihoods={"o0": CategoricalLikelihood(A0, ["s0"]), "o1": CategoricalLikelihood(A1, ["s1", "s0"])},
        preferences={"o0": C0, "o1": C1})
    pymdp = Agent([A0, A1], [B0, B1[..., None]], [C0, C1], [D0, D1], A_dependencies=[[0], [1, 0]],
                  B_dependencies=[[0], [1]], num_controls=[3, 1], policy_len=2, gamma=2.0)
    return HierarchicalModel([level]), pymdp


def test_categorical_level_equals_pymdp_agent_step_by_step():
    model, ref = _random_categorical(3)
    T = 8
    rng = np.random.default_rng(1)
    o0, o1 = rng.integers(0, 4, T).astype(np.int32), rng.integers(0, 3, T).astype(np.int32)
    agent = HierarchicalAgent(model, {"maze": LevelOptions(inference="fpi", policy_len=2, gamma=2.0)})
    _, rec = rollout(agent, {"maze": {"o0": jnp.asarray(o0), "o1": jnp.asarray(o1)}})
    prior = list(ref.D)
    for t in range(T):
        qs = ref.infer_states([jnp.array([o0[t]]), jnp.array([o1[t]])], empirical_prior=prior)
        q_pi, neg_efe = ref.infer_policies(qs)
        act = ref.sample_action(q_pi)
        for f, q in zip(("s0", "s1"), qs):
            np.testing.assert_allclose(rec["maze"]["posterior"][f][t], q[0, -1], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(rec["maze"]["extras"]["q_pi"][t], q_pi[0], rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(rec["maze"]["extras"]["neg_efe"][t], neg_efe[0], rtol=1e-4, atol=1e-5)
        assert int(rec["maze"]["action"]["a0"][t]) == int(act[0, 0])
        prior = ref.update_empirical_prior(act, qs)


@pytest.mark.parametrize("algo", ["exact", "vmp"])
def test_categorical_schemes_agree_on_one_factor(algo):
    model, _ = _random_categorical(5)
    level = model.levels[0]
    one = Level("maze", states=[level.states[0]], actions=level.actions,
                transitions={"s0": level.transitions["s0"]}, initial_states={"s0": level.initial_states["s0"]},
                policies=level.policies, sees=[level.sees[0]], likelihoods={"o0": level.likelihoods["o0"]},
                preferences={"o0": level.preferences["o0"]})
    m = HierarchicalModel([one])
    obs = {"maze": {"o0": jnp.asarray(np.random.default_rng(0).integers(0, 4, 6), jnp.int32)}}
    _, a = rollout(HierarchicalAgent(m, {"maze": LevelOptions(inference="fpi")}), obs)
    _, b = rollout(HierarchicalAgent(m, {"maze": LevelOptions(inference=algo)}), obs)
    np.testing.assert_allclose(a["maze"]["posterior"]["s0"], b["maze"]["posterior"]["s0"], atol=1e-5)


# -- the hierarchy -------------------------------------------------------------------------------------------------
def test_multi_rate_bookkeeping():
    P, T = 4, 24
    model = two_level(P)
    _, rec = rollout(model, _data(model, T))
    up = rec["context"]
    t = np.arange(T)
    np.testing.assert_array_equal(np.asarray(up["updated"]), t % P == 0)
    assert bool(np.all(rec["position"]["updated"]))
    q = np.asarray(up["posterior"]["regime"])
    for k in range(T):  # held between the slow level's ticks
        np.testing.assert_array_equal(q[k], q[k - k % P])
    ctx = np.asarray(rec["position"]["context"]["goal"])
    changes = np.flatnonzero(np.any(np.diff(ctx, axis=0) != 0, axis=1)) + 1
    assert changes.size > 0 and np.all(changes % P == 0)
    # the context the fast level holds is the slow level's action probabilities of the same slow tick
    np.testing.assert_allclose(ctx, np.asarray(up["action_probs"]["goal"]), rtol=1e-6)
    own = on_own_clock(rec, model)
    assert own["context"]["posterior"]["regime"].shape == (T // P, 2)
    assert bool(np.all(own["context"]["updated"]))


def test_online_step_equals_rollout():
    model = two_level(3)
    T = 12
    obs = _data(model, T)
    _, rec = rollout(model, obs, jax.random.PRNGKey(4))
    online = OnlineAgent(model, jax.random.PRNGKey(4))
    steps = [online.step({"position": {"y": obs["position"]["y"][t]}, "context": {}}) for t in range(T)]
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *steps)
    for a, b in zip(jax.tree.leaves(stacked), jax.tree.leaves(rec)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-6, atol=1e-6)


def test_vmap_over_a_batch_equals_a_loop():
    model = two_level(3)
    agent = HierarchicalAgent(model)
    T, n = 9, 3
    batch = [_data(model, T, seed) for seed in range(n)]
    obs = jax.tree.map(lambda *xs: jnp.stack(xs), *batch)
    keys = jax.random.split(jax.random.PRNGKey(0), n)
    vrec = jax.vmap(lambda o, k: rollout(agent, o, k)[1])(obs, keys)
    for b in range(n):
        rec = rollout(agent, batch[b], keys[b])[1]
        for x, y in zip(jax.tree.leaves(jax.tree.map(lambda v: v[b], vrec)), jax.tree.leaves(rec)):
            np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-5)


def test_free_energy_decomposes_and_drops_as_evidence_accumulates():
    static = Level("s", states=[Continuous("x", 1)],
                   transitions={"x": LinearGaussianTransition("x", F=[[1.0]], precision=1e6)},
                   initial_states={"x": GaussianPrior([0.0], 0.25)}, sees=[Continuous("y", 1)],
                   likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0]]}, precision=4.0)})
    model = HierarchicalModel([static])
    agent = HierarchicalAgent(model)
    T, n = 30, 64
    obs = jax.vmap(lambda k: {"s": {"y": sample(model, k, T)["s"]["y"]}})(jax.random.split(jax.random.PRNGKey(2), n))
    rec = jax.vmap(lambda o: rollout(agent, o)[1])(obs)["s"]
    F = np.asarray(rec["free_energy"])
    np.testing.assert_allclose(F, np.asarray(rec["complexity"] - rec["accuracy"]), atol=1e-5)
    np.testing.assert_allclose(np.asarray(rec["accuracy"]), np.asarray(rec["accuracy_per_modality"]["y"]), atol=1e-6)
    early, late = F[:, :3].mean(), F[:, -10:].mean()
    assert late < early - 0.2, (early, late)
    # the posterior variance shrinks as 1 / (0.25 + 4 t)
    var = np.asarray(rec["posterior"]["cov"])[0, :, 0, 0]
    np.testing.assert_allclose(var, 1.0 / (0.25 + 4.0 * np.arange(1, T + 1)), rtol=2e-3)


def test_cutting_the_ascending_message_leaves_the_slow_level_to_its_prior_dynamics():
    P, T = 4, 40
    model = two_level(P, stay=0.8)
    obs = _data(model, T, seed=3)
    _, intact = rollout(model, obs)
    _, lesioned = rollout(cut(model, "position->context"), obs)
    q = np.asarray(on_own_clock(lesioned, model)["context"]["posterior"]["regime"])
    B = np.array([[0.8, 0.2], [0.2, 0.8]])
    expected = [np.array([0.7, 0.3])]
    for _ in range(T // P - 1):
        expected.append(B @ expected[-1])
    np.testing.assert_allclose(q, np.stack(expected), rtol=1e-5, atol=1e-6)
    assert float(np.asarray(lesioned["context"]["accuracy"]).max()) == 0.0
    q_intact = np.asarray(on_own_clock(intact, model)["context"]["posterior"]["regime"])
    assert np.abs(q_intact - q).max() > 0.2
    # before the slow level's second tick nothing else differs
    for a, b in zip(jax.tree.leaves(intact["position"]), jax.tree.leaves(lesioned["position"])):
        np.testing.assert_array_equal(np.asarray(a)[:P], np.asarray(b)[:P])
