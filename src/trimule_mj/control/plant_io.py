"""The plant side of a control tick, compiled: encoders in; torques, disturbance, tool force out.

Two kernels bracket every law: :func:`sense` reads the five encoders (never any other plant
state), fills the law's observation vector (evaluating the analytic model through forward
kinematics when the law uses it) and checks for divergence; :func:`actuate` takes the law's
torques, checks them, adds the wrist PID, saturates, writes ``ctrl``, the disturbance
torques into ``qfrc_applied`` and the milling force into ``xfrc_applied``, and one trace row
with the loop-closure residual. Besides the MjData arrays they take four named arrays (few
arguments: each costs the Python-to-machine-code call about 0.3 us, and this call is made
1000 times per simulated second):

* ``icfg`` (int64, slots ``I_*``): addresses and switches of the run;
* ``consts`` (float64, slots ``F_*``): the run's constants, with the wrist gains, the model
  parameter vector and the law's gains at the end (``F_LAW_GAINS``);
* ``schedule`` (n, N_SCHEDULE): per tick, the reference, disturbance and tool force
  (columns ``S_*``); ``rows`` (n, COL_QPOS + nq): the trace buffer (columns ``COL_*``);
* ``work`` (float64, slots ``K_*``): what changes from tick to tick: the observation and
  output vectors, the FK warm start, the model terms, the wrist integrators and, from
  ``K_LAW_STATE`` on, the law's state.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.observation import (
    N_OBS,
    N_OUT,
    O_C_J,
    O_DT,
    O_E,
    O_E_DOT,
    O_G_J,
    O_M_J,
    O_T,
    O_THETA,
    O_THETA_DOT,
    O_THETA_R,
    O_THETA_R_DDOT,
    O_THETA_R_DOT,
    OUT_EPS,
    OUT_S,
    OUT_TAU,
)
from trimule_mj.control.pid import N_WRIST_GAINS, W_INTEGRAL_LIMIT, W_KD, W_KI, W_KP, pid_torque
from trimule_mj.jit import JIT
from trimule_mj.model.compiled import N_PARAMS, model_terms_from_encoders

COL_THETA = 0
"""5 columns of the trace buffer: encoder angles (rad)."""
COL_THETA_DOT = 5
"""5 columns: encoder rates (rad/s)."""
COL_S = 10
"""3 columns: the law's sliding variable (rad/s) or NaN."""
COL_EPS = 13
"""3 columns: the law's switching gain (rad/s^2) or NaN."""
COL_TAU = 16
"""5 columns: the saturated torques sent to the drives (N m)."""
COL_CLOSURE = 21
"""Loop-closure residual (m): the largest distance between the paired A_i sites."""
COL_TIP = 22
"""3 columns: the plant's tool-tip position (m), the site of ``I_TOOL_SITE`` (metrics only)."""
COL_AXIS = 25
"""3 columns: the plant's tool axis, that site's z axis (unit; metrics only)."""
COL_QPOS = 28
"""qpos of the plant (nq columns): recorded for the viewer only."""

I_QPOS_ADR = 0
"""5 entries of ``icfg``: qpos addresses of the actuated joints."""
I_DOF_ADR = 5
"""5 entries: their dof addresses."""
I_TOOL_SITE = 10
"""Site id of the tool tip, where the milling force acts."""
I_TOOL_BODY = 11
"""Body id the milling force is applied to (through xfrc_applied)."""
I_USES_MODEL = 12
"""1 if the law reads M_J, C_J, G_J (the model is evaluated), else 0."""
I_EXACT = 13
"""1 for the exact model variant, 0 for the paper's."""
I_N_PAIRS = 14
"""Number of connect site pairs checked for loop closure."""
I_SITE_PAIRS = 15
"""2 * n_pairs entries: the site ids of each pair."""

F_SCALE = 0
"""5 entries of ``consts``: encoder scale (2 pi / p on the slides, 1 on the wrist)."""
F_LIMITS = 5
"""5 entries: torque limits (N m)."""
F_DIVERGENCE = 10
"""|e| (rad) beyond which the run has diverged."""
F_DT = 11
"""Control period (s)."""
F_WRIST = 12
"""N_WRIST_GAINS entries: the wrist PID's gains (``W_*`` layout of control/pid.py)."""
F_PVEC = F_WRIST + N_WRIST_GAINS
"""N_PARAMS entries: the analytic model's parameter vector (model/compiled.py)."""
F_LAW_GAINS = F_PVEC + N_PARAMS
"""The law's gain vector, to the end of ``consts``."""

