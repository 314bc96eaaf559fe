"""Messages between adjacent levels: descending context and ascending evidence.

- :class:`Descending` (level n+1 -> level n): the context of level n at its tick t is
  c^n_t = g(a^{n+1}_{floor(t / period_{n+1})}), i.e. the action of the level above (mapped by ``fn``, identity by
  default), held constant for the upper level's whole period -- the seed's identity transition between updates.
  It is deterministic; its path is ``"<upper>-><lower>"`` (e.g. ``"stability->joint"``).
- :class:`Ascending` (level n -> level n+1): a declared summary of level n's state is an observation of level
  n+1: o^{n+1}_k ~ p(o | s^n_{k * period_{n+1}}), a conditional over the lower level's states at the tick both
  levels share (after the lower level's update). The target level must list the modality in ``sees``.
  Its path is ``"<lower>-><upper>"``; its precision ``"<lower>-><upper>/precision"``.

Under inversion (:mod:`aihgm.messages.hierarchy`) a link is a *message*. Three fields describe the message and
leave the joint density untouched (they are what :mod:`aihgm.lesions` changes):

- ``gain`` (default 1, finite and >= 0): a Gaussian message's precision is multiplied by it and a categorical
  message is tempered (its log probabilities are multiplied by it); ``gain = 0`` cuts the message (it carries no
  information). A negative gain is rejected: it would make a precision negative (no Gaussian) and turn a
  categorical message into evidence for what it argues against -- not a weakening of the message but an
  inversion that no lesion of a pathway describes;
- ``noise`` (finite, >= 0) and ``noise_seed``: Gaussian noise of standard deviation ``noise`` added to the message
  at every tick (to its log probabilities for a categorical one), from a key derived from ``noise_seed`` and the
  tick;
- ``delay`` (seconds, finite, >= 0): a conduction delay -- the message arrives ``delay`` seconds after it was sent
  (the robot's runner, :mod:`aihgm.robot.runner`, holds it in a line of that many fast ticks);
- ``prediction`` (ascending only, optional): the upper level's prediction of the summary,
  p(o^{n+1}_m | s^{n+1}) -- a conditional over the *upper* level's states (e.g. the set point each value of a
  discrete context predicts, the eta_c of SPM's hybrid models; Friston, Parr & de Vries 2017). Through it the
  ascending message is evidence for the upper level's states; its path is ``"<lower>-><upper>/prediction"`` and
  its precision ``"<lower>-><upper>/prediction/precision"``. Without it the summary is only an observation
  that the upper level's transitions may read (the o^{n+1}_{k-1} in their scope).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from aihgm.model.conditionals import Conditional, as_conditional, concrete
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical, Continuous


def _check_message(link) -> None:
    """``gain`` and ``noise`` (a standard deviation) are finite non-negative scalars (checked when concrete)."""
    for field in ("gain", "noise", "delay"):
        value = getattr(link, field)
        if np.ndim(value) != 0:
            raise ModelSpecificationError(f"link '{link.name}': {field} must be a scalar, got shape {np.shape(value)}")
        v = concrete(value)
        if v is not None and not (np.isfinite(v) and v >= 0):
            what = {"noise": "the standard deviation of the noise", "gain": "the message's gain",
                    "delay": "a conduction delay in seconds"}[field]
            raise ModelSpecificationError(
                f"link '{link.name}': {field} ({what}) must be finite and >= 0, got {float(v)!r}"
            )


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
    gain: float = 1.0
    noise: float = 0.0
    noise_seed: int = 0
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.name is None:
            object.__setattr__(self, "name", f"{self.source}->{self.target}")
        if self.outputs is not None:
            object.__setattr__(self, "outputs", tuple(self.outputs))
        _check_message(self)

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
    prediction: Any = None
    gain: float = 1.0
    noise: float = 0.0
    noise_seed: int = 0
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.name is None:
            object.__setattr__(self, "name", f"{self.source}->{self.target}")
        object.__setattr__(self, "conditional", as_conditional(self.conditional, f"link '{self.name}'"))
        if self.prediction is not None:
            object.__setattr__(self, "prediction", as_conditional(self.prediction, f"link '{self.name}', prediction"))
        _check_message(self)

    @property
    def precision(self) -> Any:
        return getattr(self.conditional, "precision", None)
