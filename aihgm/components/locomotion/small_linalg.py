"""The walker's small dense linear algebra, at 25 Hz: 6- to 18-unknown solves, 3-unknown least squares, 3-vector
cross products.

The solves call LAPACK directly through SciPy's wrappers: the same routines as NumPy's (``gesv`` for
:func:`numpy.linalg.solve`, ``gelsd`` for :func:`numpy.linalg.lstsq` with its default cut-off ε·max(m, n)), giving
the same results bit for bit, without NumPy's 15–40 µs of checks and dispatch per call (measured: 17 → 3 µs for a
6×6 solve, 48 → 10 µs for a 6×3 least-squares problem).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack


def cross3(a, b) -> np.ndarray:
    """a × b of two 3-vectors (the arithmetic of ``np.cross``, without its 60 µs of wrapper per call)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for a square, non-singular A (LU with partial pivoting, LAPACK ``dgesv``)."""
    _, _, x, info = lapack.dgesv(A, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (dgesv info {info})" if info > 0 else f"dgesv argument {-info}")
    return x


_lwork: dict[tuple[int, int], tuple[int, int]] = {}
_EPS = np.finfo(float).eps


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares x of A x ≈ b, b a vector (SVD, LAPACK ``dgelsd``, singular values below
    ε·max(m, n)·σ_max dropped: NumPy's ``lstsq(A, b, rcond=None)[0]``)."""
    m, n = A.shape
    if b.shape != (m,):
        raise ValueError(f"lstsq: b must have shape ({m},), got {b.shape}")
    cond = _EPS * max(m, n)
    if (m, n) not in _lwork:
        work, iwork, _ = lapack.dgelsd_lwork(m, n, 1, cond)
        _lwork[m, n] = int(work), int(iwork)
    rhs = b if m >= n else np.concatenate([b, np.zeros(n - m)])
    x, _, _, info = lapack.dgelsd(A, rhs, *_lwork[m, n], cond)
    if info != 0:
        raise np.linalg.LinAlgError(f"SVD did not converge (dgelsd info {info})")
    return x[:n]


def as_index(idx):
    """A slice for an index array of consecutive integers (indexing by it reads and writes the same elements, as a
    view rather than a copy, without the fancy index's few µs), else the array itself."""
    idx = np.asarray(idx)
    if idx.ndim == 1 and len(idx) and (np.diff(idx) == 1).all():
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx
