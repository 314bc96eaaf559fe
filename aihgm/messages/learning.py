r"""Dirichlet learning of the likelihood ``A`` and the transitions ``B``.

With a Dirichlet prior :math:`p(A_m) = \mathrm{Dir}(a_m)` over each column, the free-energy-minimising posterior
after observing :math:`o_{1:T}` under beliefs :math:`q(s_t)` is (Friston et al. 2016, "Active inference and
learning", Neurosci. Biobehav. Rev. 68:862; Da Costa et al. 2020, eq. 21)

.. math::

    a_m \leftarrow a_m + \eta \sum_t o^m_t \otimes \bigotimes_{f \in \mathrm{dep}(m)} q(s^f_t), \qquad
    b_f \leftarrow b_f + \eta \sum_t q(s^f_{t+1}) \otimes \bigotimes_{g \in \mathrm{dep}(f)} q(s^g_t) \otimes u^f_t,

with learning rate :math:`\eta`; the point estimates used for inference are the posterior means
:math:`E[A] = a / \sum_o a`. Transitions with a negative (padding) action are skipped.
"""

from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
from jax import nn

from aihgm.messages._tensor import MINVAL, check_indices, letter

__all__ = ["dirichlet_mean", "update_A", "update_B"]


def dirichlet_mean(p: jax.Array) -> jax.Array:
    """Posterior mean of Dirichlet concentrations ``p`` normalised over axis 0."""
    p = jnp.clip(p, min=MINVAL)
    return p / p.sum(axis=0, keepdims=True)


def _outer_sum(vectors: Sequence[jax.Array]) -> jax.Array:
    """``sum_t v0[t] (x) v1[t] (x) ...`` for ``(T, n_i)`` arrays."""
    spec = ",".join("z" + letter(i) for i in range(len(vectors))) + "->" + "".join(letter(i) for i in range(len(vectors)))
    return jnp.einsum(spec, *vectors)


def _dirichlet_update(priors, counts, lr):
    """``(p + lr * counts(k, p), E[p + lr * counts(k, p)])`` for every prior ``p = priors[k]``; ``None`` where
    ``p`` is ``None`` (that tensor is not learned)."""
    post = [None if p is None else p + lr * counts(k, p) for k, p in enumerate(priors)]
    return post, [None if q is None else dirichlet_mean(q) for q in post]


def update_A(
    pA: Sequence[jax.Array | None],
    obs: Sequence[jax.Array],
    qs: Sequence[jax.Array],
    A_dependencies: Sequence[Sequence[int]],
    lr: float | jax.Array = 1.0,
) -> tuple[list, list]:
    """Dirichlet update of the likelihood. ``obs[m]``: ``(T,)`` indices or ``(T, num_obs[m])``; ``qs[f]``: ``(T, n_f)``.

    Returns ``(qA, E_qA)``; modalities whose ``pA[m]`` is ``None`` are left out (``None`` in both lists).
    """

    def counts(m, p):
        o = jnp.asarray(obs[m])
        if jnp.issubdtype(o.dtype, jnp.integer):
            check_indices(o, p.shape[0], f"observation of modality {m}")
            o = nn.one_hot(o, p.shape[0])
        if o.ndim == 1:
            o = o[None]
        q_deps = [qs[f] if qs[f].ndim == 2 else qs[f][None] for f in A_dependencies[m]]
        return _outer_sum([o] + q_deps)

    return _dirichlet_update(pA, counts, lr)


def update_B(
    pB: Sequence[jax.Array | None],
    qs: Sequence[jax.Array],
    actions: jax.Array,
    B_dependencies: Sequence[Sequence[int]],
    lr: float | jax.Array = 1.0,
) -> tuple[list, list]:
    """Dirichlet update of the transitions from a belief sequence ``qs[f]`` (``(T, n_f)``) and ``actions``
    (``(T-1, num_factors)`` integers). Returns ``(qB, E_qB)``.

    The joint :math:`q(s_{t+1}, s_t)` is taken as the product of the marginals (the mean-field posterior).
    """
    actions = jnp.asarray(actions).astype(jnp.int32)
    if actions.ndim == 1:
        actions = actions[:, None]
    T = qs[0].shape[0]
    if actions.shape[0] != T - 1:
        raise ValueError(f"actions has {actions.shape[0]} rows; a belief sequence of length {T} needs {T - 1}")
    valid = jnp.all(actions >= 0, axis=-1).astype(qs[0].dtype)

    def counts(f, p):
        u = nn.one_hot(actions[:, f], p.shape[-1]) * valid[:, None]
        return _outer_sum([qs[f][1:]] + [qs[d][:-1] for d in B_dependencies[f]] + [u])

    return _dirichlet_update(pB, counts, lr)
