"""Compiled fast path of the analytic model: forward kinematics + (M_J, C_J, G_J) in microseconds.

The controller evaluates the model once per control step (1 kHz) inside MuJoCo's control
callback. This module is the same mathematics as :func:`trimule_mj.model.kinematics.forward_module`,
:func:`trimule_mj.model.kinematics.module_kinematics`,
:func:`trimule_mj.model.dynamics.body_terms` and
:func:`trimule_mj.model.dynamics.joint_space_terms_at` (the readable numpy reference, which stays
the definition of the model), transcribed to scalar loops over fixed 3 x 3 arrays and compiled
with numba (``@njit(cache=True)``: the machine code is cached on disk, so only the first
process on a machine pays the compile). The tests hold the two to 1e-12 relative.

Every number the compiled code uses comes from one flat float64 array built by
:func:`pack_parameters` (layout in the ``P_*`` index constants below), so a perturbed
:class:`~trimule_mj.parameters.TriMuleParameters` (e.g. ``dataclasses.replace`` with other
masses, for robustness studies) needs no recompilation.

Entry points:

* :func:`forward_kinematics_fast` -- Newton FK of the parallel module from limb lengths.
* :func:`joint_space_terms_fast` -- M_J, C_J, G_J at (r_A, theta_dot), into given arrays.
* :func:`model_terms_from_encoders` -- FK from motor angles, then the terms: the controller's
  single compiled call.
* :func:`torques_batch` -- tau = M_J theta_ddot + C_J theta_dot + G_J along N samples.
* :class:`FastModel` -- the Python handle: keeps the parameters, the FK warm start and the
  output buffers, and raises :class:`~trimule_mj.errors.ConvergenceError` on FK failure.

Units: m, rad, s, kg, N m. Joint order: theta_1..theta_3 (motor angles, theta_i = 2 pi q_i / p),
theta_C, theta_A.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.errors import ConvergenceError
from trimule_mj.model import kinematics as kin
from trimule_mj.names import check_variant
from trimule_mj.parameters import TRIMULE, TriMuleParameters

__all__ = [
    "N_PARAMS",
    "STATUS_NOT_CONVERGED",
    "FastModel",
    "forward_kinematics_fast",
    "joint_space_terms_fast",
    "model_terms_from_encoders",
    "pack_parameters",
    "torques_batch",
]

# ------------------------------------------------------------------------------------------
# Layout of the flat parameter vector (float64). Points are row-major (x, y, z per point);
# each part is (mass, Ixx, Iyy, Izz) with the principal inertia about its own centre of mass.
# ------------------------------------------------------------------------------------------
P_BASE_POINTS = 0
"""9 entries: b_1, b_2, b_3 in B4-xyz (m)."""
P_PLATFORM_POINTS = 9
"""9 entries: a_1, a_2, a_3 in the platform frame (m)."""
P_L4 = 18
"""A to P along z_A (m)."""
P_D_OSC = 19
"""B_i to the oscillating link's centre of mass (m)."""
P_D_ROD = 20
"""A_i to the stretchable link's centre of mass (m)."""
P_D4 = 21
"""A to the passive link's centre of mass (m)."""
P_A_AXIS_COM = 22
"""P to the A-axis body's centre of mass along the tool axis (m)."""
P_C_AXIS_COM = 23
"""P to the C-axis body's centre of mass towards A (m)."""
P_SCREW_RATIO = 24
"""s = 2 pi / p (rad/m)."""
P_ROTOR_MASS = 25
"""Reflected rotor mass M_m = s^2 I_m (kg)."""
P_GRAVITY = 26
"""|g| (m/s^2); g = (0, -|g|, 0)."""
P_FK_TOLERANCE = 27
"""FK stops when max |limb-length residual| is below this (m): kinematics.FK_TOLERANCE."""
P_FK_MAX_ITERATIONS = 28
"""Newton iteration limit of the FK (stored as a float)."""
P_OSC = 29
"""4 entries: oscillating link S'_i."""
P_ROD = 33
"""4 entries: stretchable link S_i."""
P_PASSIVE = 37
"""4 entries: passive link."""
P_PLATFORM = 41
"""4 entries: platform."""
P_C_AXIS = 45
"""4 entries: C-axis body."""
P_A_AXIS = 49
"""4 entries: A-axis body."""
N_PARAMS = 53
"""Length of the parameter vector."""

FK_MAX_ITERATIONS = 20
"""Newton iteration limit, as in kinematics.forward_module."""

STATUS_NOT_CONVERGED = -1
"""Status of :func:`model_terms_from_encoders` when the FK fails (>= 0: Newton iterations)."""