K_OBS = 0
"""N_OBS entries of ``work``: the law's observation vector."""
K_OUT = K_OBS + N_OBS
"""N_OUT entries: the law's output vector."""
K_R_STATE = K_OUT + N_OUT
"""3 entries: the forward-kinematics warm start r_A (m)."""
K_M_J = K_R_STATE + 3
"""9 entries (row-major): M_J scratch."""
K_C_J = K_M_J + 9
"""9 entries: C_J scratch."""
K_G_J = K_C_J + 9
"""3 entries: G_J scratch."""
K_WRIST_INTEGRAL = K_G_J + 3
"""2 entries: the wrist PID's integrators (rad s)."""
K_TAU = K_WRIST_INTEGRAL + 2
"""5 entries: the drive torques scratch (N m) (no allocation in the tick)."""
K_WRIST_E = K_TAU + 5
"""2 entries: the wrist errors scratch (rad)."""
K_WRIST_E_DOT = K_WRIST_E + 2
"""2 entries: the wrist error rates scratch (rad/s)."""
K_LAW_STATE = K_WRIST_E_DOT + 2
"""The law's state vector, to the end of ``work``."""

S_REF = 0
"""5 columns of the schedule: theta_r (rad)."""
S_REF_DOT = 5
"""5 columns: theta_r_dot (rad/s)."""
S_REF_DDOT = 10
"""5 columns: theta_r_ddot (rad/s^2)."""
S_DIST = 15
"""3 columns: disturbance torque on the motors (N m)."""
S_TOOL_FORCE = 18
"""3 columns: force on the tool tip (N, B4-xyz)."""
N_SCHEDULE = 21
"""Columns of the schedule."""

OK = 0
"""Status: the tick ran."""
DIVERGED = 1
"""Status: |e| beyond the divergence limit (or non-finite)."""
FK_FAILED = 2
"""Status: forward kinematics of the encoder angles did not converge."""
BAD_TORQUE = 3
"""Status: the law returned a non-finite torque (the plant was not driven with it)."""


@njit(**JIT)
def sense(k: int, qpos: np.ndarray, qvel: np.ndarray, icfg: np.ndarray, consts: np.ndarray,
          schedule: np.ndarray, rows: np.ndarray, work: np.ndarray) -> int:  # fmt: skip
    """Encoders -> trace row k (angles, rates) and the observation vector; OK or a failure.

    The law's output vector is set to NaN first: what a law leaves unwritten stays NaN.
    """
    for i in range(N_OUT):
        work[K_OUT + i] = np.nan
    obs = work[K_OBS : K_OBS + N_OBS]
    dt = consts[F_DT]
    for j in range(5):
        scale = consts[F_SCALE + j]
        rows[k, COL_THETA + j] = qpos[icfg[I_QPOS_ADR + j]] * scale
        rows[k, COL_THETA_DOT + j] = qvel[icfg[I_DOF_ADR + j]] * scale
    obs[O_T] = k * dt
    obs[O_DT] = dt
    for j in range(3):
        theta, theta_dot = rows[k, COL_THETA + j], rows[k, COL_THETA_DOT + j]
        obs[O_THETA + j] = theta
        obs[O_THETA_DOT + j] = theta_dot
        obs[O_THETA_R + j] = schedule[k, S_REF + j]
        obs[O_THETA_R_DOT + j] = schedule[k, S_REF_DOT + j]
        obs[O_THETA_R_DDOT + j] = schedule[k, S_REF_DDOT + j]
        obs[O_E + j] = theta - schedule[k, S_REF + j]
        obs[O_E_DOT + j] = theta_dot - schedule[k, S_REF_DOT + j]
    for j in range(3):
        if not (abs(obs[O_E + j]) < consts[F_DIVERGENCE]):
            return DIVERGED
    if icfg[I_USES_MODEL] == 0:
        for i in range(O_M_J, N_OBS):
            obs[i] = np.nan
        return OK
    pvec = consts[F_PVEC : F_PVEC + N_PARAMS]
    r_state = work[K_R_STATE : K_R_STATE + 3]
    M_J = work[K_M_J : K_M_J + 9].reshape((3, 3))
    C_J = work[K_C_J : K_C_J + 9].reshape((3, 3))
    G_J = work[K_G_J : K_G_J + 3]
    status = model_terms_from_encoders(obs[O_THETA : O_THETA + 3],
                                       obs[O_THETA_DOT : O_THETA_DOT + 3],
                                       rows[k, COL_THETA + 3], rows[k, COL_THETA + 4],
                                       icfg[I_EXACT] == 1, pvec, r_state, M_J, C_J,
                                       G_J)  # fmt: skip
    if status < 0:
        return FK_FAILED
    for a in range(3):
        for b in range(3):
            obs[O_M_J + 3 * a + b] = M_J[a, b]
            obs[O_C_J + 3 * a + b] = C_J[a, b]
        obs[O_G_J + a] = G_J[a]
    return OK


