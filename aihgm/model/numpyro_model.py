"""The hierarchy as a NumPyro model: one ``numpyro.sample`` site per named factor and time step.

Site ``"<level>/<variable>[k]"`` is variable (state factor, modality or action) of a level at tick k of its own
clock; ascending observations are sites of the target level's modality. Its log density is exactly
:func:`aihgm.model.density.log_joint`. Pass ``data={level: {variable: (T_n, *shape) array}}`` to condition on
any subset (observations, states, actions). Works with ``numpyro.infer.Predictive`` and ``SVI``; to fit a
part such as a precision, replace it by a ``numpyro.param`` inside your model function::

    def fit(data):
        pi = numpyro.param("pi", 1.0, constraint=constraints.positive)
        numpyro_model(model.replace("joint/precision/proprioception", pi), T)(data)

The sites are built with Python loops (T_n sites per variable), which suits the short horizons of learning and
inference tests; for long trajectories use :func:`aihgm.model.sampling.sample` and ``log_joint``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import jax.numpy as jnp
import numpyro

from aihgm.model.engine import ascending, descend, dummy_record, level_tick


def site_name(level: str, var: str, k: int) -> str:
    return f"{level}/{var}[{k}]"


def numpyro_model(model, T: int) -> Callable[..., dict]:
    """A NumPyro model function ``fn(data=None) -> trajectory`` over T ticks of the fastest level."""
    ticks = model.ticks(T)
    strides = model.strides
    N = len(model.levels)

    def fn(data: Mapping[str, Mapping[str, jnp.ndarray]] | None = None):
        data = data or {}
        records: list[dict | None] = [None] * N
        out = {lv.name: {n: [] for n in model.variables(lv.name)} for lv in model.levels}

        def drawer(L, k):
            def draw(var, d, salt):
                obs = data.get(L, {}).get(var)
                return numpyro.sample(site_name(L, var, k), d, obs=None if obs is None else obs[k])

            return draw

        for t in range(T):
            for i in reversed(range(N)):
                if t % strides[i]:
                    continue
                k = t // strides[i]
                ctx = descend(model, i, records[i + 1] if i + 1 < N else None)
                prev = records[i] if records[i] is not None else dummy_record(model, i)
                records[i] = level_tick(model, i, prev, ctx, k == 0, drawer(model.levels[i].name, k))
            for i in range(1, N):
                if t % strides[i] == 0:
                    k = t // strides[i]
                    records[i].update(ascending(model, i, records[i - 1], drawer(model.levels[i].name, k)))
            for i in range(N):
                if t % strides[i] == 0:
                    for n in out[model.levels[i].name]:
                        out[model.levels[i].name][n].append(records[i][n])
        return {L: {n: jnp.stack(v) for n, v in d.items()} for L, d in out.items()}

    fn.ticks = ticks  # type: ignore[attr-defined]
    return fn


def stack_sites(model, T: int, samples: Mapping[str, jnp.ndarray]) -> dict[str, dict[str, jnp.ndarray]]:
    """Collect Predictive's per-site arrays into ``{level: {variable: (num_samples, T_n, *shape)}}``."""
    ticks = model.ticks(T)
    out = {}
    for lv in model.levels:
        out[lv.name] = {}
        for n in model.variables(lv.name):
            names = [site_name(lv.name, n, k) for k in range(ticks[lv.name])]
            if all(s in samples for s in names):
                out[lv.name][n] = jnp.stack([samples[s] for s in names], axis=1)
    return out
