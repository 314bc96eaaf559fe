"""Messages between adjacent levels: descending context and ascending evidence.

- :class:`Descending` (level n+1 -> level n): the context of level n at its tick t is
  c^n_t = g(a^{n+1}_{floor(t / period_{n+1})}), i.e. the action of the level above (mapped by ``fn``, identity by
  default), held constant for the upper level's whole period -- the seed's identity transition between updates.
  It is deterministic; its path is ``"<upper>-><lower>"`` (e.g. ``"stability->joint"``).
- :class:`Ascending` (level n -> level n+1): a declared summary of level n's state is an observation of level
  n+1: o^{n+1}_k ~ p(o | s^n_{k * period_{n+1}}), a conditional over the lower level's states at the tick both
  levels share (after the lower level's update). The target level must list the modality in ``sees``.
  Its path is ``"<lower>-><upper>"``; its precision ``"<lower>-><upper>/precision"``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

from aihgm.model.conditionals import Conditional, as_conditional
from aihgm.model.factors import Categorical, Continuous


@dataclasses.dataclass(frozen=True)
class Descending:
    """Context of ``target`` = ``fn(actions of source)`` (a dict), held over source's period.

    ``fn=None`` is the identity: the context entries are the source's action factors, under their names.
    With ``fn``, ``outputs`` declares the factors it returns (a dict keyed by their names).
    """

    source: str
    target: str
    fn: Callable[[dict], dict] | None = None
    outputs: Sequence[Categorical | Continuous] | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if self.name is None:
            object.__setattr__(self, "name", f"{self.source}->{self.target}")
        if self.outputs is not None:
            object.__setattr__(self, "outputs", tuple(self.outputs))

    def __call__(self, actions: dict) -> dict:
        if self.fn is None:
            return dict(actions)
        return dict(self.fn(dict(actions)))


@dataclasses.dataclass(frozen=True)
class Ascending:
    """Modality ``modality`` of ``target`` ~ ``conditional``(states of ``source``)."""

    source: str
    target: str
    modality: str
    conditional: Any
    name: str | None = None

    def __post_init__(self) -> None:
        if self.name is None:
            object.__setattr__(self, "name", f"{self.source}->{self.target}")
        object.__setattr__(self, "conditional", as_conditional(self.conditional, f"link '{self.name}'"))

    @property
    def precision(self) -> Any:
        return getattr(self.conditional, "precision", None)
