"""Small tensor helpers shared by the categorical message-passing modules.

Layouts follow pymdp (Heins et al. 2022), without a batch axis:

- ``A[m]``: ``(num_obs[m], *num_states[A_dependencies[m]])``, columns sum to one over axis 0;
- ``B[f]``: ``(num_states[f], *num_states[B_dependencies[f]], num_controls[f])``, sums to one over axis 0;
- ``qs[f]``, ``D[f]``: ``(num_states[f],)``; ``C[m]``: ``(num_obs[m],)`` or ``(policy_len, num_obs[m])``.
"""

from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.model.conditionals import check_normalised

#: Floor used inside logarithms (float64 machine epsilon, as in pymdp and SPM).
MINVAL = float(np.finfo(np.float64).eps)

_LETTERS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"


def letter(i: int) -> str:
    """Einsum subscript number ``i`` (52 available)."""
    if i >= len(_LETTERS):
        raise ValueError(f"too many tensor axes for einsum ({i + 1} > {len(_LETTERS)})")
    return _LETTERS[i]


def log_stable(x: jax.Array) -> jax.Array:
    """``log(max(x, MINVAL))``: the logarithm used throughout (zeros stay finite)."""
    return jnp.log(jnp.clip(x, min=MINVAL))


def xlogx(x: jax.Array) -> jax.Array:
    """``x log x`` with ``0 log 0 = 0``."""
    return jax.scipy.special.xlogy(x, jnp.clip(x, min=MINVAL))


def entropy(p: jax.Array) -> jax.Array:
    """Shannon entropy ``-sum p log p`` of a categorical vector (all axes summed)."""
    return -xlogx(p).sum()


def contract(tensor: jax.Array, vectors: Sequence[jax.Array], keep: Sequence[int] = ()) -> jax.Array:
    """Contract every axis of ``tensor`` not in ``keep`` with the matching vector.

    ``vectors`` has one entry per contracted axis, in axis order. The result keeps the axes ``keep`` in order.
    This is ``spm_dot`` / pymdp's ``factor_dot``. (One einsum: measured faster under ``vmap`` on CPU than
    broadcast-multiply-and-sum, see :func:`expect`.)
    """
    keep = tuple(keep)
    axes = [i for i in range(tensor.ndim) if i not in keep]
    if len(axes) != len(vectors):
        raise ValueError(f"contract: {len(vectors)} vectors for {len(axes)} contracted axes of a {tensor.ndim}-d tensor")
    sub = "".join(letter(i) for i in range(tensor.ndim))
    ins = [sub] + [letter(i) for i in axes]
    out = "".join(letter(i) for i in keep)
    return jnp.einsum(",".join(ins) + "->" + out, tensor, *vectors)


def expect(tensor: jax.Array, vectors: dict, lead: int = 0) -> jax.Array:
    """Sum ``tensor * v_0 * v_1 ...`` over the axes ``lead + k`` for each ``k -> v_k`` in ``vectors``.

    ``tensor`` has ``lead`` leading axes (time, ...) shared by every vector (each ``v_k`` has shape
    ``tensor.shape[:lead] + (tensor.shape[lead + k],)``). The other axes are kept in order.
    """
    x = tensor
    nd = tensor.ndim
    for k, v in vectors.items():
        shape = list(tensor.shape[:lead]) + [1] * (nd - lead)
        shape[lead + k] = tensor.shape[lead + k]
        x = x * v.reshape(shape)
    if not vectors:
        return x
    return x.sum(axis=tuple(lead + k for k in vectors))


def is_concrete(x) -> bool:
    """True where ``x`` holds values (not a tracer under jit / vmap)."""
    return not isinstance(x, jax.core.Tracer)


