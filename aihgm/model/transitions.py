"""Transitions p(s_t | s_{t-1}, a_{t-1}, c_t, o_{t-1}) of one state factor.

The scope of a transition at tick t of its level: the level's state factors and actions at t-1, its
observations at t-1 (only modalities the level *sees*: the information factorisation), and the descending
context c_t (the held action of the level above). This is the seed's
p(s^n_t | s^n_{t-1}, a^n_{t-1}, o_{t-1}, a^{n+1}) (Methods, Yuan et al.).

- :func:`CategoricalTransition` -- pymdp's B[f]: shape (n_f, *n of B_dependencies[f], n_controls), columns
  normalised over axis 0; ``control`` names a categorical action of the level or a categorical context.
- :func:`LinearGaussianTransition` -- x_t = F x_{t-1} + sum_j G_j u_j + b + eps, eps ~ N(0, Pi^{-1}).
- :class:`~aihgm.model.conditionals.Gaussian` -- a nonlinear mean function with a precision.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from aihgm.model.conditionals import Gaussian, LinearGaussian, Table

__all__ = ["CategoricalTransition", "LinearGaussianTransition", "Gaussian"]


def CategoricalTransition(B: Any, dependencies: Sequence[str], control: str | None = None) -> Table:  # noqa: N802
    """B[f][s_t, s_{t-1}[dependencies...], u_{t-1}] = p(s_t | ...), pymdp's layout."""
    return Table(B, tuple(dependencies), control)


def LinearGaussianTransition(  # noqa: N802
    factor: str, F: Any, precision: Any, inputs: Mapping[str, Any] | None = None, offset: Any = None
) -> LinearGaussian:
    """x_t = F x_{t-1} + sum_j G_j u_j + offset + eps, eps ~ N(0, precision^{-1}).

    ``factor`` is the factor's own name (its previous value is multiplied by F); ``inputs`` maps other names in
    scope (actions, context, other factors, observations) to their matrices G_j.
    """
    weights = {factor: F}
    weights.update(dict(inputs or {}))
    return LinearGaussian(weights, precision, offset)
