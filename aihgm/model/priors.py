"""Initial-state and initial-action priors p(s^n_0), p(a^n_0) (the seed's "state & action prior").

Their scope is the descending context at tick 0 only (no parents by default).

- :func:`CategoricalPrior` -- pymdp's D[f] (a probability vector of length n_f), or a table over context.
- :func:`GaussianPrior` -- N(mean, precision^{-1}).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from aihgm.model.conditionals import LinearGaussian, Table

__all__ = ["CategoricalPrior", "GaussianPrior"]


def CategoricalPrior(D: Any, dependencies: Sequence[str] = ()) -> Table:  # noqa: N802
    """D[f][s] = p(s_0 = s) (optionally D[f][s, c] = p(s_0 = s | context c))."""
    return Table(D, tuple(dependencies))


def GaussianPrior(mean: Any, precision: Any) -> LinearGaussian:  # noqa: N802
    """s_0 ~ N(mean, precision^{-1})."""
    return LinearGaussian({}, precision, offset=mean)