def pack_parameters(
    params: TriMuleParameters = TRIMULE,
    fk_tolerance: float = kin.FK_TOLERANCE,
    fk_max_iterations: int = FK_MAX_ITERATIONS,
) -> np.ndarray:
    """The flat float64 parameter vector (length N_PARAMS) of ``params``; layout in ``P_*``."""
    p = np.zeros(N_PARAMS)
    p[P_BASE_POINTS : P_BASE_POINTS + 9] = np.ravel(params.base_points)
    p[P_PLATFORM_POINTS : P_PLATFORM_POINTS + 9] = np.ravel(params.platform_points)
    p[P_L4] = params.l4
    p[P_D_OSC] = params.d_osc
    p[P_D_ROD] = params.d_rod
    p[P_D4] = params.d4
    p[P_A_AXIS_COM] = params.a_axis_com
    p[P_C_AXIS_COM] = params.c_axis_com
    p[P_SCREW_RATIO] = params.screw_ratio
    p[P_ROTOR_MASS] = params.reflected_rotor_mass
    p[P_GRAVITY] = params.gravity
    p[P_FK_TOLERANCE] = fk_tolerance
    p[P_FK_MAX_ITERATIONS] = fk_max_iterations
    for index, part in (
        (P_OSC, params.osc),
        (P_ROD, params.rod),
        (P_PASSIVE, params.passive),
        (P_PLATFORM, params.platform),
        (P_C_AXIS, params.c_axis),
        (P_A_AXIS, params.a_axis),
    ):
        p[index] = part.mass
        p[index + 1 : index + 4] = part.inertia
    return p


# ------------------------------------------------------------------------------------------
# Small fixed-size helpers (3-vectors, 3 x 3 matrices). ``out`` never aliases an input
# unless stated.
# ------------------------------------------------------------------------------------------
_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


@njit(**_JIT)
def _hooke_rotation(w, R):
    """R = Rx(a) Ry(b) with (a, b) the Hooke angles of the unit vector w (kinematics)."""
    a = math.atan2(-w[1], w[2])
    b = math.asin(max(-1.0, min(1.0, w[0])))
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    R[0, 0] = cb
    R[0, 1] = 0.0
    R[0, 2] = sb
    R[1, 0] = sa * sb
    R[1, 1] = ca
    R[1, 2] = -sa * cb
    R[2, 0] = -ca * sb
    R[2, 1] = sa
    R[2, 2] = ca * cb


