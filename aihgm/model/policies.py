"""Policy priors p(a_t | s_t, c_t): where a component (controller, network, planner) lives.

The scope of a policy prior at tick t: the level's current states s_t and the descending context c_t.
(The seed writes p(a_t | s_{t-1}); we condition on the state after the tick's transition, as DESIGN.md's
p(a | s) and pymdp do, so that a_t acts on s_{t+1}.)

- :class:`ComponentPolicy` -- any object with ``__call__(belief, context) -> action`` (a PD reflex, an MPC, an
  amortised network) as a Gaussian around its output with a declared precision:
  a_t ~ N(component(belief_t, context_t), Pi^{-1}). A deterministic controller is the limit Pi -> infinity;
  Pi is addressable as ``"<level>/precision/<action>"`` and the component as ``"<level>/component/<action>"``.
  In the generative model the "belief" handed to the component is the dict of the level's (true) states; under
  inversion it is the posterior mean.
- :func:`CategoricalPolicy` -- a table p(a = i | s_deps) (e.g. a softmax of Q-values or of -G, computed
  offline), columns normalised over axis 0.
- :class:`~aihgm.model.conditionals.Gaussian` or any callable returning a NumPyro distribution.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp

from aihgm.model.conditionals import (
    Conditional,
    _check_callable_output,
    _parent_specs,
    check_precision,
    gaussian,
)
from aihgm.model.conditionals import Gaussian, Table
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Continuous

__all__ = ["ComponentPolicy", "CategoricalPolicy", "Gaussian", "HostComponent", "HostPolicy"]


def CategoricalPolicy(probs: Any, dependencies: Sequence[str] = ()) -> Table:  # noqa: N802
    """probs[a, s[dependencies...]] = p(a | s)."""
    return Table(probs, tuple(dependencies))


@dataclasses.dataclass(frozen=True)
class ComponentPolicy(Conditional):
    """a ~ N(component(belief, context), precision^{-1}).

    ``belief`` and ``context`` name the state factors and context entries handed to the component (default:
    all of the level's states and all of its context). The component must be jit-able in JAX.
    """

    component: Any
    precision: Any
    belief: tuple[str, ...] | None = None
    context: tuple[str, ...] | None = None

    @property
    def parents(self) -> tuple[str, ...] | None:  # type: ignore[override]
        if self.belief is None or self.context is None:
            return None
        return tuple(self.belief) + tuple(self.context)

    def bind(self, groups):
        belief = tuple(groups.get("states", ())) if self.belief is None else tuple(self.belief)
        context = tuple(groups.get("context", ())) if self.context is None else tuple(self.context)
        return dataclasses.replace(self, belief=belief, context=context)

    def mean(self, inputs):
        belief = {k: inputs[k] for k in self.belief}
        context = {k: inputs[k] for k in self.context}
        return jnp.asarray(self.component(belief, context), dtype=jnp.result_type(float))

    def distribution(self, inputs):
        return gaussian(self.mean(inputs), self.precision)

    def check(self, where, child, scope):
        if not isinstance(child, Continuous):
            raise ModelSpecificationError(f"{where}: a component policy needs a continuous action '{child.name}'")
        if not callable(self.component):
            raise ModelSpecificationError(f"{where}: component {self.component!r} is not callable")
        _parent_specs(self.parents, scope, where)
        check_precision(self.precision, child.dim, where)
        _check_callable_output(where, child, self.parents, scope, self.mean)

    def arrays(self):
        out = {"precision": self.precision}
        params = getattr(self.component, "params", None)
        if params is not None:
            for i, leaf in enumerate(jax.tree_util.tree_leaves(params)):
                out[f"component/{i}"] = leaf
        return out


@dataclasses.dataclass(frozen=True)
class HostComponent:
    """The declaration of a host-side component: a controller that is not JAX (a walker, an MPC, Pinocchio IK).

    ``name`` names it, ``reads`` lists the variables it reads (the level's states, modalities and context) and
    ``doc`` says what it outputs. The object that computes it is built by whoever runs the model on the host
    (:mod:`aihgm.robot.runner`), which checks its outputs against the level's declared action.
    """

    name: str
    reads: tuple[str, ...] = ()
    doc: str = ""

    def __call__(self, belief, context):
        raise ModelSpecificationError(
            f"component '{self.name}' runs on the host (aihgm.robot.runner), not under jit: it has no JAX form")


@dataclasses.dataclass(frozen=True)
class HostPolicy(ComponentPolicy):
    """A policy prior whose component runs on the host: a ~ N(component(belief, context), precision^{-1}).

    Declared like :class:`ComponentPolicy` (its component and precision are named parts, so lesions reach it), but
    its output is checked by shape only: the component need not be jit-able, and message passing under jit
    (:class:`~aihgm.messages.HierarchicalAgent`) cannot evaluate it.
    """

    def bind(self, groups):
        return dataclasses.replace(self, belief=tuple(groups.get("states", ())), context=tuple(groups.get("context", ())))

    def check(self, where, child, scope):
        if not isinstance(child, Continuous):
            raise ModelSpecificationError(f"{where}: a host policy needs a continuous action '{child.name}'")
        check_precision(self.precision, child.dim, where)
