"""Inverting a level by message passing: belief updates, expected free energy, action, learning, free energy.

One idea per module; every function is pure JAX on unbatched arrays in pymdp's layouts (``vmap`` for batches):

- :mod:`~aihgm.messages.categorical` -- fixed-point iteration, variational message passing, exact (HMM) filtering;
- :mod:`~aihgm.messages.efe` -- expected free energy of policies (risk + ambiguity, novelty), habits, precision;
- :mod:`~aihgm.messages.action` -- deterministic / stochastic action selection with precision alpha;
- :mod:`~aihgm.messages.learning` -- Dirichlet learning of A and B;
- :mod:`~aihgm.messages.gaussian` -- Kalman filtering, Laplace / predictive-coding updates, action as a gradient;
- :mod:`~aihgm.messages.free_energy` -- variational free energy (complexity - accuracy) and prediction errors;
- :mod:`~aihgm.messages.level_categorical` / :mod:`~aihgm.messages.level_gaussian` -- one level of a
  :class:`~aihgm.model.HierarchicalModel` inverted at one tick (prior, posterior, read-outs, action);
- :mod:`~aihgm.messages.hierarchy` -- the scheduler: every level on its own clock, descending priors and ascending
  evidence, records per level and tick (:class:`~aihgm.messages.hierarchy.HierarchicalAgent`, ``rollout``).
"""

from aihgm.messages import action, categorical, efe, free_energy, gaussian, hierarchy, learning
from aihgm.messages.hierarchy import HierarchicalAgent, LevelOptions, OnlineAgent, on_own_clock, rollout

__all__ = [
    "HierarchicalAgent", "LevelOptions", "OnlineAgent", "action", "categorical", "efe", "free_energy", "gaussian",
    "hierarchy", "learning", "on_own_clock", "rollout",
]
