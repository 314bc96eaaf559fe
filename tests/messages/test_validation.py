"""Bad input gives a ValueError that names the problem; the pure functions jit and vmap."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from conftest import random_model

from aihgm.interop.pymdp import Agent
from aihgm.messages import categorical as cat
from aihgm.messages import efe


def _kw(model, **extra):
    kw = {k: model[k] for k in ("A", "B", "C", "D")}
    kw.update(A_dependencies=model["A_dependencies"], B_dependencies=model["B_dependencies"])
    kw.update(extra)
    return kw


def test_unnormalised_A_is_rejected(model):
    kw = _kw(model)
    kw["A"] = list(kw["A"])
    kw["A"][1] = kw["A"][1] * 1.5
    with pytest.raises(ValueError, match=r"A\[1\].*sum to one"):
        Agent(**kw)


def test_unnormalised_B_is_rejected(model):
    kw = _kw(model)
    kw["B"] = list(kw["B"])
    kw["B"][2] = kw["B"][2] + 0.1
    with pytest.raises(ValueError, match=r"B\[2\].*sum to one"):
        Agent(**kw)


def test_A_shape_must_match_its_dependency_list(model):
    kw = _kw(model)
    kw["A_dependencies"] = [[0], [0, 2], [1, 2]]  # A[1] is laid out as [2, 0]
    with pytest.raises(ValueError, match=r"A\[1\].*A_dependencies\[1\]"):
        Agent(**kw)


def test_B_shape_must_match_its_dependency_list(model):
    kw = _kw(model)
    kw["B_dependencies"] = [[0], [1, 0], [2, 1]]
    with pytest.raises(ValueError, match=r"B\[1\].*B_dependencies\[1\]"):
        Agent(**kw)


def test_other_bad_arguments(model):
    with pytest.raises(ValueError, match="inference_algo"):
        Agent(**_kw(model), inference_algo="mmp")
    with pytest.raises(ValueError, match="must contain factor"):
        Agent(**_kw(model, B_dependencies=[[0], [0, 2], [2, 1]]))
    agent = Agent(**_kw(model), action_selection="stochastic")
    q_pi = jnp.ones((1, agent.policies.num_policies)) / agent.policies.num_policies
    with pytest.raises(ValueError, match="random number generator key"):
        agent.sample_action(q_pi)
    with pytest.raises(ValueError, match="modalities"):
        agent.infer_states([jnp.zeros(1, dtype=int)], agent.D)


def test_pure_functions_jit_and_vmap(model):
    A, B, D = ([jnp.asarray(x) for x in model[k]] for k in ("A", "B", "D"))
    Ad, Bd = model["A_dependencies"], model["B_dependencies"]
    obs = jnp.asarray(np.random.default_rng(0).integers(0, 3, size=(5, 3)))
    f = jax.jit(jax.vmap(lambda o: cat.fpi(A, list(o), D, Ad)))
    qs = f(obs)
    for i in range(5):
        for a, b in zip(cat.fpi(A, list(obs[i]), D, Ad), qs):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b[i]), atol=1e-6)
    pols = efe.construct_policies(model["num_controls"], 1)
    q_pi, neg = jax.jit(lambda q: efe.infer_policies(q, A, B, model["C"], pols, Ad, Bd))([x[0] for x in qs])
    assert q_pi.shape == neg.shape == (len(pols),)
    terms = efe.efe_terms([x[0] for x in qs], A, B, model["C"], jnp.asarray(pols[1]), Ad, Bd)
    np.testing.assert_allclose(float(-(terms.risk + terms.ambiguity)), float(neg[1]), atol=1e-5)


@pytest.mark.parametrize("algo", ["fpi", "vmp", "exact"])
def test_out_of_range_observation_names_its_modality(model, algo):
    agent = Agent(**_kw(model), inference_algo=algo)
    good = [jnp.asarray([0]), jnp.asarray([2]), jnp.asarray([4])]  # num_obs = [4, 3, 5]
    qs = agent.infer_states(good, agent.D)
    assert all(bool(jnp.all(jnp.isfinite(q))) for q in qs)
    for m, bad in ((0, 9), (1, 3), (2, -1)):
        obs = list(good)
        obs[m] = jnp.asarray([bad])
        with pytest.raises(ValueError, match=rf"modality {m}: value {bad} is outside 0\.\.{model['num_obs'][m] - 1}"):
            agent.infer_states(obs, agent.D)


def test_out_of_range_observation_in_the_pure_functions(model):
    A, B, D = ([jnp.asarray(x) for x in model[k]] for k in ("A", "B", "D"))
    Ad, Bd = model["A_dependencies"], model["B_dependencies"]
    with pytest.raises(ValueError, match=r"modality 0: value 9 is outside 0\.\.3"):
        cat.fpi(A, [jnp.asarray(9), jnp.asarray(0), jnp.asarray(0)], D, Ad)
    obs = [jnp.asarray([0, 1]), jnp.asarray([0, 7]), jnp.asarray([0, 0])]
    with pytest.raises(ValueError, match=r"modality 1: value 7 is outside 0\.\.2"):
        cat.hmm_filter(A, B, D, obs, jnp.zeros((1, 3), dtype=jnp.int32), Ad, Bd)


def _learning_agent(model, batch=2):
    kw = _kw(model, pA=model["pA"], pB=model["pB"], learn_A=True, learn_B=True, batch_size=batch)
    return Agent(**kw)


def test_learn_B_without_or_with_wrong_actions_is_an_error(model):
    agent = _learning_agent(model)
    T, F = 3, 3
    rng = np.random.default_rng(0)
    beliefs = [jax.nn.softmax(jnp.asarray(rng.normal(size=(2, T, n)), jnp.float32)) for n in model["num_states"]]
    obs = [jnp.asarray(rng.integers(0, n, size=(2, T))) for n in model["num_obs"]]
    with pytest.raises(ValueError, match=r"learn_B=True needs actions of shape \(batch, 2, 3\).*actions=None"):
        agent.infer_parameters(beliefs, obs, None)
    with pytest.raises(ValueError, match=r"learn_B=True needs actions.*got shape \(2, 1, 3\)"):
        agent.infer_parameters(beliefs, obs, jnp.zeros((2, 1, F), dtype=jnp.int32))
    with pytest.raises(ValueError, match=r"got shape \(2, 2, 2\)"):
        agent.infer_parameters(beliefs, obs, jnp.zeros((2, T - 1, 2), dtype=jnp.int32))
    with pytest.raises(ValueError, match=r"got shape \(2, 5, 3\)"):
        agent.infer_parameters(beliefs, obs, jnp.zeros((2, 5, F), dtype=jnp.int32))
    # T-1 actions learn B; T actions (pymdp's convention: the last one ignored) give the same update
    acts = jnp.asarray(np.stack([rng.integers(0, n, size=(2, T)) for n in model["num_controls"]], -1))
    new = agent.infer_parameters(beliefs, obs, acts[:, : T - 1])
    same = agent.infer_parameters(beliefs, obs, acts)
    for f in range(F):
        assert not np.allclose(np.asarray(new.pB[f]), np.asarray(agent.pB[f]))
        np.testing.assert_array_equal(np.asarray(new.pB[f]), np.asarray(same.pB[f]))
    # one belief: no transition to learn from, so B is left as it is even without actions
    one = agent.infer_parameters([b[:, :1] for b in beliefs], [o[:, :1] for o in obs], None)
    for f in range(F):
        np.testing.assert_array_equal(np.asarray(one.pB[f]), np.asarray(agent.pB[f]))


def test_learn_A_rejects_out_of_range_observations(model):
    agent = _learning_agent(model)
    beliefs = [jnp.ones((2, 1, n)) / n for n in model["num_states"]]
    obs = [jnp.asarray([[0], [4]]), jnp.asarray([[0], [0]]), jnp.asarray([[0], [0]])]
    with pytest.raises(ValueError, match=r"modality 0: value 4 is outside 0\.\.3"):
        agent.infer_parameters(beliefs, obs, None)


@pytest.mark.parametrize("batch", [1, 2])
def test_time_indexed_C_is_read_from_the_explicit_policy_length(model, batch):
    """A (policy_len, num_obs) C with policy_len == batch_size is time-indexed when A has no batch axis (pymdp's
    rule); with a batched A the same shape is a batch of C vectors."""
    policy_len = batch
    rng = np.random.default_rng(1)
    C_time = [rng.normal(size=(policy_len, n)).astype(np.float32) for n in model["num_obs"]]
    agent = Agent(**_kw(model, C=C_time, batch_size=batch, policy_len=policy_len))
    for m, c in enumerate(C_time):
        assert agent.C[m].shape == (batch, policy_len, model["num_obs"][m])
        for b in range(batch):
            np.testing.assert_array_equal(np.asarray(agent.C[m][b]), c)
    # batched A (leading axis of the batch size): the same 2-D shape now means one C vector per batch element
    A_batched = [np.broadcast_to(a, (batch,) + a.shape) for a in model["A"]]
    agent_b = Agent(**_kw(model, A=A_batched, C=C_time, batch_size=batch, policy_len=policy_len))
    for m, c in enumerate(C_time):
        assert agent_b.C[m].shape == (batch, model["num_obs"][m])
        np.testing.assert_array_equal(np.asarray(agent_b.C[m]), c)
    # explicit 3-D layout and the unambiguous cases
    agent3 = Agent(**_kw(model, C=[c[None] for c in C_time], batch_size=batch, policy_len=policy_len))
    for m in range(3):
        np.testing.assert_array_equal(np.asarray(agent3.C[m]), np.asarray(agent.C[m]))
    C3 = [rng.normal(size=(3, n)).astype(np.float32) for n in model["num_obs"]]
    agent_t = Agent(**_kw(model, C=C3, batch_size=batch, policy_len=3))
    assert agent_t.C[0].shape == (batch, 3, model["num_obs"][0])
    with pytest.raises(ValueError, match=r"C\[0\] has shape \(5, 4\); its leading axis is neither"):
        Agent(**_kw(model, C=[np.zeros((5, n), np.float32) for n in model["num_obs"]], batch_size=batch, policy_len=policy_len))


@pytest.mark.parametrize("offset, accepted", [(5e-6, True), (5e-5, False)])
def test_one_normalisation_tolerance_for_the_agent_and_the_model(model, offset, accepted):
    """The pymdp-style Agent and a model Level share one check: |column sum - 1| <= NORMALISATION_ATOL (1e-5)."""
    from aihgm.model import Categorical, CategoricalLikelihood, CategoricalPrior, CategoricalTransition, HierarchicalModel, Level
    from aihgm.model.conditionals import NORMALISATION_ATOL

    assert NORMALISATION_ATOL == 1e-5
    A0 = np.asarray(model["A"][0], np.float64)
    A0 = A0 / A0.sum(0, keepdims=True)
    A0[0, 0] += offset  # one column sums to 1 + offset
    kw = _kw(model)
    kw["A"] = [A0] + list(kw["A"][1:])
    level = Level("fast", states=[Categorical("s", 3)], transitions={"s": CategoricalTransition(np.eye(3), ["s"])},
                  initial_states={"s": CategoricalPrior(np.full(3, 1 / 3))}, sees=[Categorical("o", 4)],
                  likelihoods={"o": CategoricalLikelihood(A0, ["s"])})
    if accepted:
        Agent(**kw)
        HierarchicalModel([level])
    else:
        with pytest.raises(ValueError, match=r"A\[0\]: probabilities must sum to one over the observation axis.*tolerance 1e-05"):
            Agent(**kw)
        with pytest.raises(ValueError, match=r"level 'fast', likelihood of modality 'o'.*sum to one.*tolerance 1e-05"):
            HierarchicalModel([level])


def test_negative_probabilities_are_rejected_by_the_agent(model):
    kw = _kw(model)
    B0 = np.asarray(kw["B"][0]).copy()
    B0[0, 0, 0] += 1.5
    B0[1, 0, 0] -= 1.5  # the column still sums to one
    assert B0[1, 0, 0] < 0
    kw["B"] = [B0] + list(kw["B"][1:])
    with pytest.raises(ValueError, match=r"B\[0\]: probabilities must be finite and non-negative"):
        Agent(**kw)


def test_update_A_rejects_out_of_range_observations(model):
    from aihgm.messages import learning

    qs = [jnp.ones((2, n)) / n for n in model["num_states"]]
    obs = [jnp.asarray([0, 1]), jnp.asarray([0, 3]), jnp.asarray([0, 0])]
    with pytest.raises(ValueError, match=r"modality 1: value 3 is outside 0\.\.2"):
        learning.update_A([jnp.asarray(p) for p in model["pA"]], obs, qs, model["A_dependencies"])