def check_indices(x, n: int, what: str) -> None:
    """Raise a ``ValueError`` naming ``what`` unless every integer in ``x`` lies in ``0..n-1``.

    Only concrete integer arrays are checked (a tracer under ``jit`` / ``vmap`` passes, as do distributions);
    out of range, ``jnp.take`` and ``one_hot`` would silently give NaN or an all-zero row.
    """
    if not is_concrete(x):
        return
    v = np.asarray(x)
    if not np.issubdtype(v.dtype, np.integer) or v.size == 0:
        return
    bad = v[(v < 0) | (v >= n)]
    if bad.size:
        raise ValueError(f"{what}: value {int(bad.flat[0])} is outside 0..{n - 1} ({n} outcomes)")


def default_A_dependencies(num_factors: int, num_modalities: int) -> list[list[int]]:
    """Every modality depends on every factor (pymdp's default)."""
    return [list(range(num_factors)) for _ in range(num_modalities)]


def default_B_dependencies(num_factors: int) -> list[list[int]]:
    """Every factor's transition depends on itself only (pymdp's default)."""
    return [[f] for f in range(num_factors)]


def num_states_from_B(B: Sequence, B_dependencies: Sequence[Sequence[int]], batch_axes: int = 0) -> list[int]:
    """Number of values of each factor, read from the self-dependency axis of ``B[f]``."""
    num_states = []
    for f, deps in enumerate(B_dependencies):
        if f not in deps:
            raise ValueError(f"B_dependencies[{f}] = {list(deps)} must contain factor {f} itself")
        num_states.append(int(B[f].shape[batch_axes + 1 + list(deps).index(f)]))
    return num_states


def check_model(
    A: Sequence,
    B: Sequence | None,
    A_dependencies: Sequence[Sequence[int]],
    B_dependencies: Sequence[Sequence[int]] | None,
    num_states: Sequence[int] | None = None,
    batch_axes: int = 0,
) -> list[int]:
    """Validate shapes against the dependency lists and normalisation of ``A`` and ``B``.

    Raises a ``ValueError`` that names the offending tensor. Normalisation is checked only on concrete arrays
    (not under ``jit``), by the model's own check (:func:`aihgm.model.conditionals.check_normalised`, one
    tolerance, :data:`~aihgm.model.conditionals.NORMALISATION_ATOL`). Returns ``num_states``.
    """
    if len(A_dependencies) != len(A):
        raise ValueError(f"A_dependencies has {len(A_dependencies)} entries but A has {len(A)} modalities")
    if B is not None:
        if B_dependencies is None or len(B_dependencies) != len(B):
            raise ValueError(f"B_dependencies must have one entry per factor of B ({len(B)})")
        if num_states is None:
            num_states = num_states_from_B(B, B_dependencies, batch_axes)
    if num_states is None:
        raise ValueError("num_states is needed when B is not given")
    nf = len(num_states)
    if B is not None:
        for f, deps in enumerate(B_dependencies):
            if any((not 0 <= d < nf) for d in deps):
                raise ValueError(f"B_dependencies[{f}] = {list(deps)} names a factor outside 0..{nf - 1}")
            want = (num_states[f],) + tuple(num_states[d] for d in deps)
            got = tuple(B[f].shape[batch_axes:-1])
            if got != want:
                raise ValueError(
                    f"B[{f}] has shape {tuple(B[f].shape[batch_axes:])}; B_dependencies[{f}] = {list(deps)} implies "
                    f"{want} + (num_controls,)"
                )
            check_normalised(B[f], batch_axes, f"B[{f}]", "the next-state axis", ValueError)
    for m, deps in enumerate(A_dependencies):
        if any((not 0 <= f < nf) for f in deps):
            raise ValueError(f"A_dependencies[{m}] = {list(deps)} names a factor outside 0..{nf - 1}")
        want = tuple(num_states[f] for f in deps)
        got = tuple(A[m].shape[batch_axes + 1:])
        if got != want:
            raise ValueError(
                f"A[{m}] has state axes {got} but A_dependencies[{m}] = {list(deps)} implies {want}"
            )
        check_normalised(A[m], batch_axes, f"A[{m}]", "the observation axis", ValueError)
    return list(num_states)
