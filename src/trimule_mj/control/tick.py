"""One control tick, compiled: encoders in, torques out, traces recorded.

MuJoCo calls the control callback at every physics step; at each control tick the callback
makes this single compiled call, which reads the five encoders (never any other plant state),
evaluates the analytic model through forward kinematics, runs the law (the same compiled
functions the law classes call), the wrist PID, the saturation and the disturbance, and writes
``d.ctrl``, ``d.qfrc_applied`` and one row of the trace buffer.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trimule_mj.control.msmc import LAW_ID as MSMC_ID
from trimule_mj.control.msmc import msmc_epsilon
from trimule_mj.control.pid import LAW_ID as PID_ID
from trimule_mj.control.pid import pid_torque
from trimule_mj.control.smc import smc_torque
from trimule_mj.model.compiled import model_terms_from_encoders

# Columns of the trace buffer (one row per tick).
COL_THETA = 0
COL_THETA_DOT = 5
COL_S = 10
COL_EPS = 13
COL_TAU = 16
COL_CLOSURE = 21
"""Loop-closure residual (m): the largest distance between the paired A_i sites."""
COL_QPOS = 22
"""qpos of the plant (nq columns): recorded for the viewer only."""

OK = 0
DIVERGED = 1
FK_FAILED = 2


@njit(cache=True, error_model="numpy")
def control_tick(
    k, qpos, qvel, ctrl, qfrc_applied, adr, scale, ref, ref_dot, ref_ddot, disturbance,
    law_id, gains, wrist_gains, integral, limits, exact, pvec, r_state, divergence_limit,
    M_J, C_J, G_J, rows, dt, site_xpos, site_pairs, tool_force, xfrc_applied, xipos,
    tool_site, tool_body,
):  # fmt: skip
    """Run control tick k; returns OK, DIVERGED or FK_FAILED.

    Args:
        k: tick index into the reference (ref, ref_dot, ref_ddot: (n, 5)) and disturbance (n, 3).
        qpos, qvel: the plant's state arrays; only the actuated entries are read.
        ctrl, qfrc_applied: the plant's input arrays, written.
        adr: (10,) int: qpos addresses (5) then dof addresses (5) of the actuated joints.
        scale: (5,) encoder scale (2 pi / p on the slides, 1 on the wrist).
        law_id, gains: the active law and its flat gains; wrist_gains: (kp, ki, kd, limit).
        integral: (5,) PID integrators (active then wrist), updated.
        limits: (5,) torque limits (N m). exact: model variant. pvec, r_state: model
            parameters and the forward-kinematics warm start (updated).
        divergence_limit: |e| (rad) beyond which the run has diverged.
        M_J, C_J, G_J: scratch for the model terms. rows: (n, COL_QPOS + nq) trace buffer.
        dt: control period (s), for the integrators.
        site_xpos, site_pairs: the plant's site positions and the (3, 2) site ids of the
            connects, for the loop-closure trace (a plant reading for the record only; the
            controller never sees it).
        tool_force: (n, 3) force on the tool tip (N, B4-xyz), applied to ``tool_body`` through
            ``xfrc_applied`` (force at its centre of mass plus the moment of the offset to the
            ``tool_site`` position read from site_xpos, centre of mass from xipos).
    """
    theta = np.empty(5)
    theta_dot = np.empty(5)
    e = np.empty(5)
    e_dot = np.empty(5)
    for j in range(5):
        theta[j] = qpos[adr[j]] * scale[j]
        theta_dot[j] = qvel[adr[5 + j]] * scale[j]
        e[j] = theta[j] - ref[k, j]
        e_dot[j] = theta_dot[j] - ref_dot[k, j]
    for j in range(3):
        if not (abs(e[j]) < divergence_limit):
            return DIVERGED
    tau = np.empty(5)
    s = np.full(3, np.nan)
    eps = np.full(3, np.nan)
    if law_id == PID_ID:
        pid_torque(e[:3], e_dot[:3], integral[:3], gains[0:3], gains[3:6], gains[6:9], gains[9],
                   dt, tau[:3])  # fmt: skip
    else:
        status = model_terms_from_encoders(theta[:3], theta_dot[:3], theta[3], theta[4], exact,
                                           pvec, r_state, M_J, C_J, G_J)  # fmt: skip
        if status < 0:
            return FK_FAILED
        C, kk = gains[0:3], gains[3:6]
        if law_id == MSMC_ID:
            for j in range(3):
                s[j] = C[j] * e[j] + e_dot[j]
            msmc_epsilon(e[:3], s, gains[6:9], gains[9:12], eps)
        else:
            eps[:] = gains[6:9]
        smc_torque(e[:3], e_dot[:3], theta_dot[:3], ref_ddot[k, :3], M_J, C_J, G_J, C, kk, eps,
                   s, tau[:3])  # fmt: skip
    pid_torque(e[3:], e_dot[3:], integral[3:], wrist_gains[0:2], wrist_gains[2:4],
               wrist_gains[4:6], wrist_gains[6], dt, tau[3:])  # fmt: skip
    for j in range(5):
        tau[j] = min(max(tau[j], -limits[j]), limits[j])
        ctrl[j] = tau[j]
        rows[k, COL_THETA + j] = theta[j]
        rows[k, COL_THETA_DOT + j] = theta_dot[j]
        rows[k, COL_TAU + j] = tau[j]
    fx, fy, fz = tool_force[k, 0], tool_force[k, 1], tool_force[k, 2]
    rx = site_xpos[tool_site, 0] - xipos[tool_body, 0]
    ry = site_xpos[tool_site, 1] - xipos[tool_body, 1]
    rz = site_xpos[tool_site, 2] - xipos[tool_body, 2]
    xfrc_applied[tool_body, 0] = fx
    xfrc_applied[tool_body, 1] = fy
    xfrc_applied[tool_body, 2] = fz
    xfrc_applied[tool_body, 3] = ry * fz - rz * fy
    xfrc_applied[tool_body, 4] = rz * fx - rx * fz
    xfrc_applied[tool_body, 5] = rx * fy - ry * fx
    for j in range(3):
        qfrc_applied[adr[5 + j]] = scale[j] * disturbance[k, j]
        rows[k, COL_S + j] = s[j]
        rows[k, COL_EPS + j] = eps[j]
    for j in range(qpos.shape[0]):
        rows[k, COL_QPOS + j] = qpos[j]
    worst = 0.0
    for c in range(site_pairs.shape[0]):
        a, b = site_pairs[c, 0], site_pairs[c, 1]
        dx = site_xpos[a, 0] - site_xpos[b, 0]
        dy = site_xpos[a, 1] - site_xpos[b, 1]
        dz = site_xpos[a, 2] - site_xpos[b, 2]
        worst = max(worst, math.sqrt(dx * dx + dy * dy + dz * dz))
    rows[k, COL_CLOSURE] = worst
    if not math.isfinite(tau[0] + tau[1] + tau[2]):
        return DIVERGED
    return OK
