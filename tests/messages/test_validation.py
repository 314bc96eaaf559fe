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
