"""The hierarchical generative model: levels fastest first, periods, links, named parts.

For levels n = 1..N (fastest first) with periods P_n (P_1 = 1) the level-n clock ticks once every
S_n = P_1 P_2 ... P_n ticks of the fastest level; over T fast ticks it has T_n = T / S_n ticks k = 0..T_n-1.
The joint density (the seed's Methods, made explicit; cf. Friston et al. 2017, "Deep temporal models") is

    p = prod_n [ p(s^n_0 | c^n_0) p(a^n_0 | c^n_0) prod_{k>=1} p(s^n_k | s^n_{k-1}, a^n_{k-1}, o^n_{k-1}, c^n_k)
                 prod_{k>=1} p(a^n_k | s^n_k, c^n_k) prod_k p(o^n_k | s^n_k) ]
        x prod_{ascending links n -> n+1} prod_k p(o^{n+1}_k | s^n_{k P_{n+1}})

with the descending context c^n_k = g(a^{n+1}_{floor(k / P_{n+1})}) held over the upper level's period. Each
factor is a named term of :func:`aihgm.model.density.log_joint`. At a fast tick shared by several levels the
upper level updates first (its action is the context of the lower level's update at that same tick), and an
ascending observation summarises the lower level's state after its update, so the graph is acyclic.

Every precision, table, component and message is a *named part* addressable by a path:

    "<level>/precision/<var>"      precision of the transition / likelihood / policy of var
    "<level>/transition/<factor>"  "<level>/likelihood/<modality>"  "<level>/policy/<action>"
    "<level>/initial/<var>"        "<level>/initial/<var>/precision"
    "<level>/A/<m>"  "<level>/B/<f>"  "<level>/C/<m>"  "<level>/D/<f>"  "<level>/policy/<a>/probs"
    "<level>/component/<action>"   "<level>/period"
    "<upper>-><lower>" (descending)  "<lower>-><upper>" and "<lower>-><upper>/precision" (ascending)
    "<link>/gain"  "<link>/noise"  "<link>/delay"  "<lower>-><upper>/prediction[/precision]"   (the message)

:meth:`HierarchicalModel.replace` returns a new model with one part changed: the basis of lesions.
:meth:`HierarchicalModel.parameters` splits off the numeric parts (precisions, tables, preferences, message gains
and noise) as a pytree ``{path: array}`` -- *data* under ``jit`` and ``vmap`` -- from the *structure* (levels,
shapes, periods, parents, components, maps, delays), which stays static; :meth:`HierarchicalModel.with_parameters`
puts them back (their values may be tracers), so one compiled function serves every lesion of a precision.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.model.conditionals import Conditional, LinearGaussian, Table, _spec_struct, concrete
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical, Continuous
from aihgm.model.level import Level
from aihgm.model.links import Ascending, Descending
from aihgm.model.policies import ComponentPolicy

FLOAT = jnp.float32

_ROLES = {
    "transitions": ("transition", "state factor"),
    "likelihoods": ("likelihood", "modality"),
    "policies": ("policy", "action factor"),
    "initial_states": ("initial", "state factor"),
    "initial_actions": ("initial", "action factor"),
}


class HierarchicalModel:
    """Levels (fastest first) and the links between adjacent levels, validated on construction."""

    def __init__(self, levels: Sequence[Level], links: Sequence[Descending | Ascending] = ()):
        levels = tuple(levels)
        links = tuple(links)
        if not levels:
            raise ModelSpecificationError("a hierarchical model needs at least one level")
        names = [lv.name for lv in levels]
        for lv in levels:
            if not isinstance(lv, Level):
                raise ModelSpecificationError(f"expected Level objects, got {lv!r}")
            if names.count(lv.name) > 1:
                raise ModelSpecificationError(f"level '{lv.name}': two levels share this name")
        if levels[0].period != 1:
            raise ModelSpecificationError(
                f"level '{levels[0].name}': the fastest level has no level below, so its period must be 1 "
                f"(got {levels[0].period})"
            )
        self._index = {n: i for i, n in enumerate(names)}
        self.links = links
        self._check_links(levels)
        self.context_specs = self._context_specs(levels)
        self.levels = tuple(self._bind_and_check(lv) for lv in levels)
        self.links = tuple(self._bind_link(link) for link in links)

    # -- structure ---------------------------------------------------------------------------------------------
    @property
    def level_names(self) -> tuple[str, ...]:
        return tuple(lv.name for lv in self.levels)

    def level(self, name: str) -> Level:
        return self.levels[self._index[name]]

    def index(self, name: str) -> int:
        return self._index[name]

    @property
    def periods(self) -> tuple[int, ...]:
        return tuple(lv.period for lv in self.levels)

    @property
    def strides(self) -> tuple[int, ...]:
        """Ticks of the fastest level per tick of each level: S_n = P_1 ... P_n."""
        return tuple(int(np.prod(self.periods[: i + 1])) for i in range(len(self.levels)))

    def descending_into(self, name: str) -> Descending | None:
        for link in self.links:
            if isinstance(link, Descending) and link.target == name:
                return link
        return None

    def ascending_into(self, name: str) -> tuple[Ascending, ...]:
        return tuple(link for link in self.links if isinstance(link, Ascending) and link.target == name)

    def ticks(self, T: int) -> dict[str, int]:
        """Number of ticks T_n of each level in T ticks of the fastest one; T must be a multiple of S_N."""
        period = self.strides[-1]
        if isinstance(T, bool) or not isinstance(T, (int, np.integer)) or T <= 0 or T % period:
            raise ModelSpecificationError(
                f"T={T!r} ticks of level '{self.levels[0].name}' must be a positive multiple of {period} "
                f"(the product of the periods {self.periods}) so that level '{self.levels[-1].name}' "
                "completes whole ticks"
            )
        return {lv.name: int(T) // s for lv, s in zip(self.levels, self.strides)}

    def variables(self, name: str) -> dict[str, Categorical | Continuous]:
        """Every variable recorded for a level on its clock: states, modalities, actions and context."""
        lv = self.level(name)
        out: dict[str, Any] = {}
        out.update(lv.factors)
        out.update(lv.modalities)
        out.update(lv.action_factors)
        out.update(self.context_specs[name])
        return out

    # -- validation ------------------------------------------------------------------------------------------
    def _check_links(self, levels):
        seen_names = set()
        for link in self.links:
            if not isinstance(link, (Descending, Ascending)):
                raise ModelSpecificationError(f"expected Descending or Ascending links, got {link!r}")
            for end in ("source", "target"):
                if getattr(link, end) not in self._index:
                    raise ModelSpecificationError(
                        f"link '{link.name}': unknown level '{getattr(link, end)}' (levels: {list(self._index)})"
                    )
            s, t = self._index[link.source], self._index[link.target]
            want = t + 1 if isinstance(link, Descending) else t - 1
            if s != want:
                kind = "descending" if isinstance(link, Descending) else "ascending"
                raise ModelSpecificationError(
                    f"link '{link.name}': {'a' if kind == 'descending' else 'an'} {kind} link must join adjacent levels "
                    f"({'the level above' if kind == 'descending' else 'the level below'} of '{link.target}'), "
                    f"but '{link.source}' is level {s} and '{link.target}' is level {t}"
                )
            if link.name in seen_names:
                raise ModelSpecificationError(f"link '{link.name}': two links share this name; pass name=...")
            seen_names.add(link.name)
        for lv in levels:
            desc = [k for k in self.links if isinstance(k, Descending) and k.target == lv.name]
            if len(desc) > 1:
                raise ModelSpecificationError(f"level '{lv.name}': more than one descending link into it")
            generated = set(lv.likelihoods)
            for link in self.links:
                if isinstance(link, Ascending) and link.target == lv.name:
                    if link.modality not in lv.modalities:
                        raise ModelSpecificationError(
                            f"link '{link.name}': level '{lv.name}' does not declare modality "
                            f"'{link.modality}' in sees"
                        )
                    if link.modality in generated:
                        raise ModelSpecificationError(
                            f"level '{lv.name}', modality '{link.modality}': generated twice "
                            f"(a likelihood and link '{link.name}', or two links)"
                        )
                    generated.add(link.modality)
            for m in lv.modalities:
                if m not in generated:
                    raise ModelSpecificationError(
                        f"level '{lv.name}', modality '{m}': seen but never generated -- give it a likelihood "
                        "at this level or an ascending link into it"
                    )

    def _context_specs(self, levels) -> dict[str, dict]:
        out = {}
        for lv in levels:
            specs: dict[str, Any] = {}
            link = next((k for k in self.links if isinstance(k, Descending) and k.target == lv.name), None)
            if link is not None:
                upper = levels[self._index[link.source]]
                if link.fn is None:
                    specs = dict(upper.action_factors)
                else:
                    if link.outputs is None:
                        raise ModelSpecificationError(
                            f"link '{link.name}': a descending map fn needs outputs=[factors it returns]"
                        )
                    specs = {f.name: f for f in link.outputs}
                    structs = {a.name: _spec_struct(a) for a in upper.actions}
                    try:
                        got = jax.eval_shape(link, structs)
                    except KeyError as err:
                        raise ModelSpecificationError(
                            f"link '{link.name}': uses {err.args[0]!r}, which is not an action of level "
                            f"'{upper.name}'"
                        ) from None
                    for name, spec in specs.items():
                        if name not in got or tuple(got[name].shape) != spec.shape:
                            raise ModelSpecificationError(
                                f"link '{link.name}', factor '{name}': fn must return it with shape {spec.shape}"
                            )
                for name in specs:
                    try:
                        lv.variable(name)
                    except KeyError:
                        continue
                    raise ModelSpecificationError(
                        f"level '{lv.name}', factor '{name}': its name collides with context from link '{link.name}'"
                    )
            out[lv.name] = specs
        return out

    def scope(self, lv: Level, role: str) -> dict[str, dict]:
        """Variables a conditional of ``role`` may depend on, grouped by kind."""
        ctx = self.context_specs[lv.name]
        if role == "transitions":
            return {"states": lv.factors, "actions": lv.action_factors, "observations": lv.modalities, "context": ctx}
        if role in ("initial_states", "initial_actions"):
            return {"context": ctx}
        if role == "likelihoods":
            return {"states": lv.factors}
        if role == "policies":
            return {"states": lv.factors, "context": ctx}
        raise KeyError(role)

    def _bind_and_check(self, lv: Level) -> Level:
        changes = {}
        for role, (word, kind) in _ROLES.items():
            groups = self.scope(lv, role)
            flat = {n: s for g in groups.values() for n, s in g.items()}
            bound = {}
            for var, cond in getattr(lv, role).items():
                cond = cond.bind({g: tuple(v) for g, v in groups.items()})
                where = f"level '{lv.name}', {word} of {kind} '{var}'"
                cond.check(where, lv.variable(var), flat)
                bound[var] = cond.resolve(lv.variable(var))
            changes[role] = bound
        return dataclasses.replace(lv, **changes)

    def _bind_link(self, link):
        if isinstance(link, Descending):
            return link
        src = self.level(link.source)
        tgt = self.level(link.target)
        cond = link.conditional.bind({"states": tuple(src.factors)})
        cond.check(f"link '{link.name}', modality '{link.modality}' of level '{tgt.name}'",
                   tgt.modalities[link.modality], dict(src.factors))
        cond = cond.resolve(tgt.modalities[link.modality])
        pred = link.prediction
        if pred is not None:
            pred = pred.bind({"states": tuple(tgt.factors)})
            pred.check(f"link '{link.name}', prediction of modality '{link.modality}' by level '{tgt.name}'",
                       tgt.modalities[link.modality], dict(tgt.factors))
            pred = pred.resolve(tgt.modalities[link.modality])
        return dataclasses.replace(link, conditional=cond, prediction=pred)

    # -- named parts -----------------------------------------------------------------------------------------
    def _part_entries(self) -> Iterator[tuple[str, Callable[[], Any], Callable[[list, list, Any], None], bool]]:
        """(path, get, put, numeric) per named part; ``put(levels, links, value)`` edits the two lists in place
        (reading their current entries, so puts compose), ``numeric`` marks the parameters of
        :meth:`parameters`."""
        for i, lv in enumerate(self.levels):
            L = lv.name

            def put_level(levels, links, value, i=i, field=None, key=None, attr=None):
                level = levels[i]
                if attr is None and key is None:
                    level = dataclasses.replace(level, **{field: value})
                else:
                    mapping = dict(getattr(level, field))
                    mapping[key] = value if attr is None else dataclasses.replace(mapping[key], **{attr: value})
                    level = dataclasses.replace(level, **{field: mapping})
                levels[i] = level

            yield f"{L}/period", (lambda lv=lv: lv.period), (lambda *a, p=put_level: p(*a, field="period")), False
            for role, (word, _) in _ROLES.items():
                for var, cond in getattr(lv, role).items():
                    base = f"{L}/{word}/{var}"
                    yield (base, (lambda c=cond: c),
                           (lambda *a, p=put_level, r=role, k=var: p(*a, field=r, key=k)), False)
                    getp = lambda a, c=cond: getattr(c, a)  # noqa: E731
                    putp = lambda ls, ks, v, a, p=put_level, r=role, k=var: p(ls, ks, v, field=r, key=k, attr=a)  # noqa: E731
                    if getattr(cond, "precision", None) is not None:
                        path = f"{base}/precision" if word == "initial" else f"{L}/precision/{var}"
                        yield path, (lambda g=getp: g("precision")), (lambda *a, p=putp: p(*a, "precision")), True
                    if isinstance(cond, Table):
                        letter = {"likelihoods": "A", "transitions": "B", "initial_states": "D"}.get(role)
                        path = f"{L}/{letter}/{var}" if letter else f"{base}/probs"
                        yield path, (lambda g=getp: g("probs")), (lambda *a, p=putp: p(*a, "probs")), True
                    if isinstance(cond, ComponentPolicy):
                        yield (f"{L}/component/{var}", (lambda g=getp: g("component")),
                               (lambda *a, p=putp: p(*a, "component")), False)
            for m, c in lv.preferences.items():
                yield (f"{L}/C/{m}", (lambda c=c: c),
                       (lambda *a, p=put_level, k=m: p(*a, field="preferences", key=k)), True)
        for j, link in enumerate(self.links):

            def put_link(levels, links, value, j=j, attr=None):
                if attr is None:
                    links[j] = value
                else:
                    links[j] = dataclasses.replace(
                        links[j], conditional=dataclasses.replace(links[j].conditional, **{attr: value}))

            def put_field(levels, links, value, j=j, field=None, attr=None):
                if attr is None:
                    links[j] = dataclasses.replace(links[j], **{field: value})
                else:
                    inner = dataclasses.replace(getattr(links[j], field), **{attr: value})
                    links[j] = dataclasses.replace(links[j], **{field: inner})

            yield link.name, (lambda k=link: k), put_link, False
            if isinstance(link, Ascending) and link.precision is not None:
                yield (f"{link.name}/precision", (lambda k=link: k.precision),
                       (lambda *a, p=put_link: p(*a, attr="precision")), True)
            for field in ("gain", "noise", "delay"):
                yield (f"{link.name}/{field}", (lambda k=link, f=field: getattr(k, f)),
                       (lambda *a, p=put_field, f=field: p(*a, field=f)), field != "delay")
            if isinstance(link, Ascending) and link.prediction is not None:
                yield (f"{link.name}/prediction", (lambda k=link: k.prediction),
                       (lambda *a, p=put_field: p(*a, field="prediction")), False)
                if getattr(link.prediction, "precision", None) is not None:
                    yield (f"{link.name}/prediction/precision", (lambda k=link: k.prediction.precision),
                           (lambda *a, p=put_field: p(*a, field="prediction", attr="precision")), True)

    def _rebuilt(self, puts) -> "HierarchicalModel":
        levels, links = list(self.levels), list(self.links)
        for put, value in puts:
            put(levels, links, value)
        return HierarchicalModel(levels, links)

    def parts(self) -> dict[str, Any]:
        """Every named part of the model, by path."""
        return {path: get() for path, get, _, _ in self._part_entries()}

    def get(self, path: str) -> Any:
        for p, get, _, _ in self._part_entries():
            if p == path:
                return get()
        raise KeyError(f"no part {path!r}; see model.parts() for the paths")

    def replace(self, path: str | Mapping[str, Any], value: Any = None) -> "HierarchicalModel":
        """A new model with the part at ``path`` replaced by ``value`` (or a dict {path: value})."""
        if isinstance(path, Mapping):
            model = self
            for p, v in path.items():
                model = model.replace(p, v)
            return model
        for p, _, put, _ in self._part_entries():
            if p == path:
                return self._rebuilt([(put, value)])
        raise KeyError(f"no part {path!r}; see model.parts() for the paths")

    # -- parameters: the numeric parts as data -----------------------------------------------------------------
    def parameters(self) -> dict[str, jax.Array]:
        """The numeric parts as a pytree: ``{path: array}``, float32 (``"<link>/noise_seed"``: int32).

        The paths are those of :meth:`parts` whose value is a number lesions change: every precision
        (``"<level>/precision/<var>"``, ``"<level>/initial/<var>/precision"``, ``"<link>/precision"``,
        ``"<link>/prediction/precision"``), every table (``"<level>/A|B|D/<var>"``, ``"<level>/policy/<a>/probs"``),
        the preferences ``"<level>/C/<m>"`` and each link's message ``"<link>/gain"`` and ``"<link>/noise"``,
        plus ``"<link>/noise_seed"`` (the seed of its noise, which :func:`aihgm.lesions.noise` draws; not a part).
        Everything else is *structure*, static under ``jit``: levels, factors and their shapes, periods, parents,
        the weights and offsets of linear-Gaussian conditionals, mean functions, components, descending maps, and
        each link's ``delay`` (a conduction delay is a line of ticks -- a shape).
        :meth:`with_parameters` puts them back; ``jax.vmap`` over a stacked batch of them sweeps a dose.
        """
        out = {p: jnp.asarray(get(), FLOAT) for p, get, _, numeric in self._part_entries() if numeric}
        for link in self.links:
            out[f"{link.name}/noise_seed"] = jnp.asarray(link.noise_seed, jnp.int32)
        return out

    def with_parameters(self, params: Mapping[str, Any]) -> "HierarchicalModel":
        """This model with the numeric parts in ``params`` (any subset of :meth:`parameters`; values may be JAX
        tracers) put in place of its own, its structure unchanged; validated once (values only when concrete)."""
        puts = {p: put for p, _, put, numeric in self._part_entries() if numeric}
        seeds = {f"{k.name}/noise_seed": j for j, k in enumerate(self.links)}
        todo = []
        for p, v in params.items():
            if p in puts:
                todo.append((puts[p], v))
            elif p in seeds:
                todo.append((lambda ls, ks, v, j=seeds[p]: ks.__setitem__(j, dataclasses.replace(ks[j], noise_seed=v)), v))
            else:
                raise KeyError(f"no parameter {p!r}; see model.parameters() for the paths")
        return self._rebuilt(todo)

    def parameter_count(self, name: str | None = None) -> int:
        """Number of scalar numeric parameters (tables, weights, precisions) of one level or of the links."""
        total = 0
        if name is None:
            conds = [k.conditional for k in self.links if isinstance(k, Ascending)]
        else:
            lv = self.level(name)
            conds = [c for role in _ROLES for c in getattr(lv, role).values()]
        for c in conds:
            for arr in c.arrays().values():
                total += int(np.size(arr))
        return total

    # -- convenience -----------------------------------------------------------------------------------------
    def summary(self, dt: float | None = None) -> str:
        from aihgm.model.summary import summary

        return summary(self, dt)

    def to_dot(self) -> str:
        from aihgm.model.diagram import to_dot

        return to_dot(self)

    def to_mermaid(self) -> str:
        from aihgm.model.diagram import to_mermaid

        return to_mermaid(self)

    def __repr__(self) -> str:
        return f"HierarchicalModel(levels={list(self.level_names)}, periods={list(self.periods)}, links={[k.name for k in self.links]})"


def model_parameters(model: HierarchicalModel) -> dict[str, jax.Array]:
    """``model.parameters()``: the numeric parts (data) of a model, ``{path: array}``."""
    return model.parameters()


def stack_parameters(items: Sequence[HierarchicalModel | Mapping[str, Any]]) -> dict[str, jax.Array]:
    """A batch of parameter pytrees (from models of one structure, or dicts with the same keys) stacked on a new
    leading axis, for ``jax.vmap``: ``stack_parameters([scale(model, path, v) for v in values])``."""
    trees = [p.parameters() if isinstance(p, HierarchicalModel) else dict(p) for p in items]
    if not trees:
        raise ValueError("stack_parameters: nothing to stack")
    return jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *trees)
