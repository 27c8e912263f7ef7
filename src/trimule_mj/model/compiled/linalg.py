"""Fixed-size linear algebra for the compiled kernels: 3-vectors and 3 x 3 matrices.

Scalar loops that numba compiles to straight-line code. ``out`` never aliases an input unless
stated.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

JIT: dict[str, Any] = {"cache": True, "error_model": "numpy", "nogil": True}
"""Options of every compiled kernel: cached on disk, numpy's float semantics, no GIL."""


@njit(**JIT)
def mat_mul(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """out = A @ B."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(3):
            out[i, j] = a0 * B[0, j] + a1 * B[1, j] + a2 * B[2, j]


@njit(**JIT)
def skew_mul(v: np.ndarray, A: np.ndarray, out: np.ndarray) -> None:
    """out = [v x] A (column by column; out may alias A)."""
    for j in range(3):
        x, y, z = A[0, j], A[1, j], A[2, j]
        out[0, j] = v[1] * z - v[2] * y
        out[1, j] = v[2] * x - v[0] * z
        out[2, j] = v[0] * y - v[1] * x


@njit(**JIT)
def skew(v: np.ndarray, scale: float, out: np.ndarray) -> None:
    """out = scale [v x]."""
    out[0, 0] = 0.0
    out[0, 1] = -scale * v[2]
    out[0, 2] = scale * v[1]
    out[1, 0] = scale * v[2]
    out[1, 1] = 0.0
    out[1, 2] = -scale * v[0]
    out[2, 0] = -scale * v[1]
    out[2, 1] = scale * v[0]
    out[2, 2] = 0.0


@njit(**JIT)
def mat_vec(A: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = A @ v."""
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]


@njit(**JIT)
def inv3(A: np.ndarray, out: np.ndarray) -> float:
    """out = A^-1 by cofactors (exact enough for cond(J) < 10); returns det(A)."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    inv_det = 1.0 / det
    out[0, 0] = c00 * inv_det
    out[1, 0] = c01 * inv_det
    out[2, 0] = c02 * inv_det
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) * inv_det
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) * inv_det
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) * inv_det
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) * inv_det
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) * inv_det
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) * inv_det
    return det

