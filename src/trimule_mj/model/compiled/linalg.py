"""Fixed-size linear algebra for the compiled kernels: 3-vectors and 3 x 3 matrices.

Scalar loops that numba compiles to straight-line code. ``out`` never aliases an input unless
stated.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from trimule_mj.jit import JIT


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


def stack_buffer(n: int) -> Any:
    """A compiled function ``() -> float64*`` giving ``n`` doubles on the caller's stack.

    ``carray(stack_n(), shape)`` is a scratch array for the kernel that calls it: no heap
    allocation and no memory to count references to (its views carry a null meminfo), and
    LLVM may keep its entries in registers. It lives until that kernel returns, so it must
    never be returned or stored.
    """

    @intrinsic
    def buffer(typingctx: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return cgutils.alloca_once(builder, ir.DoubleType(), size=n)

        return types.CPointer(types.float64)(), codegen

    return buffer


stack_3 = stack_buffer(3)
"""Scratch of 3 doubles (a warm-start copy)."""
stack_14x9 = stack_buffer(14 * 9)
"""Scratch of 14 3 x 3 matrices (the Newton FK's)."""
stack_47x9 = stack_buffer(47 * 9)
"""Scratch of 47 3 x 3 matrices (the model terms')."""
