"""Compiled virtual-work model: M_J, C_J, G_J of eq. (40) and the torques along a motion.

The mathematics of :func:`trimule_mj.model.dynamics.body_terms` and
:func:`trimule_mj.model.dynamics.joint_space_terms_at` (the readable reference) transcribed to
scalar loops over fixed 3 x 3 arrays. Units: m, rad, s, kg, N m.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit

from trimule_mj.jit import JIT
from trimule_mj.model.compiled.kinematics import (
    fk_newton,
    limb_frames,
    limb_geometry,
    platform_point,
    spin_matrix,
    wrist_frames,
)
from trimule_mj.model.compiled.layout import (
    N_PARAMS,
    P_A_AXIS,
    P_A_AXIS_COM,
    P_C_AXIS,
    P_C_AXIS_COM,
    P_D4,
    P_D_OSC,
    P_D_ROD,
    P_GRAVITY,
    P_L4,
    P_OSC,
    P_PASSIVE,
    P_PLATFORM,
    P_ROD,
    P_ROTOR_MASS,
    P_SCREW_RATIO,
)
from trimule_mj.model.compiled.linalg import (
    inv3,
    mat_mul,
    mat_vec,
    skew,
    skew_mul,
    stack_3,
    stack_14x9,
    stack_47x9,
)


@njit(**JIT)
def add_translation(
    m: float,
    Jv: np.ndarray,
    Jvd: np.ndarray,
    pvec: np.ndarray,
    M_A: np.ndarray,
    B: np.ndarray,
    gA: np.ndarray,
) -> None:
    """Add a body's translational share to M_A, B and g_A (dynamics.joint_space_terms_at's
    loop): m J_v^T J_v, m J_v^T J_v_dot and -m J_v^T g, for mass m (kg) and the Jacobians J_v,
    J_v_dot that map v_A to its centre-of-mass velocity."""
    mg = m * pvec[P_GRAVITY]
    for a in range(3):
        for b in range(3):
            M_A[a, b] += m * (Jv[0, a] * Jv[0, b] + Jv[1, a] * Jv[1, b] + Jv[2, a] * Jv[2, b])
            B[a, b] += m * (Jv[0, a] * Jvd[0, b] + Jv[1, a] * Jvd[1, b] + Jv[2, a] * Jvd[2, b])
        # g_A -= m J_v^T g with g = (0, -|g|, 0).
        gA[a] += mg * Jv[1, a]


@njit(**JIT)
def add_rotation(
    d0: float,
    d1: float,
    d2: float,
    R_b: np.ndarray,
    Jw: np.ndarray,
    Jwd: np.ndarray,
    v: np.ndarray,
    exact: bool,
    M_A: np.ndarray,
    B: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """Add the rotational share to M_A and B: J_w^T I J_w and J_w^T (I J_w_dot + [omega x] I
    J_w), omega = J_w v_A (the gyroscopic term in the exact variant only).

    I = R_b diag(d0, d1, d2) R_b^T (kg m^2) is the inertia about the centre of mass in the
    frame R_b. Bodies that share R_b and J_w (the two links of a limb; the passive link and the
    platform) enter once with their principal inertias summed: the share is linear in I.
    ``tmp`` is a (4, 3, 3) scratch.
    """
    I = tmp[0]  # noqa: E741 - I is the inertia, as in the paper
    IJw = tmp[1]
    IJwd = tmp[2]
    gyro = tmp[3]
    for a in range(3):
        x0, x1, x2 = R_b[a, 0] * d0, R_b[a, 1] * d1, R_b[a, 2] * d2
        for b in range(3):
            I[a, b] = x0 * R_b[b, 0] + x1 * R_b[b, 1] + x2 * R_b[b, 2]
    mat_mul(I, Jw, IJw)
    mat_mul(I, Jwd, IJwd)
    if exact:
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
    for a in range(3):
        for b in range(3):
            M_A[a, b] += Jw[0, a] * IJw[0, b] + Jw[1, a] * IJw[1, b] + Jw[2, a] * IJw[2, b]
            B[a, b] += Jw[0, a] * gyro[0, b] + Jw[1, a] * gyro[1, b] + Jw[2, a] * gyro[2, b]


@njit(**JIT)
def joint_space_terms_fast(
    r_A: np.ndarray,
    theta_dot: np.ndarray,
    theta_c: float,
    theta_a: float,
    exact: bool,
    pvec: np.ndarray,
    M_out: np.ndarray,
    C_out: np.ndarray,
    G_out: np.ndarray,
) -> None:
    """M_J, C_J (3, 3) and G_J (3,) of eq. (40) at r_A (m), motor rates theta_dot (rad/s).

    The mathematics of dynamics.joint_space_terms_at with variant "exact" (exact=True: the
    Hooke-joint spins and the gyroscopic terms) or "paper" (exact=False), written into the
    preallocated M_out, C_out, G_out. Wrist angles theta_c, theta_a (rad) are frozen.
    """
    if r_A.shape[0] != 3 or theta_dot.shape[0] < 3 or pvec.shape[0] != N_PARAMS:
        raise ValueError("joint_space_terms_fast: r_A, theta_dot need 3 entries, pvec N_PARAMS")
    # terms_in starts with the Newton FK: handed r_A's own limb lengths, it stops before the
    # first update (residual 0) with r_A unchanged, so one compiled body serves both entries.
    m = carray(stack_14x9(), (14, 3, 3))
    q = m[13, 1]
    limb_geometry(
        r_A, True, pvec, m[13, 0], m[0], m[1], m[2], m[3], m[4], m[5], q, m[6:9], m[9], m[10]
    )
    r = carray(stack_3(), (3,))
    r[0], r[1], r[2] = r_A[0], r_A[1], r_A[2]
    terms_in(r, theta_dot, theta_c, theta_a, exact, pvec, q[0], q[1], q[2], M_out, C_out, G_out)


@njit(**JIT)
def terms_in(
    r_A: np.ndarray,
    theta_dot: np.ndarray,
    theta_c: float,
    theta_a: float,
    exact: bool,
    pvec: np.ndarray,
    q0: float,
    q1: float,
    q2: float,
    M_out: np.ndarray,
    C_out: np.ndarray,
    G_out: np.ndarray,
) -> int:
    """The Newton FK to limb lengths q0..q2 (m) from the warm start r_A (overwritten with the
    solution), then :func:`joint_space_terms_fast` there.

    Returns the FK's status; on an FK failure nothing else is computed. The FK runs in the
    terms' own scratch and leaves it holding the exact variant's limb geometry at the
    solution, which the exact variant then uses as is.
    """
    # One stack scratch for every intermediate: the position level's 22 matrices and tmp
    # (w4 and q in the vector rows), 21 rate-level matrices and 7 vectors.
    m = carray(stack_47x9(), (47, 3, 3))
    R, K4, S4, Jw4, ag, w, JvA, J = m[0], m[1], m[2], m[3], m[4], m[5], m[6:9], m[9]
    K, S, Jw, Rl, tmp = m[10:13], m[13:16], m[16:19], m[19:22], m[22]
    mats = m[23:44]
    w4, q = m[44, 0], m[44, 1]
    vecs = (m[44, 2], m[45, 0], m[45, 1], m[45, 2], m[46, 0], m[46, 1], m[46, 2])
    Jinv, K4d, S4d, Jw4d, Jdot, JvAd, Kd, Sd = (
        mats[0],
        mats[1],
        mats[2],
        mats[3],
        mats[4],
        mats[5],
        mats[6],
        mats[7],
    )
    Jwd, Jv, Jvd, t1, RC, RAb, M_A, Bm = (
        mats[8],
        mats[9],
        mats[10],
        mats[11],
        mats[12],
        mats[13],
        mats[14],
        mats[15],
    )
    scratch = mats[16:21]  # [0]: [w x] J_w; [1:]: add_rotation's scratch
    v, w4d, omega, gA, vAi, wd, c = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4], vecs[5], vecs[6]
    status = fk_newton(q0, q1, q2, r_A, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, tmp, Jinv)
    if status < 0:
        return status
    # Position level (module_kinematics at v_A = 0).
    if exact:
        q4 = math.sqrt(r_A[0] * r_A[0] + r_A[1] * r_A[1] + r_A[2] * r_A[2])
    else:
        q4 = limb_geometry(r_A, exact, pvec, w4, R, K4, S4, Jw4, ag, w, q, JvA, J, tmp)
    limb_frames(exact, w, q, JvA, K, S, Jw, Rl, tmp)
    M_A[:] = 0.0
    Bm[:] = 0.0
    gA[:] = 0.0

    # v_A = J^-1 theta_dot / s.
    s = pvec[P_SCREW_RATIO]
    inv3(J, Jinv)
    td0, td1, td2 = theta_dot[0] / s, theta_dot[1] / s, theta_dot[2] / s
    for j in range(3):
        v[j] = Jinv[j, 0] * td0 + Jinv[j, 1] * td1 + Jinv[j, 2] * td2

    # Rate level of the passive limb and the platform (eq. 6).
    q4_dot = w4[0] * v[0] + w4[1] * v[1] + w4[2] * v[2]
    for j in range(3):
        w4d[j] = (v[j] - q4_dot * w4[j]) / q4
    spin_matrix(w4, w4d, exact, K4, K4d)
    skew(w4d, 1.0 / q4, S4d)
    skew(w4, q4_dot / q4**2, tmp)
    for a in range(3):
        for b in range(3):
            S4d[a, b] -= tmp[a, b]
    mat_mul(K4d, S4, Jw4d)
    mat_mul(K4, S4d, tmp)
    for a in range(3):
        for b in range(3):
            Jw4d[a, b] += tmp[a, b]
    mat_vec(Jw4, v, omega)

    d_rod = pvec[P_D_ROD]
    d_osc = pvec[P_D_OSC]
    for i in range(3):
        # Acceleration-level Jacobian of A_i: J_vAi_dot.
        platform_point(ag[i], omega, Jw4, Jw4d, t1, JvAd)
        mat_vec(JvA[i], v, vAi)
        wi = w[i]
        qi = q[i]
        qi_dot = wi[0] * vAi[0] + wi[1] * vAi[1] + wi[2] * vAi[2]
        for j in range(3):
            wd[j] = (vAi[j] - qi_dot * wi[j]) / qi
        for b in range(3):
            Jdot[i, b] = (
                wd[0] * JvA[i, 0, b]
                + wd[1] * JvA[i, 1, b]
                + wd[2] * JvA[i, 2, b]
                + wi[0] * JvAd[0, b]
                + wi[1] * JvAd[1, b]
                + wi[2] * JvAd[2, b]
            )
        # J_wi_dot = K_dot S J_vA + K S_dot J_vA + K S J_vA_dot.
        spin_matrix(wi, wd, exact, K[i], Kd)
        skew(wd, 1.0 / qi, Sd)
        skew(wi, qi_dot / qi**2, tmp)
        for a in range(3):
            for b in range(3):
                Sd[a, b] -= tmp[a, b]
        mat_mul(Kd, S[i], tmp)
        mat_mul(K[i], Sd, t1)
        for a in range(3):
            for b in range(3):
                tmp[a, b] += t1[a, b]
        mat_mul(tmp, JvA[i], Jwd)
        mat_mul(K[i], S[i], tmp)
        mat_mul(tmp, JvAd, t1)
        for a in range(3):
            for b in range(3):
                Jwd[a, b] += t1[a, b]
        # [w x] J_wi, [w_dot x] J_wi + [w x] J_wi_dot.
        wxJw = scratch[0]
        skew_mul(wi, Jw[i], wxJw)
        skew_mul(wd, Jw[i], tmp)
        skew_mul(wi, Jwd, t1)
        for a in range(3):
            for b in range(3):
                tmp[a, b] += t1[a, b]
        # Oscillating link, centre D'_i = b_i + d' w_i (turns about B_i).
        for a in range(3):
            for b in range(3):
                Jv[a, b] = -d_osc * wxJw[a, b]
                Jvd[a, b] = -d_osc * tmp[a, b]
        add_translation(pvec[P_OSC], Jv, Jvd, pvec, M_A, Bm, gA)
        # Stretchable link, eq. (19): D_i = b_i + (q_i - d_i) w_i.
        lever = d_rod - qi
        for a in range(3):
            for b in range(3):
                Jv[a, b] = wi[a] * J[i, b] + lever * wxJw[a, b]
                Jvd[a, b] = (
                    wd[a] * J[i, b] + wi[a] * Jdot[i, b] - qi_dot * wxJw[a, b] + lever * tmp[a, b]
                )
        add_translation(pvec[P_ROD], Jv, Jvd, pvec, M_A, Bm, gA)
        # Both links turn with J_wi in the frame R_i.
        add_rotation(
            pvec[P_OSC + 1] + pvec[P_ROD + 1],
            pvec[P_OSC + 2] + pvec[P_ROD + 2],
            pvec[P_OSC + 3] + pvec[P_ROD + 3],
            Rl[i],
            Jw[i],
            Jwd,
            v,
            exact,
            M_A,
            Bm,
            scratch[1:],
        )

    # Passive link, eq. (17): D4 = (q4 - d4) w4.
    lever4 = pvec[P_D4] - q4
    wxJw = scratch[0]
    skew_mul(w4, Jw4, wxJw)
    skew_mul(w4d, Jw4, tmp)
    skew_mul(w4, Jw4d, t1)
    for a in range(3):
        for b in range(3):
            Jv[a, b] = w4[a] * w4[b] + lever4 * wxJw[a, b]
            Jvd[a, b] = (
                w4d[a] * w4[b]
                + w4[a] * w4d[b]
                - q4_dot * wxJw[a, b]
                + lever4 * (tmp[a, b] + t1[a, b])
            )
    add_translation(pvec[P_PASSIVE], Jv, Jvd, pvec, M_A, Bm, gA)

    # Platform and the wrist lumped on it (assumption 4).
    wrist_frames(R, theta_c, theta_a, RC, RAb)
    l4 = pvec[P_L4]
    c[:] = 0.0
    platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    add_translation(pvec[P_PLATFORM], Jv, Jvd, pvec, M_A, Bm, gA)
    # The passive link and the platform turn with J_w4 in the frame R.
    add_rotation(
        pvec[P_PASSIVE + 1] + pvec[P_PLATFORM + 1],
        pvec[P_PASSIVE + 2] + pvec[P_PLATFORM + 2],
        pvec[P_PASSIVE + 3] + pvec[P_PLATFORM + 3],
        R,
        Jw4,
        Jw4d,
        v,
        exact,
        M_A,
        Bm,
        scratch[1:],
    )
    for j in range(3):
        c[j] = l4 * R[j, 2] - pvec[P_C_AXIS_COM] * w4[j]
    platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    add_translation(pvec[P_C_AXIS], Jv, Jvd, pvec, M_A, Bm, gA)
    add_rotation(
        pvec[P_C_AXIS + 1],
        pvec[P_C_AXIS + 2],
        pvec[P_C_AXIS + 3],
        RC,
        Jw4,
        Jw4d,
        v,
        exact,
        M_A,
        Bm,
        scratch[1:],
    )
    for j in range(3):
        c[j] = l4 * R[j, 2] + pvec[P_A_AXIS_COM] * RAb[j, 2]
    platform_point(c, omega, Jw4, Jw4d, Jv, Jvd)
    add_translation(pvec[P_A_AXIS], Jv, Jvd, pvec, M_A, Bm, gA)
    add_rotation(
        pvec[P_A_AXIS + 1],
        pvec[P_A_AXIS + 2],
        pvec[P_A_AXIS + 3],
        RAb,
        Jw4,
        Jw4d,
        v,
        exact,
        M_A,
        Bm,
        scratch[1:],
    )

    # Eq. (40): M_J = (J^-T M_A J^-1 + M_m) / s^2, C_J = J^-T (B - M_A J^-1 J_dot) J^-1 / s^2,
    # G_J = J^-T g_A / s.
    s2 = s * s
    mat_mul(M_A, Jinv, tmp)  # M_A J^-1
    mat_mul(tmp, Jdot, t1)  # M_A J^-1 J_dot
    for a in range(3):
        for b in range(3):
            t1[a, b] = Bm[a, b] - t1[a, b]
    mat_mul(t1, Jinv, Jv)  # (B - M_A J^-1 J_dot) J^-1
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
    return status


@njit(**JIT)
def model_terms_from_encoders(
    theta3: np.ndarray,
    theta_dot3: np.ndarray,
    theta_c: float,
    theta_a: float,
    exact: bool,
    pvec: np.ndarray,
    r_state: np.ndarray,
    M_out: np.ndarray,
    C_out: np.ndarray,
    G_out: np.ndarray,
) -> int:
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
    r = carray(stack_3(), (3,))
    r[0], r[1], r[2] = r_state[0], r_state[1], r_state[2]
    status = terms_in(
        r,
        theta_dot3,
        theta_c,
        theta_a,
        exact,
        pvec,
        theta3[0] / s,
        theta3[1] / s,
        theta3[2] / s,
        M_out,
        C_out,
        G_out,
    )
    if status < 0:
        return status
    r_state[0], r_state[1], r_state[2] = r[0], r[1], r[2]
    return status


@njit(**JIT)
def terms_from_joint_vectors(
    joints5: np.ndarray,
    rates5: np.ndarray,
    exact: bool,
    pvec: np.ndarray,
    r_state: np.ndarray,
    M_out: np.ndarray,
    C_out: np.ndarray,
    G_out: np.ndarray,
) -> int:
    """model_terms_from_encoders on the 5-joint vectors (theta_1..3, theta_C, theta_A)."""
    if joints5.shape[0] != 5 or rates5.shape[0] != 5:
        raise ValueError("FastModel.terms: joints and rates must have 5 entries")
    return model_terms_from_encoders(
        joints5, rates5, joints5[3], joints5[4], exact, pvec, r_state, M_out, C_out, G_out
    )


@njit(**JIT)
def torques_batch(
    r_A: np.ndarray,
    theta_dot: np.ndarray,
    theta_ddot: np.ndarray,
    theta_c: np.ndarray,
    theta_a: np.ndarray,
    exact: bool,
    pvec: np.ndarray,
) -> np.ndarray:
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
                M[a, 0] * theta_ddot[k, 0]
                + M[a, 1] * theta_ddot[k, 1]
                + M[a, 2] * theta_ddot[k, 2]
                + C[a, 0] * theta_dot[k, 0]
                + C[a, 1] * theta_dot[k, 1]
                + C[a, 2] * theta_dot[k, 2]
                + G[a]
            )
    return tau
