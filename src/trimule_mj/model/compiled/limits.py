"""Compiled screen of the module's workspace limits along many poses (model.limits, fast).

:func:`trimule_mj.model.limits.module_poses_ok` is the definition of a valid module pose; over
the 16 000 samples of a 1 kHz reference it costs more than the whole simulation. The screen
here computes the same quantities with the compiled kinematics and clears a pose only when it
passes every check by a margin (:data:`SCREEN_MARGIN`) far above the round-off between the two
implementations. The first pose it does not clear, and every later one, go to the numpy
definition, so the verdict and its message are the reference's, exactly. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit

from trimule_mj.jit import JIT
from trimule_mj.model.compiled.kinematics import limb_geometry
from trimule_mj.model.compiled.layout import N_PARAMS
from trimule_mj.model.compiled.linalg import inv3, stack_14x9
from trimule_mj.parameters import TriMuleParameters

SCREEN_MARGIN = 1.0e-9
"""A pose is cleared only if each length is inside its range by this much (m), each Hooke
angle by this much (rad), and the condition bound below the limit by this fraction."""

B_Q4_MIN, B_Q4_MAX, B_HOOKE, B_LIMB_MIN, B_LIMB_MAX, B_COND = range(6)
"""Slots of the bounds vector of :func:`screen_bounds`."""


def screen_bounds(params: TriMuleParameters, cond_limit: float) -> np.ndarray:
    """(q4_min, q4_max, hooke_limit, limb_min, limb_max, cond_limit) of ``params`` (m, rad)."""
    return np.array(
        [
            params.q4_min,
            params.q4_max,
            params.hooke_limit,
            params.limb_min,
            params.limb_max,
            cond_limit,
        ]
    )


@njit(**JIT)
def _angles_clear(w0: float, w1: float, w2: float, tan_lim: float, sin_lim: float) -> bool:
    """Both Hooke angles of the unit vector w inside the limit, without a trigonometric call.

    With a = atan2(-w_y, w_z) and b = asin(w_x) (rotations.hooke_angles) and a limit below
    pi / 2: |a| < lim exactly when w_z > 0 and |w_y| < tan(lim) w_z, and |b| < lim exactly
    when |w_x| < sin(lim) (both functions increase on (-pi/2, pi/2)).
    """
    return w2 > 0.0 and abs(w1) < tan_lim * w2 and abs(w0) < sin_lim


@njit(**JIT)
def first_uncleared_pose(r_A: np.ndarray, pvec: np.ndarray, bounds: np.ndarray) -> int:
    """Index of the first of N platform positions r_A (N, 3) (m) the screen does not clear
    (-1: all cleared).

    Cleared means: q4 and the three limb lengths inside their ranges, all eight Hooke angles
    inside the limit (each by SCREEN_MARGIN), and the Frobenius condition number
    ||J||_F ||J^-1||_F, an upper bound of the 2-norm cond(J) the reference checks, below the
    limit by the fraction SCREEN_MARGIN.
    """
    if r_A.shape[1] != 3 or pvec.shape[0] != N_PARAMS or bounds.shape[0] != 6:
        raise ValueError("first_uncleared_pose: r_A (N, 3), pvec N_PARAMS, 6 bounds")
    m = carray(stack_14x9(), (14, 3, 3))
    w4, q = m[13, 0], m[13, 1]
    R, K4, S4, Jw4, ag, w, JvA, J, tmp, Jinv = (
        m[0],
        m[1],
        m[2],
        m[3],
        m[4],
        m[5],
        m[6:9],
        m[9],
        m[10],
        m[11],
    )
    d = SCREEN_MARGIN
    lim = bounds[B_HOOKE] - d
    if not 0.0 < lim < 0.5 * math.pi:
        return 0  # no trig-free test: every pose goes to the definition
    tan_lim, sin_lim = math.tan(lim), math.sin(lim)
    cond_limit = bounds[B_COND] * (1.0 - d)
    for k in range(r_A.shape[0]):
        q4 = limb_geometry(r_A[k], True, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, tmp)
        if not (bounds[B_Q4_MIN] + d < q4 < bounds[B_Q4_MAX] - d):
            return k
        if not _angles_clear(w4[0], w4[1], w4[2], tan_lim, sin_lim):
            return k
        for i in range(3):
            if not (bounds[B_LIMB_MIN] + d < q[i] < bounds[B_LIMB_MAX] - d):
                return k
            if not _angles_clear(w[i, 0], w[i, 1], w[i, 2], tan_lim, sin_lim):
                return k
        inv3(J, Jinv)
        fro, fro_inv = 0.0, 0.0
        for a in range(3):
            for b in range(3):
                fro += J[a, b] * J[a, b]
                fro_inv += Jinv[a, b] * Jinv[a, b]
        if not (math.sqrt(fro * fro_inv) < cond_limit):
            return k
    return -1
