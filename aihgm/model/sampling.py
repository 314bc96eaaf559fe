"""Ancestral sampling of a whole hierarchy with nested ``jax.lax.scan``s.

The slowest level scans over its T_N ticks; inside each tick, the level below scans over its P_N ticks, and so
on down to the fastest level, so a level's arrays come out on its own clock without evaluating slow levels at
fast ticks. :func:`sample` is a pure function of a PRNG key: ``jax.jit`` it with ``T`` static and ``jax.vmap``
it over keys.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

from aihgm.model.engine import ascending, descend, dummy_record, level_tick


def _drawer(model, i, key):
    order = {n: j for j, n in enumerate(model.variables(model.levels[i].name))}

    def draw(var, d, salt):
        return d.sample(jax.random.fold_in(jax.random.fold_in(key, order[var]), salt))

    return draw


def _block(model, i, key, carry, context, k):
    """Tick k of level i, then the period of level i-1 beneath it (recursively)."""
    k_level, k_below, k_asc = jax.random.split(key, 3)
    rec = level_tick(model, i, carry[i], context, k == 0, _drawer(model, i, k_level))
    if i == 0:
        return (rec,), (rec,)
    ctx = descend(model, i - 1, rec)
    period = model.levels[i].period

    def body(c, j):
        return _block(model, i - 1, jax.random.fold_in(k_below, j), c, ctx, k * period + j)

    sub_carry, sub_outs = jax.lax.scan(body, tuple(carry[:i]), jnp.arange(period))
    lower_now = {n: v[0] for n, v in sub_outs[i - 1].items()}
    rec.update(ascending(model, i, lower_now, _drawer(model, i, k_asc)))
    specs = [model.variables(lv.name) for lv in model.levels[:i]]
    flat = tuple({n: v.reshape((-1,) + specs[j][n].shape) for n, v in o.items()} for j, o in enumerate(sub_outs))
    return tuple(sub_carry) + (rec,), flat + (rec,)


@partial(jax.jit, static_argnums=(0, 2))
def _sample(model, key, T):
    ticks = model.ticks(T)
    top = len(model.levels) - 1
    carry0 = tuple(dummy_record(model, i) for i in range(top + 1))

    def body(carry, k):
        return _block(model, top, jax.random.fold_in(key, k), carry, {}, k)

    _, outs = jax.lax.scan(body, carry0, jnp.arange(ticks[model.levels[top].name]))
    result = {}
    for lv, o in zip(model.levels, outs):
        specs = model.variables(lv.name)
        result[lv.name] = {n: v.reshape((ticks[lv.name],) + specs[n].shape) for n, v in o.items()}
    return result


def sample(model, key: jax.Array, T: int) -> dict[str, dict[str, jax.Array]]:
    """Draw one trajectory of T fast ticks: ``{level: {variable: array of shape (T_n, *shape)}}``.

    Variables are each level's states, observations (own likelihoods and ascending links), actions and
    descending context (the held action of the level above). ``T`` must be a multiple of the product of the
    periods. Jit-compiled (per model and T); vmap over keys with ``jax.vmap(lambda k: sample(model, k, T))``.
    """
    model.ticks(T)  # clear error before tracing
    return _sample(model, key, int(T))
