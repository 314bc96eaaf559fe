"""Lesions by name on robot runs: ``--lesion KIND:PATH[=VALUE]``, checked against the robot's model before a run.

KIND is one of :data:`aihgm.lesions.KINDS` (``scale``, ``cut``, ``noise``, ``replace``, ``delay``); PATH is a named
part of :func:`aihgm.robot.model.valkyrie_hierarchy` (:func:`lesionable_paths` lists them with their defaults).
For example ``scale:joint/precision/encoders=0.01`` (proprioceptive precision 100× lower), ``cut:joint->stability``
(deafferentation), ``delay:stability->joint=0.04`` (a 40 ms conduction delay), ``scale:joint/component/torque=0.5``
(a weaker reflex). A no-op (``scale:…=1``) reproduces the intact run bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from aihgm.lesions import KINDS, Lesion, apply
from aihgm.model import HierarchicalModel
from aihgm.model.links import Ascending, Descending
from aihgm.model.policies import ComponentPolicy, HostComponent

NEEDS_VALUE = {"scale": "a factor >= 0", "noise": "a standard deviation >= 0", "delay": "seconds >= 0",
               "replace": "a number"}


def parse(text: str, seed: int = 0) -> Lesion:
    """``KIND:PATH[=VALUE]`` as a :class:`~aihgm.lesions.Lesion` (``seed`` keys a noise lesion)."""
    kind, sep, rest = str(text).partition(":")
    if not sep or kind not in KINDS:
        raise ValueError(f"--lesion {text!r}: expected KIND:PATH[=VALUE] with KIND one of {', '.join(KINDS)}")
    path, eq, raw = rest.partition("=")
    if not path:
        raise ValueError(f"--lesion {text!r}: no PATH after {kind}:")
    if kind == "cut":
        if eq:
            raise ValueError(f"--lesion {text!r}: cut takes no value")
        return Lesion(text, path, kind)
    if not eq:
        raise ValueError(f"--lesion {text!r}: {kind} needs =VALUE ({NEEDS_VALUE[kind]}) for {path}")
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"--lesion {text!r}: the value {raw!r} for {path} is not a number") from None
    if not math.isfinite(value) or (kind != "replace" and value < 0):
        raise ValueError(f"--lesion {text!r}: the value for {path} must be {NEEDS_VALUE[kind]}, got {raw}")
    return Lesion(text, path, kind, value, key=seed)


def check(model: HierarchicalModel, lesions: list[Lesion]) -> HierarchicalModel:
    """``model`` with ``lesions`` applied, or a ValueError naming the path that does not fit."""
    allowed = {p["path"]: p["lesions"] for p in lesionable_paths(model)}
    for lesion in lesions:
        if lesion.path not in allowed:
            raise ValueError(f"--lesion {lesion.name!r}: unknown path {lesion.path!r} "
                             "(see `aihgm model paths valkyrie-hierarchy`)")
        if lesion.kind not in allowed[lesion.path]:
            raise ValueError(f"--lesion {lesion.name!r}: {lesion.kind} does not apply to {lesion.path!r} "
                             f"(it takes {', '.join(allowed[lesion.path])})")
    try:
        return apply(model, lesions)
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"--lesion: {error}") from None


def _kind(path: str, value) -> tuple[str, tuple[str, ...]]:
    """(what the part is, the lesion kinds that apply to it)."""
    if isinstance(value, (Ascending, Descending)):
        return "message", ("scale", "cut", "noise", "delay")
    if isinstance(value, ComponentPolicy) or isinstance(value, HostComponent):
        return "policy", ()  # (host components are replaced by configuration, not by a number)
    if "/component/" in path:
        return "component", ("scale", "cut")
    if path.endswith(("/gain", "/noise", "/delay")) or path.endswith("/period"):
        return path.rsplit("/", 1)[1], ()  # (set through the message's own lesions; periods are structure)
    if "/precision" in path:
        return "precision", ("scale", "noise", "replace")
    if any(f"/{letter}/" in path for letter in "ABCD") or path.endswith("/probs"):
        return "table", ("scale", "noise", "replace")
    return "conditional", ()


def _default(value):
    if isinstance(value, (Ascending, Descending)):
        return {"gain": float(value.gain), "noise": float(value.noise), "delay": float(value.delay)}
    if callable(value) or hasattr(value, "distribution"):
        return repr(value) if not hasattr(value, "distribution") else type(value).__name__
    arr = np.asarray(value, float) if not isinstance(value, str) else None
    if arr is None:
        return value
    if arr.ndim == 0:
        return float(arr)
    return {"shape": list(arr.shape), "min": float(arr.min()), "max": float(arr.max())}


# parts the declared model has but the host runner does not read yet (a lesion there would change nothing): the
# policies' precisions (their components are deterministic), the ascending link's own precision (the stability level
# reads the joint state through kinematics, not through a prediction), the planning level's goal (for stand, reach and
# walk nothing reads it)
UNREAD = ("joint/precision/torque", "stability/precision/legs", "stability/precision/arms",
          "joint->stability/precision", "planning->stability")


def lesionable_paths(model: HierarchicalModel) -> list[dict]:
    """Every named part a robot run reads, with its kind, its default and the lesions that apply."""
    out = []
    for path, value in model.parts().items():
        kind, lesions = _kind(path, value)
        if lesions and path not in UNREAD:
            out.append({"path": path, "kind": kind, "default": _default(value), "lesions": list(lesions)})
    return out
