"""summary(), diagrams, named parts and pymdp-style views."""

import re

import jax
import numpy as np
import pytest

from aihgm.model.diagram import edges
from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition,
    ComponentPolicy, Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussian,
    LinearGaussianLikelihood, log_joint, sample,
)


def toy():
    B = np.zeros((2, 2, 3, 2)) + 0.5  # regime depends on (regime, phase), controlled by 'switch'
    slow = Level("context", states=[Categorical("regime", 2), Categorical("phase", 3)],
                 actions=[Categorical("switch", 2)],
                 transitions={"regime": CategoricalTransition(B, ["regime", "phase"], control="switch"),
                              "phase": CategoricalTransition(np.full((3, 3), 1 / 3), ["phase"])},
                 initial_states={"regime": CategoricalPrior([0.5, 0.5]), "phase": CategoricalPrior(np.full(3, 1 / 3))},
                 policies={"switch": CategoricalPolicy(np.full((2, 2), 0.5), ["regime"])},
                 sees=[Continuous("x_hat", 1)], period=50)
    fast = Level("motor", states=[Continuous("x", 1)], actions=[Continuous("u", 1)],
                 transitions={"x": LinearGaussian({"x": [[0.9]], "u": [[0.1]]}, 100.0)},
                 initial_states={"x": GaussianPrior([0.0], 1.0)},
                 policies={"u": ComponentPolicy(lambda b, c: 2.0 * c["switch"] - 1.0 - b["x"], 1e3)},
                 sees=[Continuous("y", 1)], likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0]]}, 25.0)})
    return HierarchicalModel([fast, slow], [Descending("context", "motor"),
                                            Ascending("motor", "context", "x_hat", LinearGaussianLikelihood({"x": [[1.0]]}, 4.0))])


def test_summary_lists_levels_rates_factors_links_and_counts():
    model = toy()
    text = model.summary(dt=0.002)
    assert re.search(r"context\s+50\s+10 Hz", text) and re.search(r"motor\s+1\s+500 Hz", text)
    assert "regime[2], phase[3]" in text and "y(R^1)" in text and "switch <- context" in text
    assert "context->motor  descending" in text and "motor->context  ascending" in text
    # context: B_regime 24 + B_phase 9 + D 2 + 3 + policy 4 = 42; motor: weights 2 + precision 1 + lik 2 + prior 2 + policy 1
    assert model.parameter_count("context") == 42 and model.parameter_count("motor") == 8
    assert "parameters: 52" in text
    assert "1/50 tick" in model.summary()


def test_diagrams_contain_every_edge():
    model = toy()
    dot, mer = model.to_dot(), model.to_mermaid()
    assert dot.startswith("digraph") and '"context.switch" -> "motor.u" [style=bold, label="descending"]' in dot
    assert '"motor.x" -> "context.x_hat"' in dot and '"context.phase" -> "context.regime"' in dot
    assert mer.startswith("flowchart BT") and mer.count("==>") == 2 and "subgraph motor" in mer


def test_diagrams_draw_edges_into_initial_states_and_actions():
    """A context-dependent D (p(s_0 | c_0)) and initial action prior (p(a_0 | c_0)) are edges of the graph."""
    upper = Level("task", states=[Categorical("goal", 2)], actions=[Categorical("cmd", 2)],
                  transitions={"goal": CategoricalTransition(np.eye(2), ["goal"])},
                  initial_states={"goal": CategoricalPrior([0.5, 0.5])},
                  policies={"cmd": CategoricalPolicy(np.eye(2), ["goal"])}, period=5)
    lower = Level("body", states=[Categorical("pose", 3), Continuous("x", 1)], actions=[Categorical("move", 2)],
                  transitions={"pose": CategoricalTransition(np.full((3, 3), 1 / 3), ["pose"]),
                               "x": LinearGaussian({"x": [[1.0]]}, 10.0)},
                  initial_states={"pose": CategoricalPrior(np.array([[0.8, 0.1], [0.1, 0.1], [0.1, 0.8]]), ["cmd"]),
                                  "x": GaussianPrior([0.0], 1.0)},
                  policies={"move": CategoricalPolicy(np.full((2, 3), 0.5), ["pose"])},
                  initial_actions={"move": CategoricalPrior(np.array([[0.9, 0.2], [0.1, 0.8]]), ["cmd"])})
    model = HierarchicalModel([lower, upper], [Descending("task", "body")])
    got = set(edges(model))
    assert ("task.cmd", "body.pose", "descending") in got  # only D uses the context: this edge is D's
    assert ("task.cmd", "body.move", "descending") in got  # only the initial action prior uses it
    assert not any(v == "body.x" and u.startswith("task.") for u, v, _ in got)  # x's prior has no parents
    dot = model.to_dot()
    assert '"task.cmd" -> "body.pose" [style=bold, label="descending"]' in dot
    assert '"task.cmd" -> "body.move" [style=bold, label="descending"]' in dot
    assert model.to_mermaid().count("==>") == 2


def test_named_parts_and_replace():
    model = toy()
    parts = model.parts()
    for path in ["motor/precision/y", "motor/precision/x", "motor/precision/u", "motor/component/u",
                 "context/B/regime", "context/D/phase", "context->motor", "motor->context",
                 "motor->context/precision", "context/period"]:
        assert path in parts, path
    assert model.get("motor/precision/y") == 25.0
    traj = sample(model, jax.random.PRNGKey(0), 100)
    before = log_joint(model, traj)
    lesioned = model.replace("motor/precision/y", 100.0)
    after = log_joint(lesioned, traj)
    r2 = float(np.sum((np.asarray(traj["motor"]["y"]) - np.asarray(traj["motor"]["x"])) ** 2))
    # log N(r; 0, 1/pi) summed: n/2 log(pi / 2 pi) - pi r^2 / 2
    expected = 50 * np.log(100.0 / 25.0) - (100.0 - 25.0) * r2 / 2
    assert float(after["motor/likelihood/y"] - before["motor/likelihood/y"]) == pytest.approx(expected, rel=1e-4)
    assert float(after["motor/transition/x"]) == pytest.approx(float(before["motor/transition/x"]))
    assert model.get("motor/precision/y") == 25.0  # the original is untouched
    with pytest.raises(KeyError, match="no part"):
        model.get("motor/precision/nothing")


def test_pymdp_views():
    lv = toy().level("context")
    assert set(lv.B) == {"regime", "phase"} and lv.B["regime"].shape == (2, 2, 3, 2)
    assert lv.B_dependencies == {"regime": ("regime", "phase"), "phase": ("phase",)}
    assert lv.B_dependencies_index == {"regime": (0, 1), "phase": (1,)}
    assert lv.B_controls == {"regime": "switch", "phase": None}
    assert set(lv.D) == {"regime", "phase"} and lv.C == {}  # C only for categorical modalities (test_errors)
    assert toy().level("motor").A == {}
