"""The joint density of a multi-rate trajectory, as a dict of named log terms.

    log p(o, s, a) = sum_n [ log p(s^n_0 | c^n_0) + sum_{k>=1} log p(s^n_k | s^n_{k-1}, a^n_{k-1}, o^n_{k-1}, c^n_k)
                           + sum_k log p(o^n_k | s^n_k) + log p(a^n_0 | c^n_0) + sum_{k>=1} log p(a^n_k | s^n_k, c^n_k) ]
                     + sum_{ascending n -> n+1} sum_k log p(o^{n+1}_k | s^n_{k P_{n+1}})

(the seed's Methods; see :mod:`aihgm.model.hierarchy` for the clocks). Without an initial-action prior the
policy term runs over every k including 0. The context c^n is recomputed from the upper level's actions (it is
a deterministic function of them), so a trajectory's recorded context is ignored.

Term names: ``"<level>/initial/<var>"``, ``"<level>/transition/<factor>"``, ``"<level>/likelihood/<modality>"``,
``"<level>/policy/<action>"``, ``"<link name>"`` for an ascending link, and ``"total"``. Pure and jit-able.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical


def _logp(cond, inputs, values):
    """Sum over the leading (time) axis of log p(value_t | inputs_t)."""
    return jnp.sum(jax.vmap(lambda inp, v: cond.distribution(inp).log_prob(v))(inputs, values))


def _check(model, traj, T_n):
    for lv in model.levels:
        if lv.name not in traj:
            raise ModelSpecificationError(f"level '{lv.name}': missing from the trajectory")
        got = traj[lv.name]
        for name, spec in model.variables(lv.name).items():
            if name in model.context_specs[lv.name]:
                continue
            if name not in got:
                raise ModelSpecificationError(f"level '{lv.name}', factor '{name}': missing from the trajectory")
            want = (T_n[lv.name],) + spec.shape
            if tuple(jnp.shape(got[name])) != want:
                raise ModelSpecificationError(
                    f"level '{lv.name}', factor '{name}': trajectory has shape {tuple(jnp.shape(got[name]))}; "
                    f"expected {want} (T_n ticks on the level's clock)"
                )
            if isinstance(spec, Categorical):
                _check_categorical_values(lv.name, name, spec.n, got[name])


def _check_categorical_values(level: str, name: str, n: int, values) -> None:
    """A categorical variable holds integers 0..n-1 (checked when concrete: under jit the values are traced)."""
    if isinstance(values, jax.core.Tracer):
        return
    arr = np.asarray(values)
    where = f"level '{level}', factor '{name}'"
    if not np.issubdtype(arr.dtype, np.integer):
        raise ModelSpecificationError(
            f"{where}: a categorical variable takes integer values 0..{n - 1}; the trajectory has dtype {arr.dtype}"
        )
    bad = arr[(arr < 0) | (arr >= n)]
    if bad.size:
        raise ModelSpecificationError(
            f"{where}: value {int(bad.flat[0])} is outside 0..{n - 1} ({n} values)"
        )


def contexts(model, traj) -> dict[str, dict[str, jax.Array]]:
    """The descending context of every level on its own clock, from the upper levels' actions."""
    out = {}
    for i, lv in enumerate(model.levels):
        link = model.descending_into(lv.name)
        if link is None:
            out[lv.name] = {}
            continue
        upper = model.levels[i + 1]
        acts = {a.name: jnp.asarray(traj[upper.name][a.name]) for a in upper.actions}
        ctx = jax.vmap(link)(acts)
        specs = model.context_specs[lv.name]
        out[lv.name] = {n: jnp.repeat(jnp.asarray(ctx[n], specs[n].dtype), upper.period, axis=0) for n in specs}
    return out


def log_joint(model, traj: Mapping[str, Mapping[str, jax.Array]]) -> dict[str, jax.Array]:
    """log p of a trajectory ``{level: {variable: (T_n, *shape)}}`` as named terms plus ``"total"``.

    Compiled once per model and trajectory shape (the model is a static argument).
    """
    first = model.levels[0]
    if first.name not in traj or first.states[0].name not in traj[first.name]:
        raise ModelSpecificationError(f"level '{first.name}', factor '{first.states[0].name}': missing from the trajectory")
    T = int(jnp.shape(traj[first.name][first.states[0].name])[0])
    T_n = model.ticks(T)
    _check(model, traj, T_n)
    names = {lv.name: [n for n in model.variables(lv.name) if n not in model.context_specs[lv.name]] for lv in model.levels}
    return _log_joint(model, {L: {n: traj[L][n] for n in ns} for L, ns in names.items()})


@partial(jax.jit, static_argnums=0)
def _log_joint(model, traj):
    ctx = contexts(model, traj)
    terms: dict[str, jax.Array] = {}
    for lv in model.levels:
        L = lv.name
        now = {n: jnp.asarray(traj[L][n]) for n in model.variables(L) if n not in ctx[L]}
        now.update(ctx[L])
        prev = {n: v[:-1] for n, v in now.items() if n not in ctx[L]}
        prev.update({n: v[1:] for n, v in ctx[L].items()})
        ctx0 = {n: v[0] for n, v in ctx[L].items()}
        for f in lv.states:
            init, trans = lv.initial_states[f.name], lv.transitions[f.name]
            terms[f"{L}/initial/{f.name}"] = init.distribution({p: ctx0[p] for p in init.parents}).log_prob(
                now[f.name][0]
            )
            terms[f"{L}/transition/{f.name}"] = _logp(trans, {p: prev[p] for p in trans.parents}, now[f.name][1:])
        for m, lik in lv.likelihoods.items():
            terms[f"{L}/likelihood/{m}"] = _logp(lik, {p: now[p] for p in lik.parents}, now[m])
        for a in lv.actions:
            pol = lv.policies[a.name]
            inputs = {p: now[p] for p in pol.parents}
            if a.name in lv.initial_actions:
                init = lv.initial_actions[a.name]
                terms[f"{L}/initial/{a.name}"] = init.distribution({p: ctx0[p] for p in init.parents}).log_prob(
                    now[a.name][0]
                )
                inputs = {p: v[1:] for p, v in inputs.items()}
                terms[f"{L}/policy/{a.name}"] = _logp(pol, inputs, now[a.name][1:])
            else:
                terms[f"{L}/policy/{a.name}"] = _logp(pol, inputs, now[a.name])
    for link in model.links:
        if not hasattr(link, "modality"):
            continue
        period = model.level(link.target).period
        cond = link.conditional
        src = {p: jnp.asarray(traj[link.source][p])[::period] for p in cond.parents}
        terms[link.name] = _logp(cond, src, jnp.asarray(traj[link.target][link.modality]))
    terms["total"] = sum(terms.values())
    return terms
