r"""Expected free energy of policies for categorical levels, and the posterior over policies.

For a policy :math:`\pi = (u_1, \dots, u_H)` the expected free energy is (Da Costa et al. 2020, "Active inference
on discrete state-spaces: a synthesis", J. Math. Psych. 99:102447, eqs. 8 and D.17)

.. math::

    G(\pi) = \sum_{\tau=1}^{H} \underbrace{\mathrm{KL}[q(o_\tau \mid \pi) \,\|\, \tilde p(o_\tau)]}_{\text{risk}}
        + \underbrace{E_{q(s_\tau \mid \pi)} H[p(o_\tau \mid s_\tau)]}_{\text{ambiguity}}
        - \underbrace{E\,\mathrm{KL}[q(A \mid o, s) \,\|\, q(A)]}_{\text{novelty (optional)}},

with :math:`\ln \tilde p(o^m) = C_m(o^m)` (log preferences, up to a constant). Writing
:math:`\mathrm{risk} = -H[q(o)] - q(o) \cdot C` splits :math:`-G` into the expected utility :math:`q(o) \cdot C`
and the state information gain :math:`H[q(o)] - E_q H[A]` -- the two terms pymdp reports. The policy posterior is

.. math:: q(\pi) = \sigma(\ln E - \gamma G),

with habits :math:`E` and precision :math:`\gamma` (Parr & Friston 2019; Heins et al. 2022). Predicted beliefs use
the mean-field roll-out :func:`aihgm.messages.categorical.predict_states`. ``neg_efe`` (:math:`-G`) is what pymdp
returns; its value depends on the constant chosen for ``C``, ``q_pi`` does not.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import nn
from jax.scipy.special import digamma

from aihgm.messages._tensor import MINVAL, contract, entropy, log_stable, xlogx
from aihgm.messages.categorical import predict_states

__all__ = [
    "construct_policies",
    "expected_observations",
    "EFETerms",
    "efe_terms",
    "first_step_predictions",
    "neg_efe_policy",
    "neg_efe_policies",
    "policy_posterior",
    "infer_policies",
    "dirichlet_info_weights",
]


def construct_policies(
    num_controls: Sequence[int], policy_len: int = 1, control_fac_idx: Sequence[int] | None = None
) -> np.ndarray:
    """All policies: every combination of actions over ``policy_len`` steps, ``(num_policies, policy_len, num_factors)``.

    The order is that of ``itertools.product`` over ``[step 0 factors..., step 1 factors..., ...]`` (the first factor
    of the first step varies slowest), as in pymdp. An uncontrolled factor has ``num_controls[f] == 1`` and so
    always action 0; ``control_fac_idx`` is accepted for pymdp compatibility and, as there, does not restrict the
    enumeration.
    """
    nf = len(num_controls)
    ranges = [range(int(num_controls[f])) for f in range(nf)]
    flat = itertools.product(*(ranges * policy_len))
    pols = [np.asarray(p, dtype=np.int32).reshape(policy_len, nf) for p in flat]
    return np.stack(pols, axis=0)


def expected_observations(
    qs: Sequence[jax.Array], A: Sequence[jax.Array], A_dependencies: Sequence[Sequence[int]]
) -> list[jax.Array]:
    r"""Predicted observations :math:`q(o^m) = \sum_s A_m(o^m \mid s^{\mathrm{dep}(m)}) \prod_f q(s^f)`."""
    return [contract(A_m, [qs[f] for f in deps], keep=(0,)) for A_m, deps in zip(A, A_dependencies)]


def dirichlet_info_weights(p: jax.Array) -> jax.Array:
    r"""Weights :math:`W` of the expected information gain about Dirichlet parameters ``p`` (concentrations on axis 0).

    :math:`W_{ij} = \ln \alpha_{0j} - \ln \alpha_{ij} + \psi(\alpha_{ij} + 1) - \psi(\alpha_{0j} + 1)` with
    :math:`\alpha_0 = \sum_i \alpha_i` (Da Costa et al. 2020, eq. D.15, in the digamma-recurrence form that avoids
    cancellation). The novelty of a predicted ``(q(o), q(s))`` pair is :math:`q(o) \cdot W q(s)` (eq. D.17).
    Entries with zero concentration are masked out.
    """
    a = jnp.clip(p, min=MINVAL)
    a0 = jnp.clip(a.sum(axis=0, keepdims=True), min=MINVAL)
    w = jnp.log(a0) - jnp.log(a) + digamma(a + 1.0) - digamma(a0 + 1.0)
    return w * (p > 0.0)


class EFETerms(NamedTuple):
    """Terms of the expected free energy of one policy (summed over its horizon); ``G = risk + ambiguity - novelty``."""

    risk: jax.Array
    ambiguity: jax.Array
    utility: jax.Array  #: :math:`\sum q(o) \cdot C`
    info_gain: jax.Array  #: :math:`H[q(o)] - E_q H[A]` (state information gain, salience)
    novelty: jax.Array  #: parameter information gain (0 unless pA / pB given)


def efe_terms(
    qs: Sequence[jax.Array],
    A: Sequence[jax.Array],
    B: Sequence[jax.Array],
    C: Sequence[jax.Array],
    policy: jax.Array,
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
    pA: Sequence[jax.Array] | None = None,
    pB: Sequence[jax.Array] | None = None,
    first_step: Sequence[jax.Array] | None = None,
) -> EFETerms:
    """Risk, ambiguity, utility, information gain and novelty of one ``policy`` (``(policy_len, num_factors)``).

    ``first_step`` (optional) holds :func:`first_step_predictions` of ``qs``: the predicted state of every factor
    under every one of its actions, shared by all policies (this saves work when scoring many policies).
    """
    risk = amb = util = ig = nov = 0.0
    H_A = [-xlogx(A_m).sum(axis=0) for A_m in A]
    W_A = None if pA is None else [dirichlet_info_weights(p) for p in pA]
    q = list(qs)
    for t in range(policy.shape[0]):
        if t == 0 and first_step is not None:
            q_next = [jnp.take(p, policy[0, f], axis=-1) for f, p in enumerate(first_step)]
        else:
            q_next = predict_states(q, B, policy[t], B_dependencies)
        qo = expected_observations(q_next, A, A_dependencies)
        for m, deps in enumerate(A_dependencies):
            C_m = C[m][t] if C[m].ndim > 1 else C[m]
            h_qo = entropy(qo[m])
            a_m = contract(H_A[m], [q_next[f] for f in deps])
            u_m = (qo[m] * C_m).sum()
            util = util + u_m
            amb = amb + a_m
            ig = ig + h_qo - a_m
            risk = risk - h_qo - u_m
            if W_A is not None:
                nov = nov + qo[m] @ contract(W_A[m], [q_next[f] for f in deps], keep=(0,))
        if pB is not None:
            for f, deps in enumerate(B_dependencies):
                w = dirichlet_info_weights(jnp.take(pB[f], policy[t, f], axis=-1))
                nov = nov + q_next[f] @ contract(w, [q[d] for d in deps], keep=(0,))
        q = q_next
    z = jnp.zeros(())
    return EFETerms(z + risk, z + amb, z + util, z + ig, z + nov)


def first_step_predictions(
    qs: Sequence[jax.Array], B: Sequence[jax.Array], B_dependencies: Sequence[Sequence[int]]
) -> list[jax.Array]:
    r"""For every factor and each of its actions, :math:`q(s'^f \mid u^f)`: ``(num_states[f], num_controls[f])``."""
    out = []
    for B_f, deps in zip(B, B_dependencies):
        out.append(contract(B_f, [qs[d] for d in deps], keep=(0, B_f.ndim - 1)))
    return out


def neg_efe_policy(
    qs: Sequence[jax.Array],
    A: Sequence[jax.Array],
    B: Sequence[jax.Array],
    C: Sequence[jax.Array],
    policy: jax.Array,
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
    pA: Sequence[jax.Array] | None = None,
    pB: Sequence[jax.Array] | None = None,
    use_utility: bool = True,
    use_states_info_gain: bool = True,
    use_param_info_gain: bool = False,
    first_step: Sequence[jax.Array] | None = None,
) -> jax.Array:
    r""":math:`-G(\pi)` for one policy: utility + state information gain (+ novelty), each term switchable."""
    terms = efe_terms(
        qs, A, B, C, policy, A_dependencies, B_dependencies,
        pA if use_param_info_gain else None, pB if use_param_info_gain else None, first_step,
    )
    out = jnp.zeros(())
    if use_utility:
        out = out + terms.utility
    if use_states_info_gain:
        out = out + terms.info_gain
    if use_param_info_gain:
        out = out + terms.novelty
    return out


def neg_efe_policies(qs, A, B, C, policies, A_dependencies, B_dependencies, pA=None, pB=None, **flags) -> jax.Array:
    """:func:`neg_efe_policy` for every row of ``policies`` (``(num_policies, policy_len, num_factors)``)."""
    first = first_step_predictions(qs, B, B_dependencies)
    fn = lambda pol: neg_efe_policy(qs, A, B, C, pol, A_dependencies, B_dependencies, pA, pB, first_step=first, **flags)  # noqa: E731
    return jax.vmap(fn)(jnp.asarray(policies))


def policy_posterior(neg_efe: jax.Array, gamma: float | jax.Array = 1.0, E: jax.Array | None = None) -> jax.Array:
    r""":math:`q(\pi) = \sigma(\gamma \cdot (-G) + \ln E)`; ``E`` defaults to uniform habits."""
    logits = gamma * neg_efe
    if E is not None:
        logits = logits + log_stable(E)
    return nn.softmax(logits, axis=-1)


def infer_policies(
    qs: Sequence[jax.Array],
    A: Sequence[jax.Array],
    B: Sequence[jax.Array],
    C: Sequence[jax.Array],
    policies: jax.Array,
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
    E: jax.Array | None = None,
    gamma: float | jax.Array = 1.0,
    pA: Sequence[jax.Array] | None = None,
    pB: Sequence[jax.Array] | None = None,
    use_utility: bool = True,
    use_states_info_gain: bool = True,
    use_param_info_gain: bool = False,
) -> tuple[jax.Array, jax.Array]:
    """Score all ``policies`` and return ``(q_pi, neg_efe)``, both ``(num_policies,)``."""
    if use_param_info_gain and pA is None and pB is None:
        raise ValueError("use_param_info_gain=True needs pA or pB (Dirichlet parameters)")
    neg_efe = neg_efe_policies(
        qs, A, B, C, policies, A_dependencies, B_dependencies, pA, pB,
        use_utility=use_utility, use_states_info_gain=use_states_info_gain, use_param_info_gain=use_param_info_gain,
    )
    return policy_posterior(neg_efe, gamma, E), neg_efe
