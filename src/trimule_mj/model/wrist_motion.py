"""What the wrist's own motion adds to the screw motors' torques, which eq. (40) leaves out.

The analytic model lumps the A/C wrist on the platform at its current angles (assumption 4):
its bodies move with the platform's angular velocity omega_p. On the machine they also turn
about their hinges, and the screws feel it: the C-axis body turns with omega_C = omega_p +
theta_C_dot z_A, the A-axis body with omega_A = omega_C + theta_A_dot x_C (x_C the C body's x
axis, the A hinge), and

.. math:: \\alpha_C = \\alpha_p + \\ddot\\theta_C z_A + \\dot\\theta_C\\,\\omega_p\\times z_A,
          \\qquad
          \\alpha_A = \\alpha_C + \\ddot\\theta_A x_C + \\dot\\theta_A\\,\\omega_C\\times x_C .

Both hinges pass through the wrist centre P, a point of the platform, so P's acceleration is
the lumped model's. Each wrist body's Newton-Euler wrench about P, with its first moment MZ e
(e its z axis: z_A for the C body, the tool axis t for the A body) and its inertia I_P about
P, is

.. math:: F = M(a_P - g) + MZ\\,(\\alpha\\times e + \\omega\\times(\\omega\\times e)), \\quad
          N_P = I_P\\alpha + \\omega\\times I_P\\omega + MZ\\,e\\times(a_P - g),

and the screws' share of it by virtual work (the wrist's joints held) is
J_P^T F + J_w4^T N_P: J_P, J_w4 the platform's Jacobians of P and of omega_p with respect to
v_A (:mod:`trimule_mj.model.kinematics`). What the wrist's motion adds is that wrench with
the true (omega, alpha) minus the lumped one with (omega_p, alpha_p): the terms in M and in
e x (a_P - g) cancel, and what is left is linear in MZ, XX, YY and ZZ of the two bodies,

.. math:: \\Delta\\tau = s^{-1} J^{-T} \\sum_{C, A} \\left[J_P^T MZ\\,(\\Delta(\\alpha\\times
          e) + \\Delta(\\omega\\times(\\omega\\times e))) + J_{\\omega 4}^T (I_P\\Delta\\alpha
          + \\Delta(\\omega\\times I_P\\omega))\\right],

the rigid-body dynamics of the five joints' screw rows (the exact variant's; the paper's
model has no such term). It is zero when the wrist's rates and accelerations are, and
eq. (40) plus it is the plant's closed-chain inverse dynamics to round-off
(``tests/test_wrist_motion.py``). Identification needs it (:mod:`trimule_mj.model.regressor`,
``wrist_motion=True``): an excitation moves the wrist. The laws do not use it: they hold the
paper's model. Units: rad, rad/s, rad/s^2, m, kg, N m.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from trimule_mj.model import kinematics as kin
from trimule_mj.model.wrist import wrist_frames
from trimule_mj.parameters import TRIMULE, TriMuleParameters

WRIST_COLUMNS = (
    "c_axis.MZ",
    "c_axis.XX",
    "c_axis.YY",
    "c_axis.ZZ",
    "a_axis.MZ",
    "a_axis.XX",
    "a_axis.YY",
    "a_axis.ZZ",
)
"""The standard parameters the wrist's motion adds torque in (the masses do not enter), in
the order of :func:`wrist_motion_columns`' last axis."""


def _mv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", A, v)


def _tmv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A^T v over leading axes."""
    return np.einsum("...ji,...j->...i", A, v)


def wrist_motion_columns(
    r_A: npt.ArrayLike,
    theta: npt.ArrayLike,
    theta_dot: npt.ArrayLike,
    theta_ddot: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
) -> np.ndarray:
    """The screw torques (N m) the wrist's motion adds, per unit parameter of WRIST_COLUMNS.

    Args:
        r_A: (N, 3) platform positions (m), the forward kinematics of theta's screw angles.
        theta, theta_dot, theta_ddot: (N, 5) joint angles (rad), rates (rad/s) and
            accelerations (rad/s^2).
        params: the robot's geometry (its inertial values do not enter).

    Returns:
        (N, 3, 8): column j in N m per unit of WRIST_COLUMNS[j] (kg m, kg m^2).
    """
    th = np.asarray(theta, dtype=float)
    th_d = np.asarray(theta_dot, dtype=float)
    th_dd = np.asarray(theta_ddot, dtype=float)
    s = params.screw_ratio
    J0 = kin.module_kinematics(r_A, None, "exact", params).J
    v_A = np.linalg.solve(J0, th_d[:, :3, None] / s)[..., 0]
    mk = kin.module_kinematics(r_A, v_A, "exact", params)
    v_A_dot = np.linalg.solve(mk.J, (th_dd[:, :3] / s - _mv(mk.J_dot, v_A))[..., None])[..., 0]
    omega_p = _mv(mk.J_w4, v_A)
    alpha_p = _mv(mk.J_w4, v_A_dot) + _mv(mk.J_w4_dot, v_A)
    pose = kin.PlatformPose(mk.r_A, mk.R, mk.q4, mk.alpha, mk.beta, mk.w4)
    frames = wrist_frames(pose, th[:, 3], th[:, 4], params)
    J_P, _ = mk.platform_point_jacobian(frames.P - mk.r_A)
    z_A, x_C = mk.R[..., :, 2], frames.R_C[..., :, 0]
    rate_c, rate_a = th_d[:, 3:4], th_d[:, 4:5]
    omega_c = omega_p + rate_c * z_A
    alpha_c = alpha_p + th_dd[:, 3:4] * z_A + rate_c * np.cross(omega_p, z_A)
    omega_a = omega_c + rate_a * x_C
    alpha_a = alpha_c + th_dd[:, 4:5] * x_C + rate_a * np.cross(omega_c, x_C)
    columns = []
    for omega, alpha, R_b in (
        (omega_c, alpha_c, frames.R_C),
        (omega_a, alpha_a, frames.R_Abody),
    ):
        e = R_b[..., :, 2]
        d_alpha = alpha - alpha_p
        force = (
            np.cross(d_alpha, e)
            + np.cross(omega, np.cross(omega, e))
            - np.cross(omega_p, np.cross(omega_p, e))
        )
        columns.append(_tmv(J_P, force))
        for axis in range(3):
            u = R_b[..., :, axis]
            # I_P = u u^T per unit inertia about the body axis u.
            moment = (
                _dot(u, d_alpha)[:, None] * u
                + _dot(u, omega)[:, None] * np.cross(omega, u)
                - _dot(u, omega_p)[:, None] * np.cross(omega_p, u)
            )
            columns.append(_tmv(mk.J_w4, moment))
    Q = np.stack(columns, axis=-1)  # (N, 3 in v_A coordinates, 8)
    return np.linalg.solve(np.swapaxes(mk.J, -1, -2), Q) / s


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)
