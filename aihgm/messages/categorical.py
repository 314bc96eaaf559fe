r"""Belief updates for categorical (discrete) state factors.

The generative model of one level with factors :math:`s = (s^1, \dots, s^F)` and modalities
:math:`o = (o^1, \dots, o^M)` is (pymdp layouts, see :mod:`aihgm.messages._tensor`)

.. math::

    p(o_{1:T}, s_{1:T} \mid u) = \prod_f D_f(s^f_1)
        \prod_{t>1} \prod_f B_f(s^f_t \mid s^{\mathrm{dep}(f)}_{t-1}, u^f_{t-1})
        \prod_t \prod_m A_m(o^m_t \mid s^{\mathrm{dep}(m)}_t),

where the dependency lists ``A_dependencies[m]`` and ``B_dependencies[f]`` say which factors each likelihood and each
transition reads. Three inversions are provided, all pure JAX functions on unbatched arrays (``vmap`` for batches):

- :func:`fpi` -- fixed-point iteration of the mean-field posterior at one time step (pymdp's default; Parr &
  Friston 2019, Heins et al. 2022);
- :func:`vmp` -- variational message passing over a window of time steps (Winn & Bishop 2005; Parr, Markovic,
  Kiebel & Friston 2019, "Neuronal message passing using mean-field, Bethe, and marginal approximations");
- :func:`exact_posterior` / :func:`hmm_filter` -- exact Bayes on the joint state space (the HMM forward pass),
  with the log marginal likelihood :math:`\ln p(o_{1:T} \mid u)`.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import jax
import jax.numpy as jnp
from jax import lax, nn

from aihgm.messages._tensor import check_indices, contract, letter, log_stable

__all__ = [
    "log_likelihoods",
    "fpi",
    "vmp",
    "exact_posterior",
    "joint_log_likelihood",
    "joint_transition",
    "hmm_filter",
    "HMMFiltered",
    "predict_states",
    "condition_on_actions",
    "marginals_of_joint",
]


def _as_distribution(o, num_obs: int, what: str = "observation") -> jax.Array:
    o = jnp.asarray(o)
    if jnp.issubdtype(o.dtype, jnp.integer):
        check_indices(o, num_obs, what)
        return nn.one_hot(o, num_obs)
    return o


def log_likelihoods(A: Sequence[jax.Array], obs: Sequence[jax.Array]) -> list[jax.Array]:
    r"""Per-modality log likelihood :math:`\ln p(o^m \mid s^{\mathrm{dep}(m)}) = \sum_o o^m_o \ln A_m[o, \dots]`.

    ``obs[m]`` is an integer index or a distribution over ``num_obs[m]`` values (one-hot for a sample); a leading
    time axis is allowed (then the result has it too). Returns one array per modality with the state axes of
    ``A[m]``.
    """
    out = []
    for m, (A_m, o_m) in enumerate(zip(A, obs)):
        o_m = jnp.asarray(o_m)
        if jnp.issubdtype(o_m.dtype, jnp.integer):  # a sample: read one slice of A (no contraction)
            check_indices(o_m, A_m.shape[0], f"observation of modality {m}")
            out.append(log_stable(jnp.take(A_m, o_m, axis=0)))
        else:
            out.append(jnp.tensordot(o_m, log_stable(A_m), axes=([-1], [0])))
    return out


def _factor_messages(
    qs: Sequence[jax.Array], lls: Sequence[jax.Array], A_dependencies: Sequence[Sequence[int]], time_axis: bool
) -> list[jax.Array | float]:
    r"""Expected log likelihood for each factor: :math:`\sum_m E_{q(s^{\mathrm{dep}(m)\setminus f})}[\ln A_m]`."""
    msgs: list[jax.Array | float] = [0.0 for _ in qs]
    t = "z" if time_axis else ""
    for ll_m, deps in zip(lls, A_dependencies):
        sub = "".join(letter(i) for i in range(len(deps)))
        for j, f in enumerate(deps):
            others = [k for k in range(len(deps)) if k != j]
            if not others:
                msgs[f] = msgs[f] + ll_m
                continue
            spec = ",".join([t + sub] + [t + letter(k) for k in others]) + "->" + t + letter(j)
            msgs[f] = msgs[f] + jnp.einsum(spec, ll_m, *[qs[deps[k]] for k in others])
    return msgs


def fpi(
    A: Sequence[jax.Array],
    obs: Sequence[jax.Array],
    prior: Sequence[jax.Array],
    A_dependencies: Sequence[Sequence[int]],
    num_iter: int = 16,
    unroll: int | bool = 1,
) -> list[jax.Array]:
    r"""Fixed-point iteration for the mean-field posterior :math:`q(s) = \prod_f q(s^f)` at one time step.

    Minimises :math:`F = \sum_f \mathrm{KL}[q(s^f) \| p(s^f)] - E_q[\ln p(o \mid s)]` by iterating, for all factors
    at once (a Jacobi sweep, from uniform beliefs),

    .. math::

        \ln q(s^f) \leftarrow \ln p(s^f) + \sum_{m:\, f \in \mathrm{dep}(m)}
            E_{\prod_{g \in \mathrm{dep}(m) \setminus f} q(s^g)}\big[\ln A_m(o^m \mid s^{\mathrm{dep}(m)})\big] + \mathrm{const},

    ``num_iter`` times. With one factor the update is exact and done in one pass. This is the scheme of SPM's
    ``spm_MDP_VB`` and pymdp's ``run_factorized_fpi`` (Heins et al. 2022, JOSS 7(73):4098).

    Args:
        A: likelihood tensors, ``A[m]`` of shape ``(num_obs[m], *num_states[A_dependencies[m]])``.
        obs: per modality an integer index or a distribution over observations.
        prior: empirical prior ``p(s^f)`` per factor.
        A_dependencies: factors read by each modality.
        num_iter: number of sweeps.
        unroll: ``lax.scan`` unrolling of the sweeps (1: a loop; unrolling only pays off for large batches).

    Returns:
        posterior marginals ``q(s^f)``, one vector per factor.
    """
    lls = log_likelihoods(A, obs)
    log_prior = [log_stable(p) for p in prior]
    if len(prior) == 1:
        return [nn.softmax(sum(lls) + log_prior[0])]

    # Modalities that read a single factor send a constant message: fold it into the prior once.
    fixed = list(log_prior)
    loopy_lls, loopy_deps = [], []
    for ll_m, deps in zip(lls, A_dependencies):
        if len(deps) == 1:
            fixed[deps[0]] = fixed[deps[0]] + ll_m
        else:
            loopy_lls.append(ll_m)
            loopy_deps.append(deps)

    def sweep(log_q, _):
        q = [nn.softmax(x) for x in log_q]
        msgs = _factor_messages(q, loopy_lls, loopy_deps, time_axis=False)
        return [lp + m for lp, m in zip(fixed, msgs)], None

    log_q0 = [jnp.zeros_like(lp) for lp in log_prior]
    log_q, _ = lax.scan(sweep, log_q0, None, length=num_iter, unroll=unroll)
    return [nn.softmax(x) for x in log_q]


def condition_on_actions(B: Sequence[jax.Array], actions: jax.Array) -> list[jax.Array]:
    """Select the transition for each past action: ``B[f][..., actions[t, f]]`` stacked over ``t``.

    ``actions`` has shape ``(T-1, num_factors)``; negative entries (padding) select a uniform transition.
    Returns ``B_seq[f]`` of shape ``(T-1, num_states[f], *num_states[B_dependencies[f]])``.
    """
    actions = jnp.asarray(actions).astype(jnp.int32)
    if actions.ndim == 1:
        actions = actions[:, None]
    if actions.shape[-1] != len(B):
        raise ValueError(f"actions has {actions.shape[-1]} columns but there are {len(B)} factors")
    out = []
    for f, B_f in enumerate(B):
        a = actions[:, f]
        sel = jnp.moveaxis(jnp.take(B_f, jnp.maximum(a, 0), axis=-1), -1, 0)
        uniform = jnp.full(sel.shape[1:], 1.0 / B_f.shape[0], dtype=B_f.dtype)
        invalid = (a < 0).reshape((-1,) + (1,) * (sel.ndim - 1))
        out.append(jnp.where(invalid, uniform, sel))
    return out


def vmp(
    A: Sequence[jax.Array],
    B_seq: Sequence[jax.Array] | None,
    obs: Sequence[jax.Array],
    prior: Sequence[jax.Array],
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
    num_iter: int = 16,
    tau: float = 1.0,
) -> list[jax.Array]:
    r"""Variational message passing for the mean-field posterior :math:`\prod_{t,f} q(s^f_t)` over a window.

    Each sweep updates every marginal with the messages from its Markov blanket (Winn & Bishop 2005, JMLR 6;
    Parr et al. 2019, Sci. Rep. 9:1889):

    .. math::

        \ln q(s^f_t) \leftarrow \underbrace{\sum_{m} E_q[\ln A_m(o^m_t \mid \cdot)]}_{\text{likelihood}}
          + \underbrace{E_{q(s^{\mathrm{dep}(f)}_{t-1})}[\ln B_f(s^f_t \mid \cdot)]}_{\text{past (or } \ln D_f \text{ at } t=1)}
          + \underbrace{\sum_{g:\, f \in \mathrm{dep}(g)} E_{q(s^g_{t+1}) q(s^{\mathrm{dep}(g) \setminus f}_t)}
              [\ln B_g(s^g_{t+1} \mid \cdot)]}_{\text{future}},

    applied as the mirror-descent step :math:`\ln q \leftarrow \ln q + \tau(\text{target} - \ln q)` (``tau = 1`` is
    plain VMP, as in pymdp's ``run_vmp``), for all marginals at once, ``num_iter`` times from uniform beliefs.

    Args:
        A: likelihood tensors.
        B_seq: action-conditioned transitions, ``B_seq[f]`` of shape ``(T-1, num_states[f], *deps)`` (see
            :func:`condition_on_actions`); ``None`` or length 0 when ``T == 1``.
        obs: per modality a ``(T,)`` index array or ``(T, num_obs[m])`` distributions.
        prior: ``D[f]``, the prior over the first state of the window.
        A_dependencies, B_dependencies: dependency lists.
        num_iter: number of sweeps; tau: step size.

    Returns:
        ``qs[f]`` of shape ``(T, num_states[f])``.
    """
    lls = log_likelihoods(A, obs)
    T = lls[0].shape[0]
    nf = len(prior)
    ln_D = [log_stable(p) for p in prior]
    ln_B = None if (B_seq is None or T == 1) else [log_stable(b) for b in B_seq]
    parents = [[g for g in range(nf) if f in B_dependencies[g]] for f in range(nf)]

    def transition_messages(q):
        fwd, bwd = [], []
        for f in range(nf):
            if ln_B is None:
                fwd.append(jnp.broadcast_to(ln_D[f], (T,) + ln_D[f].shape))
                bwd.append(0.0)
                continue
            deps = B_dependencies[f]
            sub = "zy" + "".join(letter(i) for i in range(len(deps)))
            spec = ",".join([sub] + ["z" + letter(i) for i in range(len(deps))]) + "->zy"
            past = jnp.einsum(spec, ln_B[f], *[q[d][:-1] for d in deps])
            fwd.append(jnp.concatenate([ln_D[f][None], past], axis=0))
            total = 0.0
            for g in parents[f]:
                deps_g = B_dependencies[g]
                j = list(deps_g).index(f)
                others = [k for k in range(len(deps_g)) if k != j]
                sub = "zy" + "".join(letter(i) for i in range(len(deps_g)))
                ins = [sub, "zy"] + ["z" + letter(k) for k in others]
                spec = ",".join(ins) + "->z" + letter(j)
                total = total + jnp.einsum(spec, ln_B[g], q[g][1:], *[q[deps_g[k]][:-1] for k in others])
            bwd.append(jnp.pad(total, ((0, 1), (0, 0))))
        return fwd, bwd

    def sweep(q, _):
        ln_q = [log_stable(x) for x in q]
        acc = _factor_messages(q, lls, A_dependencies, time_axis=True)
        fwd, bwd = transition_messages(q)
        new = []
        for f in range(nf):
            target = acc[f] + fwd[f] + bwd[f]
            x = ln_q[f] + tau * (target - ln_q[f])
            new.append(nn.softmax(x - x.mean(-1, keepdims=True), axis=-1))
        return new, None

    q0 = [jnp.full((T,) + p.shape, 1.0 / p.shape[0], dtype=p.dtype) for p in prior]
    q, _ = lax.scan(sweep, q0, None, length=num_iter)
    return q


def joint_log_likelihood(
    A: Sequence[jax.Array], obs: Sequence[jax.Array], A_dependencies: Sequence[Sequence[int]], num_states: Sequence[int]
) -> jax.Array:
    r""":math:`\ln p(o \mid s) = \sum_m \ln A_m(o^m \mid s^{\mathrm{dep}(m)})` on the joint grid ``num_states``."""
    total = jnp.zeros(tuple(num_states))
    nf = len(num_states)
    for ll_m, deps in zip(log_likelihoods(A, obs), A_dependencies):
        ins = "".join(letter(f) for f in deps)
        out = "".join(letter(f) for f in sorted(set(deps)))
        x = jnp.einsum(ins + "->" + out, ll_m) if ins != out else ll_m
        shape = [num_states[f] if f in deps else 1 for f in range(nf)]
        total = total + x.reshape(shape)
    return total


def marginals_of_joint(joint: jax.Array, num_factors: int) -> list[jax.Array]:
    """Marginal of each factor from a joint over the grid (optionally with leading batch/time axes)."""
    lead = joint.ndim - num_factors
    return [joint.sum(axis=tuple(lead + g for g in range(num_factors) if g != f)) for f in range(num_factors)]


def _joint_log_prior(prior: Sequence[jax.Array]) -> jax.Array:
    nf = len(prior)
    total = 0.0
    for f, p in enumerate(prior):
        shape = [1] * nf
        shape[f] = p.shape[0]
        total = total + log_stable(p).reshape(shape)
    return total


def exact_posterior(
    A: Sequence[jax.Array],
    obs: Sequence[jax.Array],
    prior: Sequence[jax.Array] | jax.Array,
    A_dependencies: Sequence[Sequence[int]],
    num_states: Sequence[int] | None = None,
) -> tuple[list[jax.Array], jax.Array, jax.Array]:
    r"""Exact Bayes at one time step on the joint state space.

    :math:`p(s \mid o) = p(o \mid s) p(s) / p(o)` with the prior either a list of factor marginals (taken as their
    product) or a joint array over the grid. Returns ``(marginals, joint_posterior, log_evidence)`` where
    ``log_evidence`` is :math:`\ln p(o) = \ln \sum_s p(o \mid s) p(s)`. With one factor this equals :func:`fpi`.
    """
    if isinstance(prior, (list, tuple)):
        num_states = [p.shape[0] for p in prior]
        log_prior = _joint_log_prior(prior)
    else:
        num_states = list(prior.shape) if num_states is None else list(num_states)
        log_prior = log_stable(prior)
    log_joint = joint_log_likelihood(A, obs, A_dependencies, num_states) + log_prior
    log_z = jax.scipy.special.logsumexp(log_joint)
    post = jnp.exp(log_joint - log_z)
    return marginals_of_joint(post, len(num_states)), post, log_z


def joint_transition(
    belief: jax.Array, B: Sequence[jax.Array], action: jax.Array, B_dependencies: Sequence[Sequence[int]]
) -> jax.Array:
    r"""Push a joint belief through :math:`\prod_f B_f(s'^f \mid s^{\mathrm{dep}(f)}, u^f)`.

    ``belief`` is a joint over the grid; ``action`` has one entry per factor. Returns the predicted joint.
    """
    nf = belief.ndim
    cur = "".join(letter(f) for f in range(nf))
    nxt = "".join(letter(nf + f) for f in range(nf))
    ins = [cur]
    ops = [belief]
    for f, B_f in enumerate(B):
        ins.append(letter(nf + f) + "".join(letter(d) for d in B_dependencies[f]))
        ops.append(jnp.take(B_f, action[f], axis=-1))
    return jnp.einsum(",".join(ins) + "->" + nxt, *ops)


class HMMFiltered(NamedTuple):
    """Result of :func:`hmm_filter`."""

    marginal_loglik: jax.Array  #: :math:`\ln p(o_{1:T} \mid u_{1:T-1})`
    filtered_joint: jax.Array  #: ``(T, *num_states)``, :math:`p(s_t \mid o_{1:t})`
    filtered_marginals: list  #: per factor ``(T, num_states[f])``
    log_evidence: jax.Array  #: ``(T,)``, :math:`\ln p(o_t \mid o_{1:t-1})`


def hmm_filter(
    A: Sequence[jax.Array],
    B: Sequence[jax.Array],
    D: Sequence[jax.Array],
    obs: Sequence[jax.Array],
    actions: jax.Array | None,
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]],
) -> HMMFiltered:
    r"""Exact forward filtering (the HMM forward pass) on the joint state space of a factorised model.

    .. math::

        \alpha_1(s) \propto p(o_1 \mid s) \prod_f D_f(s^f), \qquad
        \alpha_t(s') \propto p(o_t \mid s') \sum_s \prod_f B_f(s'^f \mid s^{\mathrm{dep}(f)}, u^f_{t-1}) \alpha_{t-1}(s),

    with :math:`\ln p(o_{1:T}) = \sum_t \ln c_t`, :math:`c_t` the normaliser at step ``t`` (Rabiner 1989). The joint
    is exact -- no mean-field assumption -- so its cost grows with :math:`\prod_f` ``num_states[f]``.

    Args:
        obs: per modality ``(T,)`` indices or ``(T, num_obs[m])`` distributions.
        actions: ``(T-1, num_factors)`` integer actions (``None`` when every ``B[f]`` has one control).
    """
    num_states = [d.shape[0] for d in D]
    for m, (A_m, o_m) in enumerate(zip(A, obs)):
        check_indices(o_m, A_m.shape[0], f"observation of modality {m}")
    lls = jax.vmap(lambda *o: joint_log_likelihood(A, list(o), A_dependencies, num_states))(*obs)
    T = lls.shape[0]
    if actions is None:
        if any(b.shape[-1] != 1 for b in B) and T > 1:
            raise ValueError("hmm_filter needs actions when a transition has more than one control")
        actions = jnp.zeros((max(T - 1, 0), len(B)), dtype=jnp.int32)
    actions = jnp.asarray(actions).astype(jnp.int32).reshape(max(T - 1, 0), len(B))
    log_prior0 = _joint_log_prior(D)

    def normalise(log_pred_plus_ll):
        log_c = jax.scipy.special.logsumexp(log_pred_plus_ll)
        return jnp.exp(log_pred_plus_ll - log_c), log_c

    alpha0, log_c0 = normalise(log_prior0 + lls[0])

    def step(alpha, xs):
        ll_t, u = xs
        pred = joint_transition(alpha, B, u, B_dependencies)
        alpha_t, log_c = normalise(log_stable(pred) + ll_t)
        return alpha_t, (alpha_t, log_c)

    _, (alphas, log_cs) = lax.scan(step, alpha0, (lls[1:], actions))
    alphas = jnp.concatenate([alpha0[None], alphas], axis=0)
    log_cs = jnp.concatenate([log_c0[None], log_cs], axis=0)
    return HMMFiltered(log_cs.sum(), alphas, marginals_of_joint(alphas, len(D)), log_cs)


def predict_states(
    qs: Sequence[jax.Array], B: Sequence[jax.Array], action: jax.Array, B_dependencies: Sequence[Sequence[int]]
) -> list[jax.Array]:
    r"""Mean-field prediction :math:`q(s'^f) = \sum B_f(s'^f \mid s^{\mathrm{dep}(f)}, u^f) \prod_{g} q(s^g)`.

    Exact when every factor depends on itself only; with cross-factor dependencies it is the usual factorised
    approximation (SPM, pymdp ``compute_expected_state``).
    """
    out = []
    for f, (B_f, deps) in enumerate(zip(B, B_dependencies)):
        b = jnp.take(B_f, action[f], axis=-1)
        out.append(contract(b, [qs[d] for d in deps], keep=(0,)))
    return out
