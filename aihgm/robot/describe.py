"""The robot's hierarchical model as a JSON-friendly summary: ``aihgm model show valkyrie-hierarchy``."""

from __future__ import annotations

from aihgm.model import HierarchicalModel
from aihgm.model.links import Ascending
from aihgm.model.policies import ComponentPolicy, HostPolicy
from aihgm.robot.lesions import lesionable_paths

DT = 0.002


def _spec(f) -> dict:
    return ({"name": f.name, "kind": "categorical", "n": f.n, "labels": list(f.labels or ())} if f.kind == "categorical"
            else {"name": f.name, "kind": "continuous", "dim": f.dim})


def describe_hierarchy(model: HierarchicalModel, dt: float = DT) -> dict:
    """Levels (slowest first) with periods, rates, factors, modalities, actions and components; links; paths."""
    levels = []
    for lv, stride in reversed(list(zip(model.levels, model.strides))):
        components = {}
        for action, policy in lv.policies.items():
            if isinstance(policy, HostPolicy):
                components[action] = {"host": policy.component.name, "reads": list(policy.component.reads),
                                      "does": policy.component.doc}
            elif isinstance(policy, ComponentPolicy):
                components[action] = {"jax": repr(policy.component)}
            else:
                components[action] = {"table": type(policy).__name__}
        levels.append({"name": lv.name, "period": lv.period, "rate_hz": round(1.0 / (dt * stride), 6),
                       "states": [_spec(f) for f in lv.states], "sees": [_spec(m) for m in lv.sees],
                       "actions": [_spec(a) for a in lv.actions], "components": components,
                       "context": sorted(model.context_specs[lv.name]), "parameters": model.parameter_count(lv.name)})
    links = [{"name": k.name, "kind": "ascending" if isinstance(k, Ascending) else "descending", "from": k.source,
              "to": k.target, **({"modality": k.modality} if isinstance(k, Ascending) else {})} for k in model.links]
    return {"model": "valkyrie-hierarchy", "levels": levels, "links": links,
            "paths": [p["path"] for p in lesionable_paths(model)]}
