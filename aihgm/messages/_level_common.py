"""Helpers shared by the per-level inversions: options, precisions, how a conditional reads its parents.

Values carried between ticks and levels (see :mod:`aihgm.messages.hierarchy`): a categorical variable is held
as a probability vector (one-hot for an observed or emitted value), a continuous one as a float vector.
A conditional reads a categorical parent as

- its probability vector when the conditional is a :class:`~aihgm.model.Table` or
  :class:`~aihgm.model.LinearGaussian` -- the expectation of the conditional's mean over the parent, i.e. the
  Bayesian model average of the descending predictions (Friston, Parr & de Vries 2017, "The graphical brain");
- its mode (an int32 index) for any other conditional (components, nonlinear means), which may index with it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp

from aihgm.model.conditionals import LinearGaussian, Table
from aihgm.model.factors import Categorical

FLOAT = jnp.float32


@dataclasses.dataclass(frozen=True)
class LevelOptions:
    """How one level is inverted (defaults chosen by factor type).

    Attributes:
        inference: ``"fpi"`` (default), ``"vmp"`` (one-step window) or ``"exact"`` for categorical levels;
            ``"kalman"`` (default when every likelihood is linear-Gaussian) or ``"laplace"`` (default otherwise:
            Gauss-Newton on the free energy) for continuous levels.
        num_iter: iterations of fpi / vmp / Laplace.
        planner: ``"auto"`` (expected free energy when the level declares preferences C and a categorical action
            controls a transition, else the policy prior), ``"efe"`` or ``"policy"``.
        policy_len, gamma, alpha, action_selection, sampling_mode, use_utility, use_states_info_gain, E: as in
            :func:`aihgm.messages.efe.infer_policies` and :func:`aihgm.messages.action.sample_action` (pymdp's
            meanings; ``sampling_mode="full"`` picks a policy, ``"marginal"`` an action per factor).
    """

    inference: str | None = None
    num_iter: int = 16
    planner: str = "auto"
    policy_len: int = 1
    gamma: float = 16.0
    alpha: float = 16.0
    action_selection: str = "deterministic"
    sampling_mode: str = "full"
    use_utility: bool = True
    use_states_info_gain: bool = True
    E: Any = None


def precision_matrix(precision: Any, dim: int) -> jax.Array:
    """A scalar, vector or matrix precision as a (dim, dim) matrix."""
    p = jnp.asarray(precision, FLOAT)
    if p.ndim == 2:
        return p
    return jnp.diag(jnp.broadcast_to(p, (dim,)))


def covariance_matrix(precision: Any, dim: int) -> jax.Array:
    """The inverse of :func:`precision_matrix` (exact reciprocals for scalar and diagonal precisions)."""
    p = jnp.asarray(precision, FLOAT)
    if p.ndim == 2:
        return jnp.linalg.inv(p)
    return jnp.diag(jnp.broadcast_to(1.0 / p, (dim,)))


def block_diag(blocks) -> jax.Array:
    return jax.scipy.linalg.block_diag(*blocks) if blocks else jnp.zeros((0, 0), FLOAT)


def as_probs(value: jax.Array, n: int) -> jax.Array:
    """An integer value as a one-hot vector; a distribution unchanged."""
    value = jnp.asarray(value)
    if jnp.issubdtype(value.dtype, jnp.integer):
        return jax.nn.one_hot(value, n, dtype=FLOAT)
    return value.astype(FLOAT)


def reads_probabilities(cond) -> bool:
    return isinstance(cond, (Table, LinearGaussian))


def parent_inputs(cond, env: Mapping[str, jax.Array], specs: Mapping[str, Any]) -> dict[str, jax.Array]:
    """The inputs of ``cond`` from ``env`` (name -> held value), categorical parents as probabilities or modes."""
    out = {}
    for p in cond.parents:
        v = env[p]
        spec = specs.get(p)
        if isinstance(spec, Categorical) and not reads_probabilities(cond):
            v = jnp.argmax(v).astype(jnp.int32) if jnp.ndim(v) == 1 else jnp.asarray(v, jnp.int32)
        out[p] = v
    return out


def conditional_mean(cond, inputs: Mapping[str, jax.Array]) -> jax.Array:
    """Mean of a Gaussian-type conditional (LinearGaussian, Gaussian, ComponentPolicy, or any distribution)."""
    mean = getattr(cond, "mean", None)
    if callable(mean):
        return jnp.asarray(mean(dict(inputs)), FLOAT)
    return jnp.asarray(cond.distribution(dict(inputs)).mean, FLOAT)


def like(new, old):
    """Cast ``new`` to the dtypes of ``old`` (so both branches of a ``lax.cond`` agree)."""
    return jax.tree.map(lambda n, o: jnp.asarray(n, o.dtype).reshape(o.shape), new, old)
