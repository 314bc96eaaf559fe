r"""Action selection from the posterior over policies.

Two modes, as in pymdp (Heins et al. 2022):

- ``"full"``: choose a policy :math:`\pi \sim \sigma(\alpha \ln q(\pi))` (or its mode) and emit its first action;
- ``"marginal"``: per control factor, the action marginal :math:`q(u^f) = \sum_\pi q(\pi) [\pi_1^f = u^f]`, then
  :math:`u^f \sim \sigma(\alpha \ln q(u^f))` (or its mode) independently per factor.

``action_selection="deterministic"`` takes the mode; ``"stochastic"`` samples with action precision
:math:`\alpha` (Parr & Friston 2019, "Generalised free energy and active inference", Biol. Cybern. 113:495).
"""

from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
from jax import random

from aihgm.messages._tensor import log_stable

__all__ = ["action_marginals", "sample_policy", "sample_action"]


def action_marginals(q_pi: jax.Array, policies: jax.Array, num_controls: Sequence[int]) -> list[jax.Array]:
    r"""Marginal over each factor's first action: :math:`q(u^f) = \sum_\pi q(\pi)\,[\pi_{1}^f = u^f]`."""
    policies = jnp.asarray(policies)
    return [
        jnp.where(jnp.arange(n)[:, None] == policies[None, :, 0, f], q_pi[None, :], 0.0).sum(-1)
        for f, n in enumerate(num_controls)
    ]


def _choose(p: jax.Array, action_selection: str, alpha, rng_key) -> jax.Array:
    if action_selection == "deterministic":
        return jnp.argmax(p, axis=-1)
    if action_selection == "stochastic":
        if rng_key is None:
            raise ValueError("stochastic action selection needs an rng_key")
        return random.categorical(rng_key, alpha * log_stable(p))
    raise ValueError(f"action_selection must be 'deterministic' or 'stochastic', not {action_selection!r}")


def sample_policy(
    q_pi: jax.Array,
    policies: jax.Array,
    action_selection: str = "deterministic",
    alpha: float | jax.Array = 16.0,
    rng_key: jax.Array | None = None,
) -> jax.Array:
    """Select a policy (mode, or sample from ``softmax(alpha * log q_pi)``) and return its first action per factor."""
    idx = _choose(q_pi, action_selection, alpha, rng_key)
    return jnp.asarray(policies)[idx, 0]


def sample_action(
    q_pi: jax.Array,
    policies: jax.Array,
    num_controls: Sequence[int],
    action_selection: str = "deterministic",
    alpha: float | jax.Array = 16.0,
    rng_key: jax.Array | None = None,
) -> jax.Array:
    """Per control factor, select from the action marginal (mode, or sample with precision ``alpha``).

    One key is used for all factors, as pymdp does.
    """
    marg = action_marginals(q_pi, policies, num_controls)
    return jnp.stack([_choose(m, action_selection, alpha, rng_key) for m in marg])
