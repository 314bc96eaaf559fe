"""State factors, action factors and observation modalities: the random variables of a level.

A variable is either categorical, taking values in {0, ..., n-1} (an int32 scalar; optional labels name the
values, as in pymdp), or continuous, taking values in R^dim (a float vector of shape ``(dim,)``). The same two
classes describe hidden state factors s^n_f, action (control) factors a^n_u and observation modalities o^n_m.
"""

from __future__ import annotations

import dataclasses
import numbers

import jax.numpy as jnp

from aihgm.model.errors import ModelSpecificationError


def _check_name(name: object) -> None:
    if not isinstance(name, str) or not name or any(c in name for c in "/[]>") :
        raise ModelSpecificationError(
            f"factor name {name!r}: names must be non-empty strings without '/', '[', ']' or '>' "
            "(these separate the parts of a path such as 'joint/precision/proprioception')"
        )


def _check_size(name: str, what: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) <= 0:
        raise ModelSpecificationError(f"factor '{name}': {what} must be a positive integer, got {value!r}")
    return int(value)


@dataclasses.dataclass(frozen=True)
class Categorical:
    """A categorical variable with ``n`` values (optionally labelled)."""

    name: str
    n: int
    labels: tuple[str, ...] | None = None

    kind = "categorical"

    def __post_init__(self) -> None:
        _check_name(self.name)
        object.__setattr__(self, "n", _check_size(self.name, "the number of values n", self.n))
        if self.labels is not None:
            labels = tuple(str(label) for label in self.labels)
            if len(labels) != self.n:
                raise ModelSpecificationError(
                    f"factor '{self.name}': {len(labels)} labels given for n={self.n} values"
                )
            object.__setattr__(self, "labels", labels)

    @property
    def shape(self) -> tuple[int, ...]:
        return ()

    @property
    def dtype(self):
        return jnp.int32

    @property
    def size(self) -> int:
        """Number of values (categorical) -- the length of a belief vector over this factor."""
        return self.n

    def describe(self) -> str:
        return f"{self.name}: categorical({self.n})"


@dataclasses.dataclass(frozen=True)
class Continuous:
    """A continuous variable in R^dim."""

    name: str
    dim: int

    kind = "continuous"

    def __post_init__(self) -> None:
        _check_name(self.name)
        object.__setattr__(self, "dim", _check_size(self.name, "the dimension dim", self.dim))

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.dim,)

    @property
    def dtype(self):
        return jnp.float32

    @property
    def size(self) -> int:
        return self.dim

    def describe(self) -> str:
        return f"{self.name}: R^{self.dim}"


Factor = Categorical | Continuous


def is_factor(obj: object) -> bool:
    return isinstance(obj, (Categorical, Continuous))