@njit(**_JIT)
def _mat_mul(A, B, out):
    """out = A @ B."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(3):
            out[i, j] = a0 * B[0, j] + a1 * B[1, j] + a2 * B[2, j]


@njit(**_JIT)
def _skew_mul(v, A, out):
    """out = [v x] A (column by column; out may alias A)."""
    for j in range(3):
        x, y, z = A[0, j], A[1, j], A[2, j]
        out[0, j] = v[1] * z - v[2] * y
        out[1, j] = v[2] * x - v[0] * z
        out[2, j] = v[0] * y - v[1] * x


@njit(**_JIT)
def _skew(v, scale, out):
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


@njit(**_JIT)
def _mat_vec(A, v, out):
    """out = A @ v."""
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]


@njit(**_JIT)
def _inv3(A, out):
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


@njit(**_JIT)
def _spin(w, w_dot, exact, K, K_dot):
    """Hooke-joint spin factor K(w) = E + w_x / (1 - w_x^2) w e_x^T and its derivative.

    kinematics._spin_matrix; the paper variant has K = E, K_dot = 0.
    """
    for i in range(3):
        for j in range(3):
            K[i, j] = 1.0 if i == j else 0.0
            K_dot[i, j] = 0.0
    if exact:
        x = w[0]
        k = x / (1.0 - x * x)
        dk = (1.0 + x * x) / (1.0 - x * x) ** 2
        for i in range(3):
            K[i, 0] += k * w[i]
            K_dot[i, 0] = dk * w_dot[0] * w[i] + k * w_dot[i]


# ------------------------------------------------------------------------------------------
# Position level: everything of module_kinematics that does not depend on v_A.
# ------------------------------------------------------------------------------------------
@njit(**_JIT)
def _geometry(r, exact, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp):
    """Position-level kinematics at r (m) for the variant ``exact``; returns q4 (m).

    Outputs: w4 (3,), R, K4, S4 = [w4 x]/q4, Jw4 (3, 3); per limb i (rows / first index):
    a_g (3, 3), w (3, 3), q (3,), J_vAi (3, 3, 3), J (3, 3) of eq. (8), K_i, S_i, J_wi,
    R_i (3, 3, 3 each). ``tmp`` is a (3, 3) scratch. K_i is computed with w_dot = 0 (its
    derivative is recomputed at the rate level).
    """
    q4 = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    for j in range(3):
        w4[j] = r[j] / q4
    _hooke_rotation(w4, R)
    _spin(w4, w4, exact, K4, tmp)
    _skew(w4, 1.0 / q4, S4)
    _mat_mul(K4, S4, Jw4)
    for i in range(3):
        for j in range(3):
            ag[i, j] = (
                pvec[P_PLATFORM_POINTS + 3 * i] * R[j, 0]
                + pvec[P_PLATFORM_POINTS + 3 * i + 1] * R[j, 1]
                + pvec[P_PLATFORM_POINTS + 3 * i + 2] * R[j, 2]
            )
        # J_vAi = E - [a_i x] J_w4 (velocity of A_i, eq. 3).
        _skew_mul(ag[i], Jw4, JvA[i])
        for a in range(3):
            for b in range(3):
                JvA[i, a, b] = (1.0 if a == b else 0.0) - JvA[i, a, b]
        u0 = r[0] + ag[i, 0] - pvec[P_BASE_POINTS + 3 * i]
        u1 = r[1] + ag[i, 1] - pvec[P_BASE_POINTS + 3 * i + 1]
        u2 = r[2] + ag[i, 2] - pvec[P_BASE_POINTS + 3 * i + 2]
        qi = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        q[i] = qi
        w[i, 0] = u0 / qi
        w[i, 1] = u1 / qi
        w[i, 2] = u2 / qi
        # Eq. (8): J[i] = w_i^T J_vAi.
        for b in range(3):
            J[i, b] = w[i, 0] * JvA[i, 0, b] + w[i, 1] * JvA[i, 1, b] + w[i, 2] * JvA[i, 2, b]
        # Eq. (11): J_wi = K_i S_i J_vAi with S_i = [w_i x] / q_i.
        _spin(w[i], w[i], exact, K[i], tmp)
        _skew(w[i], 1.0 / qi, S[i])
        _mat_mul(K[i], S[i], tmp)
        _mat_mul(tmp, JvA[i], Jw[i])
        _hooke_rotation(w[i], Rl[i])
    return q4


@njit(**_JIT)
def _geometry_workspace():
    """The arrays _geometry writes, as views of two allocations (w4, R, ..., Rl, tmp)."""
    m = np.empty((23, 3, 3))
    v = np.empty((2, 3))
    return (v[0], m[0], m[1], m[2], m[3], m[4], m[5], v[1], m[6:9], m[9], m[10:13],
            m[13:16], m[16:19], m[19:22], m[22])  # fmt: skip


@njit(**_JIT)
def _fk_solve(q0, q1, q2, r, pvec):
    """Newton FK in place on r (m): limb_lengths(r) = (q0, q1, q2) with the exact J.

    Same loop as kinematics.forward_module. Returns the number of Newton updates (>= 0) or
    STATUS_NOT_CONVERGED (r then holds the last iterate).
    """
    w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp = _geometry_workspace()
    Jinv = np.empty((3, 3))
    tol = pvec[P_FK_TOLERANCE]
    max_iterations = int(pvec[P_FK_MAX_ITERATIONS])
    _geometry(r, True, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp)
    e0, e1, e2 = q[0] - q0, q[1] - q1, q[2] - q2
    for it in range(max_iterations):
        if max(abs(e0), abs(e1), abs(e2)) < tol:
            return it
        _inv3(J, Jinv)
        for j in range(3):
            r[j] -= Jinv[j, 0] * e0 + Jinv[j, 1] * e1 + Jinv[j, 2] * e2
        if not (math.isfinite(r[0]) and math.isfinite(r[1]) and math.isfinite(r[2])):
            return STATUS_NOT_CONVERGED
        _geometry(r, True, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp)
        e0, e1, e2 = q[0] - q0, q[1] - q1, q[2] - q2
    if max(abs(e0), abs(e1), abs(e2)) < tol:
        return max_iterations
    return STATUS_NOT_CONVERGED


@njit(**_JIT)
def forward_kinematics_fast(q3, r_guess, pvec):
    """Platform position r_A (m) from limb lengths q3 (m), Newton from ``r_guess`` (m).

    Same iteration and stopping rule as kinematics.forward_module (max |residual| <
    pvec[P_FK_TOLERANCE], at most pvec[P_FK_MAX_ITERATIONS] updates, exact J of eq. 8).

    Returns:
        (r_A, status): a new (3,) array and the number of Newton updates used, or
        STATUS_NOT_CONVERGED; the caller raises ConvergenceError for a negative status.
    """
    if q3.shape[0] != 3 or r_guess.shape[0] != 3 or pvec.shape[0] != N_PARAMS:
        raise ValueError("forward_kinematics_fast: q3, r_guess need 3 entries, pvec N_PARAMS")
    r = np.empty(3)
    r[0], r[1], r[2] = r_guess[0], r_guess[1], r_guess[2]
    status = _fk_solve(q3[0], q3[1], q3[2], r, pvec)
    return r, status


# ------------------------------------------------------------------------------------------
# Rate level and the virtual-work sum.
# ------------------------------------------------------------------------------------------
@njit(**_JIT)
def _add_body(m, diag_index, R_b, Jv, Jvd, Jw, Jwd, v, exact, pvec, M_A, B, gA, tmp):
    """Add one body's share to M_A, B and g_A (dynamics.joint_space_terms_at's loop).

    Mass m (kg), principal inertia pvec[diag_index : diag_index + 3] in the body frame R_b;
    J_v, J_v_dot, J_w, J_w_dot map v_A to the centre-of-mass velocity and angular velocity.
    ``tmp`` is a (4, 3, 3) scratch.
    """
    I = tmp[0]  # noqa: E741 - I is the inertia, as in the paper
    IJw = tmp[1]
    IJwd = tmp[2]
    gyro = tmp[3]
    d0, d1, d2 = pvec[diag_index], pvec[diag_index + 1], pvec[diag_index + 2]
    for a in range(3):
        x0, x1, x2 = R_b[a, 0] * d0, R_b[a, 1] * d1, R_b[a, 2] * d2
        for b in range(3):
            I[a, b] = x0 * R_b[b, 0] + x1 * R_b[b, 1] + x2 * R_b[b, 2]
    _mat_mul(I, Jw, IJw)
    _mat_mul(I, Jwd, IJwd)
    if exact:
        # Gyroscopic term J_w^T [omega x] I J_w with omega = J_w v_A.
        o0 = Jw[0, 0] * v[0] + Jw[0, 1] * v[1] + Jw[0, 2] * v[2]
        o1 = Jw[1, 0] * v[0] + Jw[1, 1] * v[1] + Jw[1, 2] * v[2]
        o2 = Jw[2, 0] * v[0] + Jw[2, 1] * v[1] + Jw[2, 2] * v[2]
        for j in range(3):
            x, y, z = IJw[0, j], IJw[1, j], IJw[2, j]
            gyro[0, j] = IJwd[0, j] + o1 * z - o2 * y
            gyro[1, j] = IJwd[1, j] + o2 * x - o0 * z
            gyro[2, j] = IJwd[2, j] + o0 * y - o1 * x
    else:
        for a in range(3):
            for b in range(3):
                gyro[a, b] = IJwd[a, b]
    mg = m * pvec[P_GRAVITY]
    for a in range(3):
        for b in range(3):
            M_A[a, b] += m * (Jv[0, a] * Jv[0, b] + Jv[1, a] * Jv[1, b] + Jv[2, a] * Jv[2, b]) + (
                Jw[0, a] * IJw[0, b] + Jw[1, a] * IJw[1, b] + Jw[2, a] * IJw[2, b]
            )
            B[a, b] += m * (Jv[0, a] * Jvd[0, b] + Jv[1, a] * Jvd[1, b] + Jv[2, a] * Jvd[2, b]) + (
                Jw[0, a] * gyro[0, b] + Jw[1, a] * gyro[1, b] + Jw[2, a] * gyro[2, b]
            )
        # g_A -= m J_v^T g with g = (0, -|g|, 0).
        gA[a] += mg * Jv[1, a]


@njit(**_JIT)
def _platform_point(c, omega, Jw4, Jw4d, Jc, Jcd):
    """J_c = E - [c x] J_w4 and J_c_dot = -[(omega x c) x] J_w4 - [c x] J_w4_dot."""
    cd0 = omega[1] * c[2] - omega[2] * c[1]
    cd1 = omega[2] * c[0] - omega[0] * c[2]
    cd2 = omega[0] * c[1] - omega[1] * c[0]
    _skew_mul(c, Jw4, Jc)
    for j in range(3):
        x, y, z = Jw4[0, j], Jw4[1, j], Jw4[2, j]
        Jcd[0, j] = cd1 * z - cd2 * y
        Jcd[1, j] = cd2 * x - cd0 * z
        Jcd[2, j] = cd0 * y - cd1 * x
    for a in range(3):
        for b in range(3):
            Jc[a, b] = (1.0 if a == b else 0.0) - Jc[a, b]
    for j in range(3):
        x, y, z = Jw4d[0, j], Jw4d[1, j], Jw4d[2, j]
        Jcd[0, j] = -Jcd[0, j] - (c[1] * z - c[2] * y)
        Jcd[1, j] = -Jcd[1, j] - (c[2] * x - c[0] * z)
        Jcd[2, j] = -Jcd[2, j] - (c[0] * y - c[1] * x)


@njit(**_JIT)
def joint_space_terms_fast(r_A, theta_dot, theta_c, theta_a, exact, pvec, M_out, C_out, G_out):
    """M_J, C_J (3, 3) and G_J (3,) of eq. (40) at r_A (m), motor rates theta_dot (rad/s).

    The mathematics of dynamics.joint_space_terms_at with variant "exact" (exact=True: the
    Hooke-joint spins and the gyroscopic terms) or "paper" (exact=False), written into the
    preallocated M_out, C_out, G_out. Wrist angles theta_c, theta_a (rad) are frozen.
    """
    if r_A.shape[0] != 3 or theta_dot.shape[0] < 3 or pvec.shape[0] != N_PARAMS:
        raise ValueError("joint_space_terms_fast: r_A, theta_dot need 3 entries, pvec N_PARAMS")
    # Position level (module_kinematics at v_A = 0).
    w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp = _geometry_workspace()
    # Rate-level work arrays, as views of two allocations.
    mats = np.empty((21, 3, 3))
    vecs = np.empty((7, 3))
    Jinv, K4d, S4d, Jw4d, Jdot, JvAd, Kd, Sd = (mats[0], mats[1], mats[2], mats[3], mats[4],
                                                 mats[5], mats[6], mats[7])  # fmt: skip
    Jwd, Jv, Jvd, t1, RC, RAb, M_A, Bm = (mats[8], mats[9], mats[10], mats[11], mats[12],
                                          mats[13], mats[14], mats[15])  # fmt: skip
    scratch = mats[16:21]  # [0]: [w x] J_w; [1:]: _add_body's scratch
    v, w4d, omega, gA, vAi, wd, c = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4], vecs[5], vecs[6]
    M_A[:] = 0.0
    Bm[:] = 0.0
    gA[:] = 0.0
    q4 = _geometry(r_A, exact, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, K, S, Jw, Rl, tmp)

    # v_A = J^-1 theta_dot / s.
    s = pvec[P_SCREW_RATIO]
    _inv3(J, Jinv)
    td0, td1, td2 = theta_dot[0] / s, theta_dot[1] / s, theta_dot[2] / s
    for j in range(3):
        v[j] = Jinv[j, 0] * td0 + Jinv[j, 1] * td1 + Jinv[j, 2] * td2

    # Rate level of the passive limb and the platform (eq. 6).
    q4_dot = w4[0] * v[0] + w4[1] * v[1] + w4[2] * v[2]
    for j in range(3):
        w4d[j] = (v[j] - q4_dot * w4[j]) / q4
    _spin(w4, w4d, exact, K4, K4d)
    _skew(w4d, 1.0 / q4, S4d)
    _skew(w4, q4_dot / q4**2, tmp)
    for a in range(3):
        for b in range(3):
            S4d[a, b] -= tmp[a, b]
    _mat_mul(K4d, S4, Jw4d)
    _mat_mul(K4, S4d, tmp)
    for a in range(3):
        for b in range(3):
            Jw4d[a, b] += tmp[a, b]
    _mat_vec(Jw4, v, omega)

    d_rod = pvec[P_D_ROD]
    d_osc = pvec[P_D_OSC]
    for i in range(3):
        # Acceleration-level Jacobian of A_i: J_vAi_dot.
        _platform_point(ag[i], omega, Jw4, Jw4d, t1, JvAd)
        _mat_vec(JvA[i], v, vAi)
        wi = w[i]
        qi = q[i]
        qi_dot = wi[0] * vAi[0] + wi[1] * vAi[1] + wi[2] * vAi[2]
        for j in range(3):
            wd[j] = (vAi[j] - qi_dot * wi[j]) / qi
        for b in range(3):
            Jdot[i, b] = (
                wd[0] * JvA[i, 0, b] + wd[1] * JvA[i, 1, b] + wd[2] * JvA[i, 2, b]
                + wi[0] * JvAd[0, b] + wi[1] * JvAd[1, b] + wi[2] * JvAd[2, b]
            )  # fmt: skip
        # J_wi_dot = K_dot S J_vA + K S_dot J_vA + K S J_vA_dot.
        _spin(wi, wd, exact, K[i], Kd)
        _skew(wd, 1.0 / qi, Sd)
        _skew(wi, qi_dot / qi**2, tmp)
        for a in range(3):
            for b in range(3):
                Sd[a, b] -= tmp[a, b]
        _mat_mul(Kd, S[i], tmp)
        _mat_mul(K[i], Sd, t1)
        for a in range(3):
            for b in range(3):
                tmp[a, b] += t1[a, b]
        _mat_mul(tmp, JvA[i], Jwd)
        _mat_mul(K[i], S[i], tmp)
        _mat_mul(tmp, JvAd, t1)
        for a in range(3):
            for b in range(3):
                Jwd[a, b] += t1[a, b]
        # [w x] J_wi, [w_dot x] J_wi + [w x] J_wi_dot.
        wxJw = scratch[0]
        _skew_mul(wi, Jw[i], wxJw)
        _skew_mul(wd, Jw[i], tmp)
        _skew_mul(wi, Jwd, t1)
        for a in range(3):
            for b in range(3):
                tmp[a, b] += t1[a, b]
        # Oscillating link, centre D'_i = b_i + d' w_i (turns about B_i).
        for a in range(3):
            for b in range(3):
                Jv[a, b] = -d_osc * wxJw[a, b]
                Jvd[a, b] = -d_osc * tmp[a, b]
        _add_body(pvec[P_OSC], P_OSC + 1, Rl[i], Jv, Jvd, Jw[i], Jwd, v, exact, pvec,
                  M_A, Bm, gA, scratch[1:])  # fmt: skip
        # Stretchable link, eq. (19): D_i = b_i + (q_i - d_i) w_i.
        lever = d_rod - qi
        for a in range(3):
            for b in range(3):
                Jv[a, b] = wi[a] * J[i, b] + lever * wxJw[a, b]
                Jvd[a, b] = (
                    wd[a] * J[i, b] + wi[a] * Jdot[i, b] - qi_dot * wxJw[a, b]
                    + lever * tmp[a, b]
                )  # fmt: skip
        _add_body(pvec[P_ROD], P_ROD + 1, Rl[i], Jv, Jvd, Jw[i], Jwd, v, exact, pvec,
                  M_A, Bm, gA, scratch[1:])  # fmt: skip

    # Passive link, eq. (17): D4 = (q4 - d4) w4.
    lever4 = pvec[P_D4] - q4
    wxJw = scratch[0]
    _skew_mul(w4, Jw4, wxJw)
    _skew_mul(w4d, Jw4, tmp)
    _skew_mul(w4, Jw4d, t1)
    for a in range(3):
        for b in range(3):
            Jv[a, b] = w4[a] * w4[b] + lever4 * wxJw[a, b]
            Jvd[a, b] = (
                w4d[a] * w4[b] + w4[a] * w4d[b] - q4_dot * wxJw[a, b]
                + lever4 * (tmp[a, b] + t1[a, b])
            )  # fmt: skip
    _add_body(pvec[P_PASSIVE], P_PASSIVE + 1, R, Jv, Jvd, Jw4, Jw4d, v, exact, pvec,
              M_A, Bm, gA, scratch[1:])  # fmt: skip

    # Platform and the wrist lumped on it (assumption 4), kinematics.wrist_frames.
    cc, sc = math.cos(theta_c), math.sin(theta_c)
    ca, sa = math.cos(theta_a), math.sin(theta_a)
    for a in range(3):
        RC[a, 0] = R[a, 0] * cc + R[a, 1] * sc
        RC[a, 1] = -R[a, 0] * sc + R[a, 1] * cc
        RC[a, 2] = R[a, 2]
        RAb[a, 0] = RC[a, 0]
        RAb[a, 1] = RC[a, 1] * ca + RC[a, 2] * sa
        RAb[a, 2] = -RC[a, 1] * sa + RC[a, 2] * ca
    l4 = pvec[P_L4]
    c[:] = 0.0
    _platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    _add_body(pvec[P_PLATFORM], P_PLATFORM + 1, R, Jv, Jvd, Jw4, Jw4d, v, exact, pvec,
              M_A, Bm, gA, scratch[1:])  # fmt: skip
    for j in range(3):
        c[j] = l4 * R[j, 2] - pvec[P_C_AXIS_COM] * w4[j]
    _platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    _add_body(pvec[P_C_AXIS], P_C_AXIS + 1, RC, Jv, Jvd, Jw4, Jw4d, v, exact, pvec,
              M_A, Bm, gA, scratch[1:])  # fmt: skip
    for j in range(3):
        c[j] = l4 * R[j, 2] + pvec[P_A_AXIS_COM] * RAb[j, 2]
    _platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    _add_body(pvec[P_A_AXIS], P_A_AXIS + 1, RAb, Jv, Jvd, Jw4, Jw4d, v, exact, pvec,
              M_A, Bm, gA, scratch[1:])  # fmt: skip

    # Eq. (40): M_J = (J^-T M_A J^-1 + M_m) / s^2, C_J = J^-T (B - M_A J^-1 J_dot) J^-1 / s^2,
    # G_J = J^-T g_A / s.
    s2 = s * s
    _mat_mul(M_A, Jinv, tmp)  # M_A J^-1
    _mat_mul(tmp, Jdot, t1)  # M_A J^-1 J_dot
    for a in range(3):
        for b in range(3):
            t1[a, b] = Bm[a, b] - t1[a, b]
    _mat_mul(t1, Jinv, Jv)  # (B - M_A J^-1 J_dot) J^-1
    rotor = pvec[P_ROTOR_MASS]
    for a in range(3):
        for b in range(3):
            m_ab = 0.0
            c_ab = 0.0
            for k in range(3):
                m_ab += Jinv[k, a] * tmp[k, b]
                c_ab += Jinv[k, a] * Jv[k, b]
            M_out[a, b] = (m_ab + (rotor if a == b else 0.0)) / s2
            C_out[a, b] = c_ab / s2
        G_out[a] = (Jinv[0, a] * gA[0] + Jinv[1, a] * gA[1] + Jinv[2, a] * gA[2]) / s


@njit(**_JIT)
def model_terms_from_encoders(
    theta3, theta_dot3, theta_c, theta_a, exact, pvec, r_state, M_out, C_out, G_out
):
    """FK from motor angles theta3 (rad), then M_J, C_J, G_J: the controller's single call.

    q = theta3 / s solves limb_lengths(r_A) = q by Newton from ``r_state`` (m, the warm start),
    which is overwritten with r_A on success and left unchanged on failure; then
    joint_space_terms_fast(r_A, theta_dot3, ...) fills M_out, C_out, G_out (unchanged on
    failure).

    Returns:
        The number of Newton updates (>= 0), or STATUS_NOT_CONVERGED.
    """
    if theta3.shape[0] < 3 or r_state.shape[0] != 3 or pvec.shape[0] != N_PARAMS:
        raise ValueError("model_terms_from_encoders: theta3, r_state need 3 entries, pvec N_PARAMS")
    s = pvec[P_SCREW_RATIO]
    r = np.empty(3)
    r[0], r[1], r[2] = r_state[0], r_state[1], r_state[2]
    status = _fk_solve(theta3[0] / s, theta3[1] / s, theta3[2] / s, r, pvec)
    if status < 0:
        return status
    r_state[0], r_state[1], r_state[2] = r[0], r[1], r[2]
    joint_space_terms_fast(r, theta_dot3, theta_c, theta_a, exact, pvec, M_out, C_out, G_out)
    return status


@njit(**_JIT)
def _terms_from_joint_vectors(joints5, rates5, exact, pvec, r_state, M_out, C_out, G_out):
    """model_terms_from_encoders on the 5-joint vectors (theta_1..3, theta_C, theta_A)."""
    if joints5.shape[0] != 5 or rates5.shape[0] != 5:
        raise ValueError("FastModel.terms: joints and rates must have 5 entries")
    return model_terms_from_encoders(
        joints5, rates5, joints5[3], joints5[4], exact, pvec, r_state, M_out, C_out, G_out
    )


@njit(**_JIT)
def torques_batch(r_A, theta_dot, theta_ddot, theta_c, theta_a, exact, pvec):
    """tau = M_J theta_ddot + C_J theta_dot + G_J (N m) along N samples.

    Args:
        r_A, theta_dot, theta_ddot: (N, 3) platform positions (m), motor rates (rad/s) and
            accelerations (rad/s^2).
        theta_c, theta_a: (N,) wrist angles (rad).
        exact: variant "exact" (True) or "paper" (False).
        pvec: parameter vector of pack_parameters.

    Returns:
        (N, 3) motor torques (N m).
    """
    n = r_A.shape[0]
    if (
        r_A.shape[1] != 3
        or theta_dot.shape[0] != n
        or theta_dot.shape[1] != 3
        or theta_ddot.shape[0] != n
        or theta_ddot.shape[1] != 3
        or theta_c.shape[0] != n
        or theta_a.shape[0] != n
    ):
        raise ValueError("torques_batch: r_A, theta_dot, theta_ddot (N, 3); theta_c, theta_a (N,)")
    tau = np.empty((n, 3))
    M = np.empty((3, 3))
    C = np.empty((3, 3))
    G = np.empty(3)
    for k in range(n):
        joint_space_terms_fast(r_A[k], theta_dot[k], theta_c[k], theta_a[k], exact, pvec, M, C, G)
        for a in range(3):
            tau[k, a] = (
                M[a, 0] * theta_ddot[k, 0] + M[a, 1] * theta_ddot[k, 1] + M[a, 2] * theta_ddot[k, 2]
                + C[a, 0] * theta_dot[k, 0] + C[a, 1] * theta_dot[k, 1] + C[a, 2] * theta_dot[k, 2]
                + G[a]
            )  # fmt: skip
    return tau


# ------------------------------------------------------------------------------------------
# Python handle.
# ------------------------------------------------------------------------------------------
class FastModel:
    """The compiled model with its parameters, FK warm start and output buffers.

    Args:
        params: robot parameters (packed once; a perturbed set needs no recompilation).
        variant: "exact" or "paper" (see trimule_mj.model.dynamics).
        r_guess: initial FK warm start r_A (m); the workspace centre (0, 0, q4_mid) if omitted.

    Raises:
        ValueError: unknown variant name.

    Construction runs one evaluation at the warm start, so the compile (first process) or the
    load from numba's on-disk cache happens here and not in the first control step.
    """

    def __init__(
        self,
        params: TriMuleParameters = TRIMULE,
        variant: str = "exact",
        r_guess: npt.ArrayLike | None = None,
    ) -> None:
        check_variant(variant)
        self.params = params
        self.variant = variant
        self._exact = variant == "exact"
        self._pvec = pack_parameters(params)
        self._s = params.screw_ratio
        self._r = (
            params.workspace_centre
            if r_guess is None
            else np.array(r_guess, dtype=np.float64).reshape(3)
        )
        self._M = np.zeros((3, 3))
        self._C = np.zeros((3, 3))
        self._G = np.zeros(3)
        start = self._r.copy()
        joints = np.r_[self._s * kin.limb_lengths(start, params), 0.0, 1.0]
        self.terms(joints, np.zeros(5))
        self._r[:] = start

    @property
    def parameter_vector(self) -> np.ndarray:
        """The packed parameter vector (a copy)."""
        return self._pvec.copy()

    @property
    def r_A(self) -> np.ndarray:
        """Platform position (m) of the last successful FK, i.e. the warm start (a copy)."""
        return self._r.copy()

    def reset(self, r_guess: npt.ArrayLike) -> None:
        """Set the FK warm start to r_guess (m), e.g. after a jump in the state."""
        self._r[:] = np.asarray(r_guess, dtype=np.float64).reshape(3)

    def terms(
        self, joints5: npt.ArrayLike, rates5: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M_J, C_J, G_J) of eq. (40) from encoder values: the per-control-step call.

        Args:
            joints5: (5,) joint positions theta_1..3, theta_C, theta_A (rad).
            rates5: (5,) joint rates (rad/s); only the motor rates theta_dot_1..3 enter.

        Returns:
            (M_J (3, 3), C_J (3, 3), G_J (3,)). These are this object's own preallocated
            arrays, overwritten by the next call: copy them to keep them.

        Raises:
            ConvergenceError: the forward kinematics did not converge (the message names the
            limb lengths); the warm start and the previous outputs are left unchanged.
        """
        if type(joints5) is not np.ndarray or joints5.dtype != np.float64:
            joints5 = np.asarray(joints5, dtype=np.float64)
        if type(rates5) is not np.ndarray or rates5.dtype != np.float64:
            rates5 = np.asarray(rates5, dtype=np.float64)
        status = _terms_from_joint_vectors(
            joints5, rates5, self._exact, self._pvec, self._r, self._M, self._C, self._G
        )
        if status < 0:
            q = [float(x) / self._s for x in joints5[:3]]
            raise ConvergenceError(
                f"forward kinematics did not converge for limb lengths {q} m "
                f"(motor angles {[float(x) for x in joints5[:3]]} rad) within "
                f"{FK_MAX_ITERATIONS} Newton iterations from r_A = {self._r.tolist()} m"
            )
        return self._M, self._C, self._G

    def torque(self, joints5: npt.ArrayLike, rates5: npt.ArrayLike, theta_ddot3: npt.ArrayLike):
        """Motor torques M_J theta_ddot + C_J theta_dot + G_J (N m) at an encoder state."""
        M, C, G = self.terms(joints5, rates5)
        rates = np.asarray(rates5, dtype=np.float64)
        return M @ np.asarray(theta_ddot3, dtype=np.float64) + C @ rates[:3] + G