@njit(**JIT)
def actuate(k: int, qpos: np.ndarray, site_xpos: np.ndarray, site_xmat: np.ndarray,
            xipos: np.ndarray,
            ctrl: np.ndarray, qfrc_applied: np.ndarray, xfrc_applied: np.ndarray,
            icfg: np.ndarray, consts: np.ndarray, schedule: np.ndarray, rows: np.ndarray,
            work: np.ndarray) -> int:  # fmt: skip
    """The law's output -> wrist PID, saturation, ctrl, disturbance, tool force, trace row k.

    The trace row also takes the plant's tool tip and axis from MuJoCo's own kinematics of
    this state (``site_xpos``, ``site_xmat``): what the metrics judge, never seen by a law.
    """
    out = work[K_OUT : K_OUT + N_OUT]
    for j in range(3):
        if not math.isfinite(out[OUT_TAU + j]):
            return BAD_TORQUE
    tau = work[K_TAU : K_TAU + 5]
    for j in range(3):
        tau[j] = out[OUT_TAU + j]
    e = work[K_WRIST_E : K_WRIST_E + 2]
    e_dot = work[K_WRIST_E_DOT : K_WRIST_E_DOT + 2]
    for j in range(2):
        e[j] = rows[k, COL_THETA + 3 + j] - schedule[k, S_REF + 3 + j]
        e_dot[j] = rows[k, COL_THETA_DOT + 3 + j] - schedule[k, S_REF_DOT + 3 + j]
    gains = consts[F_WRIST : F_WRIST + N_WRIST_GAINS]
    integral = work[K_WRIST_INTEGRAL : K_WRIST_INTEGRAL + 2]
    pid_torque(e, e_dot, integral, gains[W_KP : W_KP + 2], gains[W_KI : W_KI + 2],
               gains[W_KD : W_KD + 2], gains[W_INTEGRAL_LIMIT], consts[F_DT], tau[3:])  # fmt: skip
    for j in range(5):
        limit = consts[F_LIMITS + j]
        tau[j] = min(max(tau[j], -limit), limit)
        ctrl[j] = tau[j]
        rows[k, COL_TAU + j] = tau[j]
    site, body = icfg[I_TOOL_SITE], icfg[I_TOOL_BODY]
    f = S_TOOL_FORCE
    fx, fy, fz = schedule[k, f], schedule[k, f + 1], schedule[k, f + 2]
    rx = site_xpos[site, 0] - xipos[body, 0]
    ry = site_xpos[site, 1] - xipos[body, 1]
    rz = site_xpos[site, 2] - xipos[body, 2]
    xfrc_applied[body, 0] = fx
    xfrc_applied[body, 1] = fy
    xfrc_applied[body, 2] = fz
    xfrc_applied[body, 3] = ry * fz - rz * fy
    xfrc_applied[body, 4] = rz * fx - rx * fz
    xfrc_applied[body, 5] = rx * fy - ry * fx
    for j in range(3):
        qfrc_applied[icfg[I_DOF_ADR + j]] = consts[F_SCALE + j] * schedule[k, S_DIST + j]
        rows[k, COL_S + j] = out[OUT_S + j]
        rows[k, COL_EPS + j] = out[OUT_EPS + j]
    for j in range(3):
        rows[k, COL_TIP + j] = site_xpos[site, j]
        rows[k, COL_AXIS + j] = site_xmat[site, 3 * j + 2]
    for j in range(qpos.shape[0]):
        rows[k, COL_QPOS + j] = qpos[j]
    worst = 0.0
    for c in range(icfg[I_N_PAIRS]):
        a, b = icfg[I_SITE_PAIRS + 2 * c], icfg[I_SITE_PAIRS + 2 * c + 1]
        dx = site_xpos[a, 0] - site_xpos[b, 0]
        dy = site_xpos[a, 1] - site_xpos[b, 1]
        dz = site_xpos[a, 2] - site_xpos[b, 2]
        worst = max(worst, math.sqrt(dx * dx + dy * dy + dz * dz))
    rows[k, COL_CLOSURE] = worst
    return OK


