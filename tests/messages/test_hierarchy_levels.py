"""Per-level schemes inside the scheduler: Laplace, several Gaussian factors, categorical hierarchies, stochastic action."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.messages.gaussian import LinearGaussianParams, kalman_filter, laplace_update
from aihgm.messages.hierarchy import HierarchicalAgent, LevelOptions, rollout
from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition,
    Continuous, Descending, Gaussian, GaussianPrior, HierarchicalModel, Level, LinearGaussianLikelihood,
    LinearGaussianTransition,
)


def _nonlinear(g):
    lv = Level("nl", states=[Continuous("x", 1)],
               transitions={"x": LinearGaussianTransition("x", F=[[1.0]], precision=100.0)},
               initial_states={"x": GaussianPrior([0.3], 4.0)}, sees=[Continuous("y", 1)],
               likelihoods={"y": Gaussian(lambda inp: g(inp["x"]), precision=50.0, parents=("x",))})
    return HierarchicalModel([lv])


def test_nonlinear_level_runs_the_laplace_update():
    g = lambda x: jnp.sin(2.0 * x) + x  # noqa: E731
    model = _nonlinear(g)
    y = jnp.asarray([[1.1], [1.3], [0.9]], jnp.float32)
    _, rec = rollout(model, {"nl": {"y": y}})
    r = rec["nl"]
    ref = laplace_update(g, y[0], jnp.array([0.3]), 4.0 * jnp.eye(1), 50.0 * jnp.eye(1), num_iter=16)
    np.testing.assert_allclose(r["posterior"]["mean"][0], ref.mean, rtol=1e-5)
    np.testing.assert_allclose(r["posterior"]["cov"][0], jnp.linalg.inv(ref.precision), rtol=1e-4)
    np.testing.assert_allclose(r["free_energy"], r["complexity"] - r["accuracy"], atol=1e-5)
    # a linear map given as a nonlinear Gaussian: Laplace (Gauss-Newton) equals Kalman
    lin = _nonlinear(lambda x: 2.0 * x)
    _, a = rollout(HierarchicalAgent(lin, {"nl": LevelOptions(inference="laplace")}), {"nl": {"y": y}})
    _, b = rollout(HierarchicalAgent(lin, {"nl": LevelOptions(inference="kalman")}), {"nl": {"y": y}})
    np.testing.assert_allclose(a["nl"]["posterior"]["mean"], b["nl"]["posterior"]["mean"], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(a["nl"]["free_energy"], b["nl"]["free_energy"], rtol=1e-4, atol=1e-4)


def test_two_gaussian_factors_stack_into_one_kalman_filter():
    dt = 0.1
    lv = Level("pv", states=[Continuous("p", 1), Continuous("v", 1)],
               transitions={"p": LinearGaussianTransition("p", F=[[1.0]], precision=400.0, inputs={"v": [[dt]]}),
                            "v": LinearGaussianTransition("v", F=[[0.9]], precision=25.0)},
               initial_states={"p": GaussianPrior([0.0], 1.0), "v": GaussianPrior([0.5], 4.0)},
               sees=[Continuous("y", 1)], likelihoods={"y": LinearGaussianLikelihood({"p": [[1.0]]}, precision=100.0)})
    model = HierarchicalModel([lv])
    y = jnp.asarray(np.random.default_rng(0).normal(size=(20, 1)), jnp.float32)
    _, rec = rollout(model, {"pv": {"y": y}})
    params = LinearGaussianParams(jnp.array([0.0, 0.5]), jnp.diag(jnp.array([1.0, 0.25])),
                                  jnp.array([[1.0, dt], [0.0, 0.9]]), jnp.diag(jnp.array([1 / 400, 1 / 25])),
                                  jnp.array([[1.0, 0.0]]), jnp.eye(1) / 100.0)
    ref = kalman_filter(params, y)
    np.testing.assert_allclose(rec["pv"]["posterior"]["mean"], ref.filtered_means, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(rec["pv"]["errors"]["v"], ref.filtered_means[:, 1:] - ref.predicted_means[:, 1:],
                               rtol=1e-3, atol=1e-5)


def _categorical_hierarchy(period=2):
    B = np.zeros((3, 3, 2))
    B[:, :, 0] = np.roll(np.eye(3), 1, axis=0) * 0.9 + 0.1 / 3   # mode 0: step forward
    B[:, :, 1] = np.eye(3) * 0.9 + 0.1 / 3                        # mode 1: stay
    A = np.eye(3) * 0.8 + 0.2 / 3
    fast = Level("fast", states=[Categorical("s", 3)],
                 transitions={"s": CategoricalTransition(B, ["s"], control="mode")},
                 initial_states={"s": CategoricalPrior([0.6, 0.2, 0.2])},
                 sees=[Categorical("o", 3)], likelihoods={"o": CategoricalLikelihood(A, ["s"])})
    pred = np.array([[0.5, 0.2], [0.3, 0.3], [0.2, 0.5]])
    slow = Level("slow", states=[Categorical("task", 2)], actions=[Categorical("mode", 2)],
                 transitions={"task": CategoricalTransition(np.array([[0.9, 0.1], [0.1, 0.9]]), ["task"])},
                 initial_states={"task": CategoricalPrior([0.5, 0.5])},
                 policies={"mode": CategoricalPolicy(np.array([[0.8, 0.2], [0.2, 0.8]]), ["task"])},
                 sees=[Categorical("summary", 3)], period=period)
    link = Ascending("fast", "slow", "summary", CategoricalLikelihood(np.eye(3), ["s"]),
                     prediction=CategoricalLikelihood(pred, ["task"]))
    return HierarchicalModel([fast, slow], [Descending("slow", "fast"), link]), B, A, pred


def test_categorical_hierarchy_messages_by_hand():
    model, B, A, pred = _categorical_hierarchy()
    o = jnp.asarray([0, 1, 1, 2], jnp.int32)
    _, rec = rollout(model, {"fast": {"o": o}, "slow": {}})
    f, s = rec["fast"], rec["slow"]
    q0 = np.array([0.6, 0.2, 0.2]) * A[0]
    q0 /= q0.sum()
    np.testing.assert_allclose(f["posterior"]["s"][0], q0, rtol=1e-5)
    # ascending: the lower posterior is a soft observation of 'summary', explained by the prediction table
    np.testing.assert_allclose(s["observations"]["summary"][0], q0, rtol=1e-5)
    task = np.array([0.5, 0.5]) * np.exp(q0 @ np.log(pred))
    task /= task.sum()
    np.testing.assert_allclose(s["posterior"]["task"][0], task, rtol=1e-5)
    # descending: the action the slow level took before that evidence, as probabilities, selects B by its average
    mode = np.array([[0.8, 0.2], [0.2, 0.8]]) @ np.array([0.5, 0.5])
    np.testing.assert_allclose(f["context"]["mode"][1], mode, rtol=1e-5)
    prior1 = (B @ mode) @ q0
    np.testing.assert_allclose(f["prior"]["s"][1], prior1, rtol=1e-5)
    # the slow level is held at t = 1 and updated at t = 2 (period 2)
    np.testing.assert_array_equal(np.asarray(s["updated"]), [True, False, True, False])
    np.testing.assert_array_equal(s["posterior"]["task"][1], s["posterior"]["task"][0])
    np.testing.assert_allclose(s["free_energy"], s["complexity"] - s["accuracy"], atol=1e-6)


def test_stochastic_action_selection_depends_on_the_key():
    model, *_ = _categorical_hierarchy(period=1)
    agent = HierarchicalAgent(model, {"slow": LevelOptions(action_selection="stochastic", alpha=1.0)})
    o = {"fast": {"o": jnp.zeros(30, jnp.int32)}, "slow": {}}
    runs = [np.asarray(rollout(agent, o, jax.random.PRNGKey(k))[1]["slow"]["action"]["mode"]) for k in range(3)]
    assert any(not np.array_equal(runs[0], r) for r in runs[1:])
    np.testing.assert_array_equal(runs[0], np.asarray(rollout(agent, o, jax.random.PRNGKey(0))[1]["slow"]["action"]["mode"]))
