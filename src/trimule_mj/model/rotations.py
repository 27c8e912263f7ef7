"""Rotations of the TriMule's joints: [v x], Rx/Ry/Rz, and the Hooke joint's angles and spin.

Every function broadcasts over leading batch axes: a (3,) vector or a scalar angle gives one
result, an (N, 3) array or (N,) angles give N of them, with the same code.

Hooke-joint spin. Every Hooke joint here has its first axis x fixed in the base and its second
axis the rotated y, so a link with direction w = Rx(a) Ry(b) e_z turns with

.. math:: \\omega = w \\times \\dot w + \\dot a \\sin b \\, w = K(w) (w \\times \\dot w),
          \\quad K(w) = E + \\frac{w_x}{1 - w_x^2} w e_x^T .

The paper's eqs. (6) and (10) take omega perpendicular to w (K = E). ``variant="exact"``
keeps K; ``variant="paper"`` uses K = E, as printed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

E3 = np.eye(3)
EX = np.array([1.0, 0.0, 0.0])


def _matrix(rows: Sequence[Sequence[np.ndarray]]) -> np.ndarray:
    """Stack nine equally shaped arrays, given row by row, into (..., 3, 3) matrices."""
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def skew(v: npt.ArrayLike) -> np.ndarray:
    """The cross-product matrices [v x] (..., 3, 3), so that skew(v) @ u = v x u."""
    v = np.asarray(v, dtype=float)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = np.zeros_like(x)
    return _matrix(((o, -z, y), (z, o, -x), (-y, x, o)))


def rot_x(angle: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about x by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _matrix(((o, z, z), (z, c, -s), (z, s, c)))


def rot_y(angle: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about y by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _matrix(((c, z, s), (z, o, z), (-s, z, c)))


def rot_z(angle: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about z by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _matrix(((c, -s, z), (s, c, z), (z, z, o)))


def hooke_angles(w: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Hooke-joint angles (a, b) (rad) with Rx(a) Ry(b) e_z = w for unit vectors w (..., 3)."""
    w = np.asarray(w, dtype=float)
    return np.arctan2(-w[..., 1], w[..., 2]), np.arcsin(np.clip(w[..., 0], -1.0, 1.0))


def hooke_rotation(w: npt.ArrayLike) -> np.ndarray:
    """Orientations Rx(a) Ry(b) (..., 3, 3) of Hooke-jointed links along unit vectors w."""
    a, b = hooke_angles(w)
    return rot_x(a) @ rot_y(b)


def hooke_rates(w: npt.ArrayLike, w_dot: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Rates (a_dot, b_dot) (rad/s) of the Hooke angles of unit vectors w moving at w_dot."""
    w = np.asarray(w, dtype=float)
    w_dot = np.asarray(w_dot, dtype=float)
    cb2 = 1.0 - w[..., 0] ** 2
    a_dot = (w[..., 1] * w_dot[..., 2] - w[..., 2] * w_dot[..., 1]) / cb2
    b_dot = w_dot[..., 0] / np.sqrt(cb2)
    return a_dot, b_dot


def spin_factor(w_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """k = w_x / (1 - w_x^2) of K(w) and its derivative dk/dw_x = (1 + w_x^2) / (1 - w_x^2)^2."""
    return w_x / (1.0 - w_x * w_x), (1.0 + w_x * w_x) / (1.0 - w_x * w_x) ** 2


def spin_matrix(
    w: npt.ArrayLike, w_dot: npt.ArrayLike, variant: str
) -> tuple[np.ndarray, np.ndarray]:
    """K(w) of the module docstring and its time derivative, (..., 3, 3) each.

    .. math:: \\dot K = \\frac{1 + w_x^2}{(1 - w_x^2)^2} \\dot w_x \\, w e_x^T
              + \\frac{w_x}{1 - w_x^2} \\dot w e_x^T .

    The paper variant has K = E and K_dot = 0.
    """
    w = np.asarray(w, dtype=float)
    w_dot = np.asarray(w_dot, dtype=float)
    if variant == "paper":
        shape = np.broadcast_shapes(w.shape, w_dot.shape) + (3,)
        return np.broadcast_to(E3, shape).copy(), np.zeros(shape)
    k, dk = (f[..., None, None] for f in spin_factor(w[..., 0]))
    w_ex = w[..., :, None] * EX
    K = E3 + k * w_ex
    K_dot = dk * w_dot[..., 0, None, None] * w_ex + k * (w_dot[..., :, None] * EX)
    return K, K_dot


def link_spin(
    w: npt.ArrayLike, w_dot: npt.ArrayLike, w_ddot: npt.ArrayLike, variant: str = "exact"
) -> tuple[np.ndarray, np.ndarray]:
    """Angular velocity (rad/s) and acceleration (rad/s^2) of Hooke-jointed links, (..., 3).

    The products with K of :func:`spin_matrix` written out, with n = w x w_dot:

    .. math:: \\omega = K n = n + k n_x w, \\quad
              \\dot\\omega = \\dot K n + K \\dot n
              = \\dot n + (k' \\dot w_x n_x + k \\dot n_x) w + k n_x \\dot w .
    """
    w = np.asarray(w, dtype=float)
    w_dot = np.asarray(w_dot, dtype=float)
    n = np.cross(w, w_dot)
    n_dot = np.cross(w, np.asarray(w_ddot, dtype=float))
    if variant == "paper":
        return n, n_dot
    k, dk = spin_factor(w[..., 0])
    nx, nx_dot = n[..., 0], n_dot[..., 0]
    omega = n + (k * nx)[..., None] * w
    omega_dot = (
        n_dot + (dk * w_dot[..., 0] * nx + k * nx_dot)[..., None] * w + (k * nx)[..., None] * w_dot
    )
    return omega, omega_dot
