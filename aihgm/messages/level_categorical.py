r"""Inverting one categorical level at one tick: empirical prior, posterior, read-outs, action.

For a level with factors :math:`s = (s^1..s^F)` (pymdp layouts, see :mod:`aihgm.model.level`):

- **empirical prior** -- at k = 0 the initial prior :math:`D_f` (contracted with the descending context if it
  depends on it); afterwards the mean-field prediction
  :math:`p(s^f_k) = \sum B_f(s^f_k \mid s^{\mathrm{dep}(f)}_{k-1}, u_{k-1}, c_k)\, \prod q(\cdot)`, where the
  level's own past actions enter one-hot and a categorical context as its probability vector (the Bayesian model
  average of the descending message; Friston et al. 2017, "Deep temporal models and active inference");
- **posterior** -- :func:`aihgm.messages.categorical.fpi` (default), a one-step ``vmp`` or exact Bayes on the
  joint grid, from the level's own modalities (A tensors) and the ascending evidence: for a link with a
  prediction :math:`p(o \mid s)` the log-likelihood :math:`\ln p(o_k \mid s)` of the lower level's summary,
  times the link's gain;
- **read-outs** -- :math:`F = \mathrm{complexity} - \mathrm{accuracy}` with
  :math:`\mathrm{complexity} = \sum_f \mathrm{KL}[q(s^f) \| p(s^f)]`, :math:`\mathrm{accuracy} = \sum_m E_q \ln p(o^m \mid s)`
  (per modality), and per modality the prediction error :math:`o^m - E_{p(s)}[p(o^m \mid s)]` under the
  empirical prior (the message that drives the update);
- **action** -- expected free energy over policies (:func:`aihgm.messages.efe.infer_policies`, then
  :func:`aihgm.messages.action.sample_action`) or the declared policy prior :math:`\sum_s p(a \mid s, c) q(s)`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.messages import action as _action
from aihgm.messages import categorical as _cat
from aihgm.messages import efe as _efe
from aihgm.messages._level_common import FLOAT, LevelOptions, as_probs, conditional_mean, parent_inputs, precision_matrix
from aihgm.messages._tensor import contract, entropy, log_stable
from aihgm.model.conditionals import Table
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical


def _table_probs(cond: Table, env) -> jax.Array:
    """p(child) = sum over parents of probs * prod parent vectors."""
    probs = jnp.asarray(cond.probs, FLOAT)
    if not cond.parents:
        return probs
    return contract(probs, [env[p] for p in cond.parents], keep=(0,))


class CategoricalLevel:
    """Belief updates of a level whose state factors are all categorical (built once; methods are pure)."""

    kind = "categorical"

    def __init__(self, model, index: int, options: LevelOptions):
        lv = model.levels[index]
        self.level, self.name, self.options = lv, lv.name, options
        for f in lv.states:
            if not isinstance(f, Categorical):
                raise ModelSpecificationError(f"level '{lv.name}': a categorical level needs categorical factors only")
        self.specs = model.variables(lv.name)
        self.order = [f.name for f in lv.states]
        self.num_states = [f.n for f in lv.states]
        self.algo = options.inference or "fpi"
        if self.algo not in ("fpi", "vmp", "exact"):
            raise ValueError(f"level '{lv.name}': inference must be 'fpi', 'vmp' or 'exact', not {self.algo!r}")
        self.own = []
        for m, cond in lv.likelihoods.items():
            if not isinstance(cond, Table):
                raise ModelSpecificationError(f"level '{lv.name}', modality '{m}': a categorical level needs tables (A)")
            self.own.append(m)
        self.A = [jnp.asarray(lv.likelihoods[m].probs, FLOAT) for m in self.own]
        self.A_deps = [tuple(self.order.index(d) for d in lv.likelihoods[m].dependencies) for m in self.own]
        # every link with a prediction is evidence, its log-likelihood times its gain (data: 0 when cut)
        self.ascending = [k for k in model.ascending_into(lv.name) if k.prediction is not None]
        self._setup_planner()

    # -- prior ---------------------------------------------------------------------------------------------------
    def initial_belief(self):
        return {f: jnp.full((n,), 1.0 / n, FLOAT) for f, n in zip(self.order, self.num_states)}

    def prior(self, belief, env_prev, context, first):
        """Empirical prior of this tick: D at the first tick, the B-prediction afterwards."""
        lv = self.level

        def initial():
            return {f: _table_probs(lv.initial_states[f], context) for f in self.order}

        def predicted():
            env = dict(env_prev)
            env.update(belief)
            env.update(context)
            return {f: _table_probs(lv.transitions[f], env) for f in self.order}

        if isinstance(first, bool):
            return initial() if first else predicted()
        return jax.lax.cond(first, initial, predicted)

    # -- evidence ------------------------------------------------------------------------------------------------
    def _ascending_lls(self, asc_obs):
        """Per ascending link: (log-likelihood array over the prediction's parents, their factor indices)."""
        out = []
        for link in self.ascending:
            cond, o = link.prediction, asc_obs[link.modality]
            deps = tuple(self.order.index(p) for p in cond.parents)
            shape = tuple(self.num_states[d] for d in deps)
            if isinstance(cond, Table):
                ll = jnp.tensordot(as_probs(o, cond.probs.shape[0]) if np.ndim(o) == 0 else o,
                                   log_stable(jnp.asarray(cond.probs, FLOAT)), axes=([-1], [0]))
            else:
                grid = jnp.indices(shape).reshape(len(shape), -1).T

                def one(idx, cond=cond, o=o):
                    return cond.distribution({p: idx[j] for j, p in enumerate(cond.parents)}).log_prob(o)

                ll = jax.vmap(one)(grid).reshape(shape).astype(FLOAT)
            out.append((jnp.asarray(link.gain, FLOAT) * ll, deps))
        return out

    def posterior(self, prior, own_obs, asc_obs=None):
        """q(s) from the prior, own observations (indices or distributions) and ascending evidence."""
        prior_list = [prior[f] for f in self.order]
        obs = [own_obs[m] for m in self.own]
        A, deps = list(self.A), list(self.A_deps)
        asc = self._ascending_lls(asc_obs) if asc_obs is not None else []
        if self.algo == "exact":
            lls = _cat.log_likelihoods(A, obs) + [ll for ll, _ in asc]
            all_deps = deps + [d for _, d in asc]
            log_joint = sum(_expand(log_stable(p), (f,), len(self.order)) for f, p in enumerate(prior_list))
            for ll, d in zip(lls, all_deps):
                log_joint = log_joint + _expand(ll, d, len(self.order))
            joint = jax.nn.softmax(log_joint.reshape(-1)).reshape(log_joint.shape)
            qs = _cat.marginals_of_joint(joint, len(self.order))
        else:
            for ll, d in asc:  # ascending evidence as a one-outcome pseudo-likelihood exp(ll - max)
                A.append(jnp.exp(ll - jnp.max(ll))[None])
                obs.append(jnp.zeros((), jnp.int32))
                deps.append(d)
            if not A:
                qs = prior_list
            elif self.algo == "fpi":
                qs = _cat.fpi(A, obs, prior_list, deps, self.options.num_iter)
            else:
                o_w = [jnp.asarray(o)[None] for o in obs]
                bdeps = [(f,) for f in range(len(self.order))]
                qs = [q[0] for q in _cat.vmp(A, None, o_w, prior_list, deps, bdeps, self.options.num_iter)]
        return {f: q.astype(FLOAT) for f, q in zip(self.order, qs)}

    def readouts(self, prior, post, own_obs, asc_obs):
        """Free energy (complexity - accuracy, accuracy per modality) and prediction errors per modality."""
        qs = [post[f] for f in self.order]
        pr = [prior[f] for f in self.order]
        complexity = sum(-entropy(q) - (q * log_stable(p)).sum() for q, p in zip(qs, pr))
        acc, errors, weighted = {}, {}, {}
        lls = _cat.log_likelihoods(self.A, [own_obs[m] for m in self.own])
        qo = _efe.expected_observations(pr, self.A, self.A_deps) if self.own else []
        for j, m in enumerate(self.own):
            acc[m] = contract(lls[j], [qs[f] for f in self.A_deps[j]])
            e = as_probs(own_obs[m], self.A[j].shape[0]) - qo[j]
            errors[m], weighted[m] = e, e
        if asc_obs is not None:
            for link, (ll, d) in zip(self.ascending, self._ascending_lls(asc_obs)):
                m, cond = link.modality, link.prediction
                acc[m] = contract(ll, [qs[f] for f in d])
                o = asc_obs[m]
                if isinstance(cond, Table):
                    pred = _table_probs(cond, {p: prior[p] for p in cond.parents})
                    e = o - pred
                    errors[m], weighted[m] = e, e
                else:
                    shape = tuple(self.num_states[f] for f in d)
                    grid = jnp.indices(shape).reshape(len(shape), -1).T
                    means = jax.vmap(lambda idx, c=cond: conditional_mean(c, {p: idx[j] for j, p in enumerate(c.parents)}))(grid)
                    weights = _outer([prior[p] for p in cond.parents]).reshape(-1)
                    e = o - weights @ means
                    errors[m] = e
                    weighted[m] = jnp.asarray(link.gain, FLOAT) * precision_matrix(cond.precision, e.shape[0]) @ e
        accuracy = sum(acc.values()) if acc else jnp.zeros((), FLOAT)
        return {
            "free_energy": complexity - accuracy, "complexity": complexity, "accuracy": accuracy,
            "accuracy_per_modality": acc, "errors": errors, "weighted_errors": weighted,
        }

    # -- action --------------------------------------------------------------------------------------------------
    def _setup_planner(self):
        """Policies over the level's actions. An action may control several factors (one sub-goal that moves the
        robot and the box): its policies are enumerated once per action, then written into the column of every
        factor it controls, so ``B_f[..., u]`` of each of them reads the same ``u``."""
        lv, opts = self.level, self.options
        self.controls = {}  # action -> the factor indices it controls
        for f in self.order:
            cond = lv.transitions[f]
            if cond.control is not None and cond.control in lv.action_factors:
                self.controls.setdefault(cond.control, []).append(self.order.index(f))
        want = opts.planner
        if want not in ("auto", "efe", "policy"):
            raise ValueError(f"level '{lv.name}': planner must be 'auto', 'efe' or 'policy', not {want!r}")
        self.plans = bool(self.controls) and (want == "efe" or (want == "auto" and bool(lv.preferences)))
        if want == "efe" and not self.controls:
            raise ModelSpecificationError(f"level '{lv.name}': planner='efe' needs a categorical action that controls a transition")
        if self.plans:
            for f in self.order:
                extra = [d for d in lv.transitions[f].dependencies if d not in self.order]
                if extra:
                    raise ModelSpecificationError(f"level '{lv.name}', factor '{f}': planning needs transitions on states only")
            self.num_controls = [1] * len(self.order)
            for a, factors in self.controls.items():
                for f in factors:
                    self.num_controls[f] = lv.action_factors[a].n
            names = list(self.controls)
            per_action = _efe.construct_policies([lv.action_factors[a].n for a in names], opts.policy_len)
            policies = np.zeros(per_action.shape[:2] + (len(self.order),), np.int32)
            for j, a in enumerate(names):
                policies[:, :, self.controls[a]] = per_action[:, :, j:j + 1]
            self.policies = jnp.asarray(policies)
            self.B_deps = [tuple(self.order.index(d) for d in lv.transitions[f].dependencies) for f in self.order]
            self.C = [jnp.asarray(lv.preferences.get(m, np.zeros(a.shape[0])), FLOAT) for m, a in zip(self.own, self.A)]
        for a in lv.actions:
            if not (self.plans and a.name in self.controls) and a.name not in lv.policies:
                raise ModelSpecificationError(f"level '{lv.name}', action '{a.name}': no policy prior")

    def _planning_B(self, context):
        lv = self.level
        out = []
        for f in self.order:
            cond = lv.transitions[f]
            B = jnp.asarray(cond.probs, FLOAT)
            if cond.control is None:
                B = B[..., None]
            elif cond.control not in lv.action_factors:  # a context: its Bayesian model average, one control
                B = jnp.tensordot(B, context[cond.control], axes=([-1], [0]))[..., None]
            out.append(B)
        return out

    def act(self, post, context, key):
        """Actions (int32), their probabilities and the planner's outputs (q_pi, neg_efe; empty when none)."""
        lv, opts = self.level, self.options
        actions, probs, extras = {}, {}, {}
        if self.plans:
            qs = [post[f] for f in self.order]
            q_pi, neg_efe = _efe.infer_policies(
                qs, self.A, self._planning_B(context), self.C, self.policies, self.A_deps, self.B_deps,
                E=None if opts.E is None else jnp.asarray(opts.E, FLOAT), gamma=opts.gamma,
                use_utility=opts.use_utility, use_states_info_gain=opts.use_states_info_gain)
            if opts.sampling_mode == "full":
                chosen = _action.sample_policy(q_pi, self.policies, opts.action_selection, opts.alpha, key)
            else:
                chosen = _action.sample_action(q_pi, self.policies, self.num_controls, opts.action_selection, opts.alpha, key)
            marg = _action.action_marginals(q_pi, self.policies, self.num_controls)
            for a, factors in self.controls.items():  # (an action's factors share its value: read the first)
                actions[a] = jnp.asarray(chosen[factors[0]], jnp.int32)
                probs[a] = marg[factors[0]].astype(FLOAT)
            extras = {"q_pi": q_pi.astype(FLOAT), "neg_efe": neg_efe.astype(FLOAT)}
        env = dict(post)
        env.update(context)
        for j, a in enumerate(lv.actions):
            if a.name in actions:
                continue
            p = _table_probs(lv.policies[a.name], {k: env[k] for k in lv.policies[a.name].parents}) \
                if isinstance(lv.policies[a.name], Table) else None
            if p is None:
                raise ModelSpecificationError(f"level '{lv.name}', action '{a.name}': a categorical level needs a table policy")
            if opts.action_selection == "stochastic":
                choice = jax.random.categorical(jax.random.fold_in(key, j), opts.alpha * log_stable(p))
            else:
                choice = jnp.argmax(p)
            actions[a.name], probs[a.name] = jnp.asarray(choice, jnp.int32), p.astype(FLOAT)
        return actions, probs, extras

    def env_after(self, actions, probs):
        """What the next tick's transitions read of this tick's actions: one-hot vectors of the emitted values."""
        return {a: as_probs(v, self.level.action_factors[a].n) for a, v in actions.items()}


def _expand(x, axes, n):
    """Place the axes of ``x`` (which are the factors ``axes``) on an n-factor grid, size 1 elsewhere."""
    x = jnp.asarray(x)
    perm = sorted(range(len(axes)), key=lambda j: axes[j])
    shape = [1] * n
    for j in perm:
        shape[axes[j]] = x.shape[j]
    return jnp.transpose(x, perm).reshape(shape)


def _outer(vectors):
    out = vectors[0]
    for v in vectors[1:]:
        out = jnp.multiply.outer(out, v)
    return out
