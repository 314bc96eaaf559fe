"""Conditional distributions p(child | named parents): the building blocks of every level.

Every transition, likelihood, policy prior, initial prior and ascending message of a model is one of these
small, immutable objects. A conditional names its parents (variables in the scope its role allows, see
``aihgm.model.hierarchy``) and turns their values into a NumPyro distribution over the child:

- :class:`Table` -- a categorical child given categorical parents, a pymdp-style tensor
  ``P[child, parent_1, ..., parent_k]`` whose columns sum to one over axis 0 (A, B, D and categorical policies).
- :class:`LinearGaussian` -- ``x = b + sum_j W_j u_j + eps, eps ~ N(0, Pi^{-1})``; a categorical parent u_j
  enters one-hot, i.e. it selects the column ``W_j[:, u_j]`` (a set point chosen by a discrete context).
- :class:`Gaussian` -- ``x ~ N(f(parents), Pi^{-1})`` with a nonlinear mean function ``f``.
- :class:`FromCallable` -- any callable ``fn(inputs) -> numpyro.distributions.Distribution``.

The precision Pi may be a scalar (isotropic), a vector (diagonal) or a symmetric positive definite matrix.
All ``distribution`` methods are pure and jit-able; ``check`` validates shapes and values eagerly (values are
only checked when they are concrete, so a precision may be a traced ``numpyro.param``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import numpyro.distributions as dist

from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical, Continuous


def concrete(x: Any) -> np.ndarray | None:
    """``x`` as a NumPy array, or ``None`` when it is a JAX tracer (inside jit/grad/SVI)."""
    try:
        return np.asarray(x, dtype=float)
    except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError, TypeError):
        return None


def gaussian(mean: jax.Array, precision: Any) -> dist.Distribution:
    """N(mean, precision^{-1}) as an event of shape ``mean.shape``; precision scalar, vector or matrix."""
    precision = jnp.asarray(precision, dtype=jnp.result_type(float))
    mean = jnp.asarray(mean, dtype=jnp.result_type(float))
    if precision.ndim == 2:
        return dist.MultivariateNormal(mean, precision_matrix=precision)
    scale = jnp.broadcast_to(precision, mean.shape) ** -0.5
    return dist.Normal(mean, scale).to_event(1)


def check_precision(precision: Any, dim: int, where: str) -> None:
    """Raise unless ``precision`` is a positive scalar, a positive (dim,) vector or an SPD (dim, dim) matrix."""
    shape = tuple(np.shape(precision))
    if shape not in ((), (dim,), (dim, dim)):
        raise ModelSpecificationError(
            f"{where}: precision has shape {shape}; expected (), ({dim},) or ({dim}, {dim})"
        )
    value = concrete(precision)
    if value is None:
        return
    if not np.all(np.isfinite(value)):
        raise ModelSpecificationError(f"{where}: precision must be finite, got {value}")
    if value.ndim < 2:
        if np.any(value <= 0):
            raise ModelSpecificationError(f"{where}: precision must be positive, got {value}")
    else:
        if not np.allclose(value, value.T, atol=1e-8):
            raise ModelSpecificationError(f"{where}: precision matrix must be symmetric")
        smallest = float(np.linalg.eigvalsh(value).min())
        if smallest <= 0:
            raise ModelSpecificationError(
                f"{where}: precision matrix must be positive definite (smallest eigenvalue {smallest:.3g})"
            )


#: Tolerance on the column sums of every probability table (A, B, D, categorical policies and pymdp-style tensors):
#: |sum - 1| <= 1e-5, pymdp's own ``jnp.isclose`` test (rtol 1e-5), so a table one library accepts the other
#: accepts too. Rounding a column of n values, normalised in float64, to float32 moves its sum by about
#: sqrt(n) * 6e-8 -- far inside; a hand-typed 0.333 / 0.333 / 0.333 (sum 0.999) is outside.
NORMALISATION_ATOL = 1e-5


def check_normalised(probs: Any, axis: int, where: str, over: str, error: type[Exception] = ModelSpecificationError) -> None:
    """Raise ``error`` (naming ``where``) unless ``probs`` is finite, non-negative and sums to one over ``axis``
    within :data:`NORMALISATION_ATOL`. ``over`` names that axis in the message. Skipped when ``probs`` is traced."""
    value = concrete(probs)
    if value is None:
        return
    if not np.all(np.isfinite(value)) or np.any(value < 0):
        raise error(f"{where}: probabilities must be finite and non-negative")
    sums = value.sum(axis=axis)
    if not np.all(np.abs(sums - 1.0) <= NORMALISATION_ATOL):
        worst = float(sums.flat[np.argmax(np.abs(sums - 1.0))])
        raise error(
            f"{where}: probabilities must sum to one over {over}; a column sums to {worst:.6g} "
            f"(column sums in [{sums.min():.6g}, {sums.max():.6g}], tolerance {NORMALISATION_ATOL:g})"
        )


def _spec_struct(spec) -> jax.ShapeDtypeStruct:
    return jax.ShapeDtypeStruct(spec.shape, spec.dtype)


def _parent_specs(parents, scope: Mapping[str, Any], where: str) -> dict:
    missing = [p for p in parents if p not in scope]
    if missing:
        raise ModelSpecificationError(
            f"{where}: depends on {missing[0]!r}, which is not in its scope; "
            f"allowed here: {sorted(scope) if scope else 'nothing'}"
        )
    return {p: scope[p] for p in parents}


class Conditional:
    """Base class: a conditional distribution of one child variable given named parents."""

    #: names of the parents, or ``None`` for "everything in scope" (resolved by :meth:`bind`)
    parents: tuple[str, ...] | None = None

    def distribution(self, inputs: Mapping[str, jax.Array]) -> dist.Distribution:
        raise NotImplementedError

    def bind(self, groups: Mapping[str, tuple[str, ...]]) -> "Conditional":
        """Resolve ``parents=None`` to every name in scope (``groups`` maps a kind of variable to names)."""
        if self.parents is None:
            return dataclasses.replace(self, parents=tuple(n for names in groups.values() for n in names))
        return self

    def check(self, where: str, child, scope: Mapping[str, Any]) -> None:
        raise NotImplementedError

    def resolve(self, child) -> "Conditional":
        """This conditional with shorthand parameters spelled out for ``child`` (after :meth:`check`)."""
        return self

    def arrays(self) -> dict[str, Any]:
        """The numeric parameters, by name (used for parameter counts and named parts)."""
        return {}

    @property
    def precision_value(self):
        return getattr(self, "precision", None)


def _check_callable_output(where, child, parents, scope, fn_sample):
    structs = {p: _spec_struct(scope[p]) for p in parents}
    try:
        out = jax.eval_shape(fn_sample, structs)
    except KeyError as err:
        raise ModelSpecificationError(
            f"{where}: uses {err.args[0]!r}, which it does not declare or its level does not provide "
            f"(available: {sorted(parents)})"
        ) from None
    if tuple(out.shape) != tuple(child.shape):
        raise ModelSpecificationError(
            f"{where}: produces values of shape {tuple(out.shape)}; '{child.name}' has shape {child.shape}"
        )


@dataclasses.dataclass(frozen=True)
class Table(Conditional):
    """p(child = i | parents = j, k, ...) = probs[i, j, k, ..., u] (pymdp layout).

    ``dependencies`` are the categorical parents, in the order of axes 1..k; ``control`` (optional) is one
    more categorical parent on the last axis -- the n_controls axis of a pymdp B tensor. Columns must sum to
    one over axis 0. Used for A (likelihood), B (transition), D (initial prior, no parents) and categorical
    policy priors (Friston et al. 2017; pymdp conventions).
    """

    probs: Any
    dependencies: tuple[str, ...] = ()
    control: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "dependencies", tuple(self.dependencies))

    @property
    def parents(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.dependencies + ((self.control,) if self.control is not None else ())

    def bind(self, groups):
        return self

    def distribution(self, inputs):
        probs = jnp.asarray(self.probs)
        index = tuple(jnp.asarray(inputs[p], dtype=jnp.int32) for p in self.parents)
        return dist.Categorical(probs=probs[(slice(None),) + index])

    def check(self, where, child, scope):
        specs = _parent_specs(self.parents, scope, where)
        if not isinstance(child, Categorical):
            raise ModelSpecificationError(f"{where}: a probability table needs a categorical '{child.name}'")
        for name, spec in specs.items():
            if not isinstance(spec, Categorical):
                raise ModelSpecificationError(f"{where}: table parent '{name}' must be categorical")
        expected = (child.n,) + tuple(spec.n for spec in specs.values())
        shape = tuple(np.shape(self.probs))
        if shape != expected:
            raise ModelSpecificationError(
                f"{where}: table has shape {shape}; expected {expected} = ('{child.name}', "
                + ", ".join(f"'{p}'" for p in self.parents) + ")"
            )
        check_normalised(self.probs, 0, where, f"axis 0 ('{child.name}')")

    def arrays(self):
        return {"probs": self.probs}


@dataclasses.dataclass(frozen=True)
class LinearGaussian(Conditional):
    """x = offset + sum_j W_j u_j + eps, eps ~ N(0, precision^{-1}).

    ``weights`` maps parent names to matrices of shape (dim, parent_dim); a categorical parent with n values
    takes a (dim, n) matrix and contributes the column W[:, u] (its one-hot embedding). With no weights this
    is a Gaussian prior N(offset, precision^{-1}). ``offset`` is a (dim,) vector or a scalar, which the model
    broadcasts to (dim,) when it binds the conditional to its variable.
    """

    weights: Mapping[str, Any]
    precision: Any
    offset: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "weights", dict(self.weights))

    @property
    def parents(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(self.weights)

    def bind(self, groups):
        return self

    def mean(self, inputs):
        total = 0.0 if self.offset is None else jnp.asarray(self.offset, dtype=float)
        for name, w in self.weights.items():
            w = jnp.asarray(w, dtype=float)
            u = jnp.asarray(inputs[name])
            total = total + (w[:, u] if jnp.issubdtype(u.dtype, jnp.integer) else w @ u)
        return total

    def distribution(self, inputs):
        return gaussian(self.mean(inputs), self.precision)

    def check(self, where, child, scope):
        specs = _parent_specs(self.parents, scope, where)
        if not isinstance(child, Continuous):
            raise ModelSpecificationError(f"{where}: a Gaussian needs a continuous '{child.name}'")
        for name, spec in specs.items():
            expected = (child.dim, spec.size)
            if tuple(np.shape(self.weights[name])) != expected:
                raise ModelSpecificationError(
                    f"{where}: weight for '{name}' has shape {tuple(np.shape(self.weights[name]))}; expected {expected}"
                )
        if self.offset is not None and tuple(np.shape(self.offset)) not in ((), (child.dim,)):
            raise ModelSpecificationError(
                f"{where}: offset has shape {tuple(np.shape(self.offset))}; expected ({child.dim},)"
            )
        check_precision(self.precision, child.dim, where)

    def resolve(self, child):
        """A scalar offset (mean) is shorthand for the same value on every one of the child's ``dim`` axes."""
        if self.offset is None or np.ndim(self.offset) != 0:
            return self
        value = concrete(self.offset)
        offset = np.full(child.dim, float(value)) if value is not None else jnp.broadcast_to(self.offset, (child.dim,))
        return dataclasses.replace(self, offset=offset)

    def arrays(self):
        out = {f"weight/{k}": v for k, v in self.weights.items()}
        if self.offset is not None:
            out["offset"] = self.offset
        out["precision"] = self.precision
        return out


