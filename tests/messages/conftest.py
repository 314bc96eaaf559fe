"""Shared helpers: small random categorical models in pymdp layouts (float32)."""

from __future__ import annotations

import numpy as np
import pytest

NUM_STATES = [3, 2, 4]
NUM_CONTROLS = [3, 1, 2]
NUM_OBS = [4, 3, 5]
A_DEPS = [[0], [2, 0], [1, 2]]
B_DEPS = [[0], [0, 1], [2, 1]]


def normalised(rng: np.random.Generator, shape, concentration: float = 1.0) -> np.ndarray:
    x = rng.gamma(concentration, size=shape).astype(np.float64) + 1e-3
    return (x / x.sum(axis=0, keepdims=True)).astype(np.float32)


def random_model(seed: int, num_states=NUM_STATES, num_controls=NUM_CONTROLS, num_obs=NUM_OBS,
                 A_deps=A_DEPS, B_deps=B_DEPS) -> dict:
    """A, B, C, D, pA, pB of a random model with the given dependency lists (no batch axis)."""
    rng = np.random.default_rng(seed)
    A = [normalised(rng, (no,) + tuple(num_states[f] for f in deps), 0.7) for no, deps in zip(num_obs, A_deps)]
    B = [normalised(rng, (num_states[f],) + tuple(num_states[d] for d in deps) + (num_controls[f],), 0.7)
         for f, deps in enumerate(B_deps)]
    C = [rng.normal(size=no).astype(np.float32) for no in num_obs]
    D = [normalised(rng, (n,)) for n in num_states]
    pA = [(a * 4.0 + rng.uniform(0.1, 1.0, size=a.shape)).astype(np.float32) for a in A]
    pB = [(b * 4.0 + rng.uniform(0.1, 1.0, size=b.shape)).astype(np.float32) for b in B]
    return dict(A=A, B=B, C=C, D=D, pA=pA, pB=pB, A_dependencies=A_deps, B_dependencies=B_deps,
                num_states=list(num_states), num_controls=list(num_controls), num_obs=list(num_obs))


@pytest.fixture
def model():
    return random_model(0)
