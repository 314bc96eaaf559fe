"""The one exception a malformed model raises."""

from __future__ import annotations


class ModelSpecificationError(ValueError):
    """A hierarchical generative model was declared inconsistently.

    Every message names the level and the factor (state factor, action factor, modality or link) at fault, so
    that a user of a three-level model with dozens of factors can find the culprit without a debugger.
    """