@dataclasses.dataclass(frozen=True)
class Gaussian(Conditional):
    """x ~ N(mean(inputs), precision^{-1}) with a (nonlinear, jit-able) mean function of the parents."""

    mean: Callable[[Mapping[str, jax.Array]], jax.Array]
    precision: Any
    parents: tuple[str, ...] | None = None

    def distribution(self, inputs):
        return gaussian(self.mean(dict(inputs)), self.precision)

    def check(self, where, child, scope):
        if not isinstance(child, Continuous):
            raise ModelSpecificationError(f"{where}: a Gaussian needs a continuous '{child.name}'")
        _parent_specs(self.parents, scope, where)
        check_precision(self.precision, child.dim, where)
        _check_callable_output(where, child, self.parents, scope, lambda x: jnp.asarray(self.mean(x), float))

    def arrays(self):
        return {"precision": self.precision}


@dataclasses.dataclass(frozen=True)
class FromCallable(Conditional):
    """Any callable ``fn(inputs: dict) -> numpyro Distribution`` over the child."""

    fn: Callable[[Mapping[str, jax.Array]], dist.Distribution]
    parents: tuple[str, ...] | None = None

    def distribution(self, inputs):
        return self.fn(dict(inputs))

    def check(self, where, child, scope):
        _parent_specs(self.parents, scope, where)
        key = jax.random.PRNGKey(0)
        _check_callable_output(where, child, self.parents, scope, lambda x: self.fn(x).sample(key))


def as_conditional(obj: Any, where: str) -> Conditional:
    """Accept a Conditional, or wrap a plain callable returning a distribution."""
    if isinstance(obj, Conditional):
        return obj
    if callable(obj):
        return FromCallable(obj)
    raise ModelSpecificationError(f"{where}: expected a conditional distribution or a callable, got {obj!r}")
