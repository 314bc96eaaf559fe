r"""Variational free energy and prediction errors: the "neuronal read-outs" each level reports.

Categorical factors (one time step, mean-field :math:`q(s) = \prod_f q(s^f)`):

.. math::

    F = \underbrace{\sum_f \mathrm{KL}[q(s^f) \,\|\, p(s^f)]}_{\text{complexity}}
        - \underbrace{\sum_m E_q[\ln A_m(o^m \mid s^{\mathrm{dep}(m)})]}_{\text{accuracy}}
      \;\ge\; -\ln p(o),

with equality at the exact posterior (Friston, Parr & de Vries 2017, "The graphical brain", Netw. Neurosci.
1:381). For a window (:func:`sequence_free_energy`) the complexity of :math:`s_{t>1}` is measured against the
expected transition :math:`E_q[\ln B]`. The per-modality prediction error is :math:`o^m - q(o^m)` and its surprisal
:math:`-E_q[\ln A_m(o^m \mid s)]`.

Gaussian factors under the Laplace assumption (Friston et al. 2007, "Variational free energy and the Laplace
approximation", NeuroImage 34:220; Bogacz 2017, "A tutorial on the free-energy framework"):

.. math::

    F(\mu) = \tfrac12 \sum_m \varepsilon_m^\top \Pi_m \varepsilon_m - \tfrac12 \sum_m \ln|\Pi_m| + \mathrm{const},
    \quad \varepsilon_m = y_m - g_m(\mu) \text{ (sensory)}, \;\; \varepsilon_x = \mu - \eta \text{ (prior)},

so each precision-weighted prediction error :math:`\Pi_m \varepsilon_m` is a named, lesionable quantity.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

import jax
import jax.numpy as jnp

from aihgm.messages._tensor import contract, entropy, log_stable
from aihgm.messages.categorical import _as_distribution, log_likelihoods
from aihgm.messages.efe import expected_observations

__all__ = [
    "CategoricalFreeEnergy",
    "categorical_free_energy",
    "sequence_free_energy",
    "categorical_prediction_errors",
    "gaussian_free_energy",
    "GaussianPredictionErrors",
    "gaussian_prediction_errors",
]


class CategoricalFreeEnergy(NamedTuple):
    free_energy: jax.Array  #: complexity - accuracy
    complexity: jax.Array  #: sum_f KL[q(s^f) || p(s^f)]
    accuracy: jax.Array  #: sum_m E_q ln A_m(o^m | s)
    accuracy_per_modality: jax.Array  #: ``(num_modalities,)``


def categorical_free_energy(
    qs: Sequence[jax.Array],
    prior: Sequence[jax.Array],
    A: Sequence[jax.Array],
    obs: Sequence[jax.Array],
    A_dependencies: Sequence[Sequence[int]],
) -> CategoricalFreeEnergy:
    """Free energy of a one-step factorised posterior ``qs`` given ``prior``, ``A`` and observations ``obs``."""
    complexity = sum(-entropy(q) - (q * log_stable(p)).sum() for q, p in zip(qs, prior))
    acc_m = jnp.stack([
        contract(ll, [qs[f] for f in deps]) for ll, deps in zip(log_likelihoods(A, obs), A_dependencies)
    ])
    acc = acc_m.sum()
    return CategoricalFreeEnergy(complexity - acc, complexity, acc, acc_m)


def sequence_free_energy(
    qs: Sequence[jax.Array],
    D: Sequence[jax.Array],
    A: Sequence[jax.Array],
    B_seq: Sequence[jax.Array] | None,
    obs: Sequence[jax.Array],
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
) -> jax.Array:
    r"""Per-step free energy ``(T,)`` of a mean-field window posterior ``qs[f]`` (``(T, n_f)``).

    :math:`F_t = -H[q(s_t)] - [t=1]\, q(s_1) \cdot \ln D - [t>1]\, E_q[\ln B(s_t \mid s_{t-1})] - E_q[\ln A(o_t \mid s_t)]`;
    the window's free energy is the sum. ``B_seq`` as in :func:`aihgm.messages.categorical.vmp`.
    """
    T = qs[0].shape[0]
    neg_h = sum(jax.vmap(lambda q: -entropy(q))(q_f) for q_f in qs)
    acc = 0.0
    for ll, deps in zip(log_likelihoods(A, obs), A_dependencies):
        acc = acc + jax.vmap(lambda l, *q: contract(l, list(q)))(ll, *[qs[f] for f in deps])
    trans = jnp.zeros((T,))
    trans = trans.at[0].set(sum(-(q[0] * log_stable(d)).sum() for q, d in zip(qs, D)))
    if B_seq is not None and T > 1:
        ce = 0.0
        for f, deps in enumerate(B_dependencies):
            lnB = log_stable(B_seq[f])
            ce = ce - jax.vmap(lambda b, qn, *qp: contract(b, [qn, *qp]))(lnB, qs[f][1:], *[qs[d][:-1] for d in deps])
        trans = trans.at[1:].set(ce)
    return neg_h + trans - acc


def categorical_prediction_errors(
    qs: Sequence[jax.Array], A: Sequence[jax.Array], obs: Sequence[jax.Array], A_dependencies: Sequence[Sequence[int]]
) -> tuple[list[jax.Array], jax.Array]:
    r"""Per modality: the prediction error :math:`o^m - q(o^m)` and the surprisal :math:`-E_q[\ln A_m(o^m \mid s)]`."""
    qo = expected_observations(qs, A, A_dependencies)
    errs = [_as_distribution(o, A_m.shape[0]) - p for o, A_m, p in zip(obs, A, qo)]
    surprise = jnp.stack([-contract(ll, [qs[f] for f in deps]) for ll, deps in zip(log_likelihoods(A, obs), A_dependencies)])
    return errs, surprise


class GaussianPredictionErrors(NamedTuple):
    errors: list  #: :math:`\varepsilon_m`, one per modality (prior last when given)
    weighted: list  #: :math:`\Pi_m \varepsilon_m`
    energies: jax.Array  #: :math:`\tfrac12 \varepsilon_m^\top \Pi_m \varepsilon_m - \tfrac12 \ln|\Pi_m|` per modality


def gaussian_prediction_errors(
    mu: jax.Array,
    observations: Sequence[jax.Array],
    predictions: Sequence[Callable[[jax.Array], jax.Array]],
    precisions: Sequence[jax.Array],
    prior_mean: jax.Array | None = None,
    prior_precision: jax.Array | None = None,
) -> GaussianPredictionErrors:
    """Sensory prediction errors ``y_m - g_m(mu)`` (and the prior error ``mu - eta``), raw and precision-weighted."""
    errs, weighted, energies = [], [], []
    pairs = [(y - g(mu), P) for y, g, P in zip(observations, predictions, precisions)]
    if prior_mean is not None:
        pairs.append((mu - prior_mean, prior_precision))
    for e, P in pairs:
        P = jnp.atleast_2d(P) if jnp.ndim(P) == 2 else jnp.diag(jnp.broadcast_to(P, e.shape))
        we = P @ e
        errs.append(e)
        weighted.append(we)
        energies.append(0.5 * e @ we - 0.5 * jnp.linalg.slogdet(P)[1])
    return GaussianPredictionErrors(errs, weighted, jnp.stack(energies))


def gaussian_free_energy(mu, observations, predictions, precisions, prior_mean, prior_precision) -> jax.Array:
    r"""Laplace free energy :math:`F(\mu)` (without the constant and the posterior-entropy term)."""
    return gaussian_prediction_errors(mu, observations, predictions, precisions, prior_mean, prior_precision).energies.sum()
