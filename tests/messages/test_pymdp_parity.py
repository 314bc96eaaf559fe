"""aihgm's Agent against inferactively-pymdp's Agent on random multi-factor, multi-modality models."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from conftest import random_model

pymdp_agent = pytest.importorskip("pymdp.agent")
from aihgm.interop.pymdp import Agent  # noqa: E402

TOL = 1e-4
BATCH = 3
T = 4


def _pair(model: dict, **kw):
    keys = ("A", "B", "C", "D", "pA", "pB")
    common = {k: model[k] for k in keys}
    common.update(A_dependencies=model["A_dependencies"], B_dependencies=model["B_dependencies"],
                  num_controls=model["num_controls"], batch_size=BATCH)
    common.update(kw)
    theirs = pymdp_agent.Agent(**{k: ([jnp.asarray(x) for x in v] if k in keys else v) for k, v in common.items()})
    return Agent(**common), theirs


def _close(xs, ys, tol=TOL):
    for x, y in zip(xs, ys):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), atol=tol, rtol=0)


def _obs(model, rng, shape):
    return [jnp.asarray(rng.integers(0, n, size=shape)) for n in model["num_obs"]]


SINGLE = dict(num_states=[4], num_controls=[3], num_obs=[3, 5], A_deps=[[0], [0]], B_deps=[[0]])


@pytest.mark.parametrize("algo", ["fpi", "vmp", "exact"])
@pytest.mark.parametrize("seed", [0, 1])
def test_states_and_policies_match_pymdp(algo, seed):
    model = random_model(seed, **SINGLE) if algo == "exact" else random_model(seed)
    ours, theirs = _pair(model, inference_algo=algo, policy_len=2, gamma=2.0, use_param_info_gain=True)
    rng = np.random.default_rng(seed + 10)
    if algo == "vmp":
        obs = _obs(model, rng, (BATCH, T))
        acts = jnp.asarray(np.stack([rng.integers(0, n, size=(BATCH, T - 1)) for n in model["num_controls"]], -1))
        kw = dict(past_actions=acts)
    else:
        obs, kw = _obs(model, rng, (BATCH,)), {}
    qs_ours = ours.infer_states(obs, ours.D, **kw)
    qs_theirs = theirs.infer_states(obs, theirs.D, **kw)
    _close(qs_ours, qs_theirs)
    q_pi_ours, neg_efe_ours = ours.infer_policies(qs_ours)
    q_pi_theirs, neg_efe_theirs = theirs.infer_policies(qs_theirs)
    assert neg_efe_ours.shape == neg_efe_theirs.shape == (BATCH, ours.policies.num_policies)
    _close([neg_efe_ours, q_pi_ours], [neg_efe_theirs, q_pi_theirs])
    # the variational free energy each reports
    _, info_ours = ours.infer_states(obs, ours.D, return_info=True, **kw)
    _, info_theirs = theirs.infer_states(obs, theirs.D, return_info=True, **kw)
    _close([info_ours["vfe"]], [info_theirs["vfe"]])


def test_fpi_over_time_with_empirical_priors_and_history():
    model = random_model(2)
    ours, theirs = _pair(model, gamma=4.0, C=[np.stack([c, -c]) for c in model["C"]], policy_len=2)
    rng = np.random.default_rng(0)
    p_ours, p_theirs = ours.D, theirs.D
    h_ours = h_theirs = None
    for _ in range(3):
        obs = _obs(model, rng, (BATCH,))
        h_ours = ours.infer_states(obs, p_ours, qs_hist=h_ours)
        h_theirs = theirs.infer_states(obs, p_theirs, qs_hist=h_theirs)
        _close(h_ours, h_theirs)
        q_ours, g_ours = ours.infer_policies(h_ours)
        q_theirs, g_theirs = theirs.infer_policies(h_theirs)
        _close([q_ours, g_ours], [q_theirs, g_theirs])
        a_ours, a_theirs = ours.sample_action(q_ours), theirs.sample_action(q_theirs)
        np.testing.assert_array_equal(np.asarray(a_ours), np.asarray(a_theirs))
        p_ours = ours.update_empirical_prior(a_ours, h_ours)
        p_theirs = theirs.update_empirical_prior(a_theirs, h_theirs)
        _close(p_ours, p_theirs)
    assert h_ours[0].shape == (BATCH, 3, model["num_states"][0])


@pytest.mark.parametrize("sampling_mode", ["full", "marginal"])
def test_stochastic_action_selection_matches_pymdp(sampling_mode):
    model = random_model(3, **SINGLE)
    ours, theirs = _pair(model, action_selection="stochastic", alpha=3.0, sampling_mode=sampling_mode, policy_len=2)
    q_pi = jax.nn.softmax(jax.random.normal(jax.random.PRNGKey(1), (BATCH, ours.policies.num_policies)))
    for i in range(5):
        keys = jax.random.split(jax.random.PRNGKey(i), BATCH)
        np.testing.assert_array_equal(np.asarray(ours.sample_action(q_pi, keys)), np.asarray(theirs.sample_action(q_pi, keys)))


def test_habits_and_policy_table_match_pymdp():
    model = random_model(4)
    ours0, _ = _pair(model)
    E = np.random.default_rng(0).dirichlet(np.ones(ours0.policies.num_policies)).astype(np.float32)
    ours, theirs = _pair(model, E=E, gamma=3.0)
    np.testing.assert_array_equal(np.asarray(ours.policies.policy_arr), np.asarray(theirs.policies.policy_arr))
    obs = _obs(model, np.random.default_rng(1), (BATCH,))
    qs = ours.infer_states(obs, ours.D)
    _close(ours.infer_policies(qs), theirs.infer_policies(qs))


@pytest.mark.parametrize("algo", ["fpi", "vmp"])
def test_dirichlet_learning_matches_pymdp(algo):
    model = random_model(5)
    ours, theirs = _pair(model, inference_algo=algo, learn_A=True, learn_B=True)
    rng = np.random.default_rng(2)
    obs = _obs(model, rng, (BATCH, T))
    acts = np.stack([rng.integers(0, n, size=(BATCH, T - 1)) for n in model["num_controls"]], -1)
    acts[0, 1] = -1  # a padded transition is skipped by both
    acts = jnp.asarray(acts)
    beliefs = [jax.nn.softmax(jax.random.normal(jax.random.PRNGKey(f), (BATCH, T, n))) for f, n in enumerate(model["num_states"])]
    new_ours = ours.infer_parameters(beliefs, obs, acts, lr_pA=0.5, lr_pB=2.0)
    new_theirs = theirs.infer_parameters(beliefs, obs, acts, lr_pA=0.5, lr_pB=2.0)
    _close(new_ours.pA + new_ours.A + new_ours.pB + new_ours.B, new_theirs.pA + new_theirs.A + new_theirs.pB + new_theirs.B)
    assert not np.allclose(np.asarray(new_ours.pA[0]), np.asarray(ours.pA[0]))


def test_agent_is_a_pytree_that_jits():
    model = random_model(6)
    ours, theirs = _pair(model)
    obs = _obs(model, np.random.default_rng(3), (BATCH,))
    step = jax.jit(lambda agent, o: agent.step(o, agent.D))
    qs, q_pi, neg_efe, action, prior = step(ours, obs)
    q_theirs, g_theirs = theirs.infer_policies(theirs.infer_states(obs, theirs.D))
    _close([q_pi, neg_efe], [q_theirs, g_theirs])
    leaves = jax.tree_util.tree_leaves(ours)
    assert all(isinstance(x, jax.Array) for x in leaves)


def test_time_indexed_C_with_policy_len_equal_to_batch_size_matches_pymdp():
    """C[m] of shape (policy_len, num_obs) with policy_len == batch_size: time-indexed for both (A unbatched)."""
    model = random_model(3)
    C = [np.stack([c, -2 * c]) for c in model["C"]]
    ours, theirs = _pair(model, C=C, policy_len=2, batch_size=2, gamma=2.0)
    for m in range(len(C)):
        assert ours.C[m].shape == theirs.C[m].shape == (2, 2, model["num_obs"][m])
    obs = [o[:2] for o in _obs(model, np.random.default_rng(4), (BATCH,))]
    qs = ours.infer_states(obs, ours.D)
    _close(ours.infer_policies(qs), theirs.infer_policies(theirs.infer_states(obs, theirs.D)))
