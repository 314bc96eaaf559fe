"""Declaring explicit, factorised, multi-rate hierarchical generative models (issue 3).

A model is a stack of :class:`Level` s (fastest first) joined by :class:`Descending` and :class:`Ascending`
links, wrapped in a :class:`HierarchicalModel`. From it you get its joint density as named terms
(:func:`log_joint`), ancestral samples on every level's clock (:func:`sample`), a NumPyro model
(:func:`numpyro_model`), a summary table and a diagram. Categorical parts follow pymdp's A/B/C/D conventions.

References: the seed paper's Methods (the joint density of the hierarchy); Friston et al. (2017), "Deep temporal
models and active inference"; pymdp (Heins et al. 2022) for tensor layouts.
"""

from aihgm.model.conditionals import Conditional, FromCallable, Gaussian, LinearGaussian, Table
from aihgm.model.density import contexts, log_joint
from aihgm.model.diagram import draw, to_dot, to_mermaid
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical, Continuous
from aihgm.model.hierarchy import HierarchicalModel, model_parameters, stack_parameters
from aihgm.model.level import Level
from aihgm.model.likelihoods import CategoricalLikelihood, LinearGaussianLikelihood
from aihgm.model.links import Ascending, Descending
from aihgm.model.numpyro_model import numpyro_model, site_name, stack_sites
from aihgm.model.policies import CategoricalPolicy, ComponentPolicy
from aihgm.model.priors import CategoricalPrior, GaussianPrior
from aihgm.model.sampling import sample
from aihgm.model.summary import summary
from aihgm.model.transitions import CategoricalTransition, LinearGaussianTransition

__all__ = [
    "Ascending", "Categorical", "CategoricalLikelihood", "CategoricalPolicy", "CategoricalPrior",
    "CategoricalTransition", "ComponentPolicy", "Conditional", "Continuous", "Descending", "FromCallable",
    "Gaussian", "GaussianPrior", "HierarchicalModel", "Level", "LinearGaussian", "LinearGaussianLikelihood",
    "LinearGaussianTransition", "ModelSpecificationError", "Table", "contexts", "draw", "log_joint",
    "model_parameters", "numpyro_model", "sample", "site_name", "stack_parameters", "stack_sites", "summary", "to_dot",
    "to_mermaid",
]
