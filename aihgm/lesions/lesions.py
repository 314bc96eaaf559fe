"""The lesion functions and the :class:`Lesion` record (see :mod:`aihgm.lesions`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.model.conditionals import Table
from aihgm.model.links import Ascending, Descending

_TABLE_LETTERS = ("/A/", "/B/", "/D/")
KINDS = ("scale", "cut", "noise", "replace", "delay")


def _link(model, path):
    for link in model.links:
        if link.name == path:
            return link
    return None


def _is_table_path(model, path):
    return any(s in path for s in _TABLE_LETTERS) or path.endswith("/probs")


def _is_component_path(path):
    return "/component/" in path


class ScaledComponent:
    """A component whose output is multiplied by ``factor`` (``factor = 0``: the component is cut)."""

    def __init__(self, component, factor):
        self.component, self.factor = component, factor

    def __call__(self, belief, context):
        return self.factor * jnp.asarray(self.component(belief, context))

    def __repr__(self):
        return f"ScaledComponent({self.component!r}, {self.factor})"


def _temper(probs, factor):
    """Normalised probs ** factor over axis 0 (a categorical precision); factor 0 gives uniform columns."""
    logp = np.log(np.clip(np.asarray(probs, dtype=np.float64), 1e-16, None))
    x = factor * logp
    x = x - x.max(axis=0, keepdims=True)
    p = np.exp(x)
    return (p / p.sum(axis=0, keepdims=True)).astype(np.asarray(probs).dtype)


def scale(model, path: str, factor: float):
    """Multiply the part at ``path`` by ``factor`` (tables are tempered, messages change gain; see module)."""
    link = _link(model, path)
    if link is not None:
        return model.replace(f"{path}/gain", float(link.gain) * float(factor))
    value = model.get(path)
    if _is_component_path(path):
        return model.replace(path, ScaledComponent(value, factor))
    if _is_table_path(model, path):
        return model.replace(path, _temper(value, factor))
    return model.replace(path, np.asarray(value) * factor if not isinstance(value, jax.Array) else value * factor)


def cut(model, path: str):
    """The message at ``path`` carries no information (gain 0); a component at ``path`` outputs zeros."""
    if _link(model, path) is not None:
        return model.replace(f"{path}/gain", 0.0)
    if _is_component_path(path):
        return model.replace(path, ScaledComponent(model.get(path), 0.0))
    raise ValueError(f"cut: {path!r} is neither a message (link) nor a component; scale a precision instead")


def noise(model, path: str, std: float, key: jax.Array):
    """Noise of standard deviation ``std``: on a message every tick, or once on a numeric part (see module)."""
    link = _link(model, path)
    if link is not None:
        seed = int(jax.random.randint(key, (), 0, 2**31 - 1))
        return model.replace(path, dataclasses.replace(link, noise=float(std), noise_seed=seed))
    value = model.get(path)
    if _is_component_path(path) or callable(value):
        raise ValueError(f"noise: {path!r} is a component; wrap it yourself and use replace")
    arr = np.asarray(value, dtype=np.float64)
    eps = np.asarray(jax.random.normal(key, arr.shape), dtype=np.float64)
    if _is_table_path(model, path):
        logits = np.log(np.clip(arr, 1e-16, None)) + std * eps
        p = np.exp(logits - logits.max(axis=0, keepdims=True))
        out = p / p.sum(axis=0, keepdims=True)
    elif "precision" in path:
        out = arr * np.exp(std * eps)  # stays positive
    else:
        out = arr + std * eps
    return model.replace(path, out.astype(np.asarray(value).dtype if np.asarray(value).dtype.kind == "f" else np.float32))


def delay(model, path: str, seconds: float):
    """A conduction delay of ``seconds`` on the message at ``path`` (a link), e.g. ``"stability->joint"``."""
    if _link(model, path) is None:
        raise ValueError(f"delay: {path!r} is not a message (link); links: {[k.name for k in model.links]}")
    return model.replace(f"{path}/delay", float(seconds))


def replace(model, path: str, value: Any):
    """The part at ``path`` replaced by ``value`` (a component, a table, a precision, a link)."""
    return model.replace(path, value)


@dataclasses.dataclass(frozen=True)
class Lesion:
    """A loggable lesion: ``Lesion("no proprioception", "joint/precision/encoders", "scale", 0.01)(model)``.

    ``kind`` is ``"scale"``, ``"cut"``, ``"noise"`` (``value`` = std; ``key`` a PRNG key or an int seed) or
    ``"replace"`` or ``"delay"`` (``value`` in seconds, on a link).
    """

    name: str
    path: str
    kind: str
    value: Any = None
    key: Any = 0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Lesion kind must be one of {', '.join(KINDS)}, not {self.kind!r}")

    def __call__(self, model):
        if self.kind == "scale":
            return scale(model, self.path, self.value)
        if self.kind == "cut":
            return cut(model, self.path)
        if self.kind == "noise":
            key = jax.random.PRNGKey(self.key) if isinstance(self.key, int) else self.key
            return noise(model, self.path, self.value, key)
        if self.kind == "delay":
            return delay(model, self.path, self.value)
        return replace(model, self.path, self.value)

    def as_dict(self) -> dict:
        """A JSON-friendly description (the value as text when it is not a number)."""
        v = self.value
        if not isinstance(v, (int, float, type(None))):
            v = repr(v)
        return {"name": self.name, "path": self.path, "kind": self.kind, "value": v}


def apply(model, lesions: Iterable[Lesion]):
    """Apply lesions in order (an empty list returns the model itself)."""
    for lesion in lesions:
        model = lesion(model)
    return model


def dose_sweep(model, path: str, values, observations, key: jax.Array | None = None, lesion=None, options=None):
    """Records of one rollout per dose, ``jax.vmap``-ed as one compiled function: ``{level: {...: (D, T, ...)}}``.

    Dose ``d`` is ``lesion(model, path, values[d])`` (default :func:`scale`; e.g. ``noise`` with a fixed key via a
    lambda). Every dose must change only the model's numeric parameters (precisions, tables, preferences, message
    gains and noise; see :meth:`aihgm.model.HierarchicalModel.parameters`) -- checked. The pattern, spelled out::

        agent = HierarchicalAgent(model)
        batch = stack_parameters([agent.parameters(scale(model, path, v)) for v in values])
        records = jax.vmap(lambda p: rollout(agent, observations, key, params=p)[1])(batch)

    One-by-one ``rollout(agent, observations, key, params=scale(model, path, v))`` agrees to float32 rounding.
    """
    from aihgm.messages.hierarchy import _as_agent
    from aihgm.model.hierarchy import stack_parameters

    lesion = scale if lesion is None else lesion
    agent = _as_agent(model, options)
    batch = stack_parameters([agent.parameters(lesion(model, path, v)) for v in values])
    key = jax.random.PRNGKey(0) if key is None else key
    return _sweep(agent, key, observations, batch)


@partial(jax.jit, static_argnums=0)
def _sweep(agent, key, observations, batch):
    """Compiled once per agent (and shapes of the batch): the vmap of the rollout over the parameters."""
    from aihgm.messages.hierarchy import rollout

    return jax.vmap(lambda p: rollout(agent, observations, key, params=p)[1])(batch)
