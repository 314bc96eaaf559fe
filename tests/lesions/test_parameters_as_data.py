"""Numeric parameters as data: a lesion of a precision, gain or noise level reuses the compiled step; dose sweeps vmap."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.lesions import cut, dose_sweep, noise, replace, scale, stack_parameters
from aihgm.lesions import lesions as _lesions
from aihgm.messages import hierarchy as _hierarchy
from aihgm.messages.hierarchy import HierarchicalAgent, OnlineAgent, on_own_clock, rollout
from aihgm.model import ComponentPolicy, model_parameters, sample

from test_lesions import P, T, SetPoint, build

KEY = jax.random.PRNGKey(0)
PATH = "position/precision/y"


@pytest.fixture(scope="module")
def model():
    return build()


@pytest.fixture(scope="module")
def obs(model):
    traj = sample(model, jax.random.PRNGKey(0), T)
    return {"position": {"y": traj["position"]["y"]}, "context": {}}


@pytest.fixture
def traces(monkeypatch):
    """Counts traces of the rollout: ``init`` runs once inside each trace of the jitted ``_rollout``."""
    count = [0]
    init = HierarchicalAgent.init

    def counting(self, key, params=None):
        count[0] += 1
        return init(self, key, params)

    monkeypatch.setattr(HierarchicalAgent, "init", counting)
    return count


def leaves_close(a, b, rtol=1e-5):
    assert jax.tree.structure(a) == jax.tree.structure(b)
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
        x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
        np.testing.assert_allclose(x, y, rtol=rtol, atol=rtol * max(1.0, float(np.abs(y).max(initial=0.0))))


def identical(a, b):
    assert jax.tree.structure(a) == jax.tree.structure(b)
    return all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


# -- the split ---------------------------------------------------------------------------------------------------------
def test_parameters_are_the_numeric_parts_and_round_trip(model):
    params = model_parameters(model)
    assert set(params) == {
        "position/precision/x", "position/initial/x/precision", "position/precision/u", "position/precision/y",
        "context/B/regime", "context/D/regime", "context/policy/goal/probs",
        "context->position/gain", "context->position/noise", "context->position/noise_seed",
        "position->context/precision", "position->context/gain", "position->context/noise",
        "position->context/noise_seed", "position->context/prediction/precision",
    }
    assert all(isinstance(v, jax.Array) for v in params.values())
    lesioned = scale(model, PATH, 0.01)
    rebuilt = model.with_parameters(lesioned.parameters())
    assert identical(rebuilt.parameters(), lesioned.parameters())
    assert rebuilt.get("position/component/u") is model.get("position/component/u")  # structure is kept
    with pytest.raises(KeyError):
        model.with_parameters({"position/period": 2})
    # under jit the parameters are tracers and the model is rebuilt around them
    out = jax.jit(lambda p: model.with_parameters(p).parameters())(params)
    assert identical(out, params)


def test_a_structural_change_is_refused_as_parameters(model, obs):
    agent = HierarchicalAgent(model)
    other = replace(model, "position/component/u", SetPoint(1.0, [[-1.0], [1.0]]))
    with pytest.raises(ValueError, match="position/component/u"):
        rollout(agent, obs, KEY, params=other)
    assert isinstance(other.get("position/policy/u"), ComponentPolicy)


# -- compile once ------------------------------------------------------------------------------------------------------
def test_lesions_of_parameters_compile_once(model, obs, traces):
    agent = HierarchicalAgent(model)
    before = _hierarchy._rollout._cache_size()
    intact = rollout(agent, obs, KEY, params=model)[1]
    lesions = [scale(model, PATH, 0.01), cut(model, "position->context"), cut(model, "context->position"),
               noise(model, "position->context", 0.3, jax.random.PRNGKey(1)), scale(model, "context/B/regime", 0.3)]
    runs = [rollout(agent, obs, KEY, params=les)[1] for les in lesions]
    assert traces[0] == 1  # one trace ...
    assert _hierarchy._rollout._cache_size() - before == 1  # ... and one compiled executable for all six runs
    for les, rec in zip(lesions, runs):
        assert not identical(rec, intact)
        leaves_close(rec, rollout(HierarchicalAgent(les), obs, KEY)[1])  # = the lesioned model as constants
    assert traces[0] == 1 + len(lesions)  # (those reference runs compiled one agent each)


def test_online_agent_compiles_its_step_once(model, obs):
    agent = HierarchicalAgent(model)
    for params in (model, scale(model, PATH, 0.1), cut(model, "position->context")):
        online = OnlineAgent(agent, KEY, params=params)
        for t in range(3):
            online.step({"position": {"y": obs["position"]["y"][t]}, "context": {}})
    assert agent._jit_step._cache_size() == 1


def test_a_sweep_of_64_doses_is_one_compile_and_equals_one_by_one(model, obs, traces):
    values = np.geomspace(1e-3, 10.0, 64)
    before = _lesions._sweep._cache_size()
    rec = dose_sweep(model, PATH, values, obs, KEY)
    assert traces[0] == 1 and _lesions._sweep._cache_size() - before == 1
    again = dose_sweep(model, PATH, values[::-1], obs, KEY)  # other doses: no new trace, no new compile
    assert traces[0] == 1 and _lesions._sweep._cache_size() - before == 1
    assert rec["position"]["posterior"]["mean"].shape == (64, T, 1)
    agent = _hierarchy._as_agent(model)
    for d, v in enumerate(values):
        one = rollout(agent, obs, KEY, params=scale(model, PATH, v))[1]
        leaves_close(jax.tree.map(lambda x, d=d: x[d], rec), one)
        leaves_close(jax.tree.map(lambda x, d=d: x[63 - d], again), one)
    # the dose matters: a weaker precision of the sensor widens the posterior
    var = np.asarray(rec["position"]["posterior"]["cov"])[:, -1, 0, 0]
    assert np.all(np.diff(var) < 0)


def test_the_documented_vmap_pattern_sweeps_a_gain_through_a_cut(model, obs):
    agent = HierarchicalAgent(model)
    gains = [0.0, 0.5, 1.0]
    batch = stack_parameters([agent.parameters(scale(model, "position->context", g)) for g in gains])
    rec = jax.vmap(lambda p: rollout(agent, obs, KEY, params=p)[1])(batch)
    for j, g in enumerate(gains):
        leaves_close(jax.tree.map(lambda x, j=j: x[j], rec), rollout(agent, obs, KEY, params=scale(model, "position->context", g))[1])
    slow = on_own_clock(jax.tree.map(lambda x: x[0], rec), model)["context"]
    assert float(np.abs(np.asarray(slow["accuracy"])).max()) == 0.0  # a cut message carries no evidence
    B = np.array([[0.9, 0.1], [0.1, 0.9]])
    expected = [np.array([0.6, 0.4])]
    for _ in range(T // P - 1):
        expected.append(B @ expected[-1])
    np.testing.assert_allclose(np.asarray(slow["posterior"]["regime"]), np.stack(expected), rtol=1e-5, atol=1e-6)


# -- the intact model ----------------------------------------------------------------------------------------------------
def test_intact_parameters_as_data_reproduce_the_constants(model, obs):
    agent = HierarchicalAgent(model)
    static = rollout(agent, obs, KEY)[1]
    data = rollout(agent, obs, KEY, params=model.parameters())[1]
    # beliefs, actions and messages bit for bit; read-outs in the log domain to float32 rounding (XLA folds the
    # logs of constant precisions at compile time, and evaluates them at run time when they are data)
    for level in ("position", "context"):
        for name in ("prior", "posterior", "action", "action_probs", "context", "observations", "errors"):
            assert identical(static[level][name], data[level][name]), (level, name)
    leaves_close(data, static, rtol=1e-6)
    # within parameters-as-data, the intact model and no-op lesions reproduce bit for bit
    assert identical(data, rollout(agent, obs, KEY, params=model.parameters())[1])
    assert identical(data, rollout(agent, obs, KEY, params=scale(model, PATH, 1.0))[1])
    assert identical(data, rollout(agent, obs, KEY, params=scale(model, "position->context", 1.0))[1])
    assert identical(data, rollout(agent, obs, KEY, params=build().parameters())[1])  # an equal model's numbers
    assert identical(data, rollout(agent, obs, KEY, params={k: jnp.asarray(v) for k, v in model.parameters().items()})[1])
