"""Likelihoods p(o^m_t | s_t) of one observation modality given the level's current states.

- :func:`CategoricalLikelihood` -- pymdp's A[m]: shape (n_obs_m, *n of A_dependencies[m]), columns normalised
  over axis 0: p(o = i | s_deps = j, k, ...) = A[m][i, j, k, ...].
- :func:`LinearGaussianLikelihood` -- o = sum_j H_j s_j + b + eps, eps ~ N(0, Pi^{-1}); Pi is the sensory
  (e.g. proprioceptive) precision, addressable as ``"<level>/precision/<modality>"``.
- :class:`~aihgm.model.conditionals.Gaussian` -- o ~ N(g(s), Pi^{-1}) with a nonlinear g.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from aihgm.model.conditionals import Gaussian, LinearGaussian, Table

__all__ = ["CategoricalLikelihood", "LinearGaussianLikelihood", "Gaussian"]


def CategoricalLikelihood(A: Any, dependencies: Sequence[str]) -> Table:  # noqa: N802
    """A[m][o, s[dependencies[0]], s[dependencies[1]], ...] = p(o | s)."""
    return Table(A, tuple(dependencies))


def LinearGaussianLikelihood(  # noqa: N802
    weights: Mapping[str, Any], precision: Any, offset: Any = None
) -> LinearGaussian:
    """o = sum_j H_j s_j + offset + eps, eps ~ N(0, precision^{-1}); ``weights`` maps factor names to H_j."""
    return LinearGaussian(weights, precision, offset)
