r"""The planning level's belief on the host, every 2 s: a categorical filter over the task, and its free energy.

For stand, reach and walk the level holds the command given on the command line: its state ``task`` has the
identity transition and the identity likelihood, and the command is seen. One tick is exact Bayesian filtering of
a categorical level (:func:`aihgm.messages.categorical` with one factor and one modality, where the fixed point is
reached in one step): :math:`q(s) \propto A[o, s]\,(B q_{k-1})(s)` with read-outs
:math:`F = \mathrm{KL}[q \| \text{prior}] - E_q \ln A[o, s]`.
"""

from __future__ import annotations

import numpy as np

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
