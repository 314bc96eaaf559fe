"""In-silico lesions: pure functions model -> model on the named parts of a hierarchical model.

A lesion addresses a part by its path in :meth:`aihgm.model.HierarchicalModel.parts` -- a precision
(``"joint/precision/encoders"``), a message (``"position->context"``, ascending or descending), a table
(``"context/B/regime"``), a component (``"joint/component/torque"``) -- and returns a new model; the code is
never edited and the intact model is untouched (so the same seed reproduces the intact numbers exactly):

- :func:`scale` -- multiply a precision (or any numeric part); temper a probability table; multiply a message's
  gain (its precision under inversion); scale a component's output;
- :func:`cut` -- a message carries no information (gain 0: the ascending evidence is dropped, a categorical
  descending message becomes uniform, a continuous one zero); a component outputs zeros;
- :func:`noise` -- Gaussian noise on a message at every tick (a seeded key), or a one-off perturbation of a
  numeric part (multiplicative, log-normal, for precisions; on the logits for tables);
- :func:`delay` -- a conduction delay (seconds) on a message;
- :func:`replace` -- put any value in place of a part (a new component, e.g. random high-level commands).

A lesion of a numeric part (a precision, a table, a message's gain or noise) changes only the model's
*parameters* (:meth:`aihgm.model.HierarchicalModel.parameters`), which run as data: ``rollout(agent, obs, key,
params=scale(model, path, v))`` reuses the agent's compiled step, and :func:`dose_sweep` (with
:func:`stack_parameters`) ``vmap`` s a whole sweep of doses as one compiled function. A component, a delay or a
replaced conditional is structure: a new agent compiles anew.

Each returns the lesioned model; :class:`Lesion` records one (name, path, kind, value) so that a study can log
and re-apply it. References: in-silico neuropsychology with generative models -- Parr, Rees & Friston (2018),
"Computational neuropsychology and Bayesian inference", Front. Hum. Neurosci. 12:61.
"""

from aihgm.lesions.lesions import KINDS, Lesion, apply, cut, delay, dose_sweep, noise, replace, scale
from aihgm.model.hierarchy import stack_parameters

__all__ = ["KINDS", "Lesion", "apply", "cut", "delay", "dose_sweep", "noise", "replace", "scale", "stack_parameters"]