def pack_config(qpos_adr: npt.ArrayLike, dof_adr: npt.ArrayLike, tool_site: int,
                tool_body: int, uses_model: bool, exact: bool,
                site_pairs: npt.ArrayLike) -> np.ndarray:  # fmt: skip
    """``icfg``: the actuated joints' qpos and dof addresses (5 each), the tool site and body
    ids, the two switches, and the (n, 2) connect site pairs of the loop-closure check."""
    pairs = np.asarray(site_pairs, dtype=np.int64).reshape(-1, 2)
    head = [tool_site, tool_body, int(uses_model), int(exact), len(pairs)]
    return np.r_[np.asarray(qpos_adr), np.asarray(dof_adr), head, pairs.ravel()].astype(np.int64)


def pack_constants(scale: npt.ArrayLike, limits: npt.ArrayLike, divergence_limit: float,
                   dt: float, wrist_gains: npt.ArrayLike, pvec: npt.ArrayLike,
                   law_gains: npt.ArrayLike) -> np.ndarray:  # fmt: skip
    """``consts``: encoder scale (5), torque limits (5, N m), divergence limit (rad), control
    period (s), wrist gains (``W_*``), the model's parameter vector and the law's gains."""
    law = np.asarray(law_gains, dtype=float).reshape(-1)
    consts = np.zeros(F_LAW_GAINS + len(law))
    consts[F_SCALE : F_SCALE + 5] = scale
    consts[F_LIMITS : F_LIMITS + 5] = limits
    consts[F_DIVERGENCE], consts[F_DT] = divergence_limit, dt
    consts[F_WRIST:F_PVEC] = wrist_gains
    consts[F_PVEC:F_LAW_GAINS] = pvec
    consts[F_LAW_GAINS:] = law
    return consts


def pack_work(r_state: npt.ArrayLike, wrist_integral: npt.ArrayLike,
              law_state: npt.ArrayLike) -> np.ndarray:  # fmt: skip
    """``work``: zeros, with the FK warm start r_A (m), the wrist integrators (rad s) and the
    law's state in their slots."""
    state = np.asarray(law_state, dtype=float).reshape(-1)
    work = np.zeros(K_LAW_STATE + len(state))
    work[K_R_STATE : K_R_STATE + 3] = r_state
    work[K_WRIST_INTEGRAL : K_WRIST_INTEGRAL + 2] = wrist_integral
    work[K_LAW_STATE:] = state
    return work


def pack_schedule(ref: np.ndarray, ref_dot: np.ndarray, ref_ddot: np.ndarray,
                  disturbance: np.ndarray, tool_force: np.ndarray) -> np.ndarray:  # fmt: skip
    """``schedule``: per tick theta_r, its rates (n, 5 each), the motors' disturbance torque
    (n, 3; N m) and the tool-tip force (n, 3; N)."""
    schedule = np.empty((len(ref), N_SCHEDULE))
    for col, x in ((S_REF, ref), (S_REF_DOT, ref_dot), (S_REF_DDOT, ref_ddot),
                   (S_DIST, disturbance), (S_TOOL_FORCE, tool_force)):  # fmt: skip
        schedule[:, col : col + x.shape[1]] = x
    return schedule
