r"""The planning level's belief on the host, every 2 s: a categorical filter over the task, its free energy, and
for a task with its own planning level (:class:`TaskPlanning`, task 1) its sub-goal by a planner.

For stand, reach and walk the level holds the command given on the command line: its state ``task`` has the
identity transition and the identity likelihood, and the command is seen. One tick is exact Bayesian filtering of
a categorical level (:func:`aihgm.messages.categorical` with one factor and one modality, where the fixed point is
reached in one step): :math:`q(s) \propto A[o, s]\,(B q_{k-1})(s)` with read-outs
:math:`F = \mathrm{KL}[q \| \text{prior}] - E_q \ln A[o, s]`.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.messages import efe
from aihgm.model import HierarchicalModel
from aihgm.robot.model import PLANNING

_EPS = 1e-16


class PlanningBelief:
    def __init__(self, model: HierarchicalModel, command: str | None = None):
        lv = model.level(PLANNING)
        self.labels = lv.factors["task"].labels
        self.A = np.asarray(lv.likelihoods["command"].probs, float)
        self.B = np.asarray(lv.transitions["task"].probs, float)
        self.D = np.asarray(lv.initial_states["task"].probs, float)
        self.observed = int(np.argmax(self.D)) if command is None else self.labels.index(command)
        self.q = None

    def update(self) -> dict:
        prior = self.D if self.q is None else self.B @ self.q
        likelihood = self.A[self.observed]
        q = likelihood * prior
        q = q / q.sum()
        log_q, log_prior = np.log(q + _EPS), np.log(prior + _EPS)
        complexity = float(q @ (log_q - log_prior))
        accuracy = float(q @ np.log(likelihood + _EPS))
        predicted = self.A @ prior
        error = np.eye(len(q))[self.observed] - predicted
        self.q = q
        return {"free_energy": complexity - accuracy, "complexity": complexity, "accuracy": accuracy,
                "errors/command": error, "posterior/task": q}


PLANNERS = ("efe", "dqn", "random")


@functools.partial(jax.jit, static_argnames=("A_dependencies", "B_dependencies"))
def _expected_free_energy(qs, A, B, C, policies, A_dependencies, B_dependencies, gamma):
    """:func:`aihgm.messages.efe.infer_policies`, compiled once per process for a model's shapes (its arrays are
    arguments, so a lesioned model reuses the compilation)."""
    return efe.infer_policies(qs, A, B, C, policies, A_dependencies, B_dependencies, gamma=gamma)


class TaskPlanning:
    r"""A task's own categorical planning level on the host, every 2 s (:meth:`update`):

    1. its observations, the task's ascending messages (``observe()``: modality -> outcome index);
    2. its belief by :class:`aihgm.messages.level_categorical.CategoricalLevel`: the empirical prior (D, then
       :math:`B(u_{k-1})\,q_{k-1}`), the posterior by fixed-point iteration, the read-outs (free energy, complexity,
       accuracy, prediction errors per modality);
    3. its action ``goal``, by the ``planner``:

       - ``efe``: the policy of least expected free energy over ``policy_len`` ticks
         (:func:`aihgm.messages.efe.infer_policies`, :math:`q(\pi) = \sigma(-\gamma G)`), its first action;
       - ``dqn``: the learned amortised policy, the greedy action of the Double-DQN's Q-network on the observations
         (:class:`aihgm.planners.dqn.DQNPolicy`);
       - ``random``: the level's habit, uniform over the sub-goals (the seed's Fig. 4), drawn from the run's seed.
    """

    def __init__(self, model: HierarchicalModel, observe, planner: str = "efe", seed: int = 0, policy_len: int = 3,
                 dqn=None):
        from aihgm.messages._level_common import LevelOptions
        from aihgm.messages.level_categorical import CategoricalLevel

        if planner not in PLANNERS:
            raise ValueError(f"unknown planner {planner!r}; known: {', '.join(PLANNERS)}")
        self.level = CategoricalLevel(model, model.index(PLANNING), LevelOptions(policy_len=policy_len, planner="efe"))
        self.observe, self.planner, self.dqn = observe, planner, dqn
        self.rng = np.random.default_rng([seed, 9_001])
        lv = model.level(PLANNING)
        self.habit = np.asarray(lv.policies["goal"].probs, float)
        self.labels = lv.action_factors["goal"].labels
        self.post, self.env, self.goal = None, {}, None
        self.timeline: list[dict] = []

    def update(self) -> dict:
        lv = self.level
        obs = self.observe()
        first = self.post is None
        prior = lv.prior(lv.initial_belief() if first else self.post, self.env, {}, first)
        post = lv.posterior(prior, obs)
        reads = lv.readouts(prior, post, obs, None)
        q_goal = self.choose(post, obs)
        goal = int(np.argmax(q_goal)) if self.planner != "random" else int(self.rng.choice(len(q_goal), p=q_goal))
        self.post, self.goal = post, goal
        self.env = lv.env_after({"goal": jnp.asarray(goal)}, None)
        self.timeline.append({"observed": {m: int(o) for m, o in obs.items()}, "goal": self.labels[goal],
                              "belief": {f: [round(float(v), 3) for v in post[f]] for f in lv.order}})
        out = {"free_energy": reads["free_energy"], "complexity": reads["complexity"], "accuracy": reads["accuracy"],
               "goal": goal, "q_goal": q_goal}
        out.update({f"errors/{m}": e for m, e in reads["errors"].items()})
        out.update({f"posterior/{f}": q for f, q in post.items()})
        return out

    def choose(self, post: dict, obs: dict) -> np.ndarray:
        """The probability of each sub-goal under the planner, given the belief ``post`` (factor -> probabilities)
        and the observations ``obs``."""
        lv = self.level
        if self.planner == "random":
            return self.habit
        if self.planner == "dqn":
            q = self.dqn.q(obs)
            return np.eye(len(q))[int(np.argmax(q))]
        qs = [post[f] for f in lv.order]
        q_pi, _ = _expected_free_energy(qs, lv.A, lv._planning_B({}), lv.C, lv.policies, tuple(lv.A_deps),
                                        tuple(lv.B_deps), lv.options.gamma)
        first = np.asarray(lv.policies)[:, 0, lv.controls["goal"][0]]
        return np.bincount(first, weights=np.asarray(q_pi, float), minlength=len(self.labels))
