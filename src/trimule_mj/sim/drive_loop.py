"""The drive's own velocity loop, between the control ticks (compiled).

A law that commands velocity (the cascade) on a drive whose ``velocity_loop.mode`` is
"velocity" hands the drive a velocity command and a torque feedforward at each tick
(:func:`~trimule_mj.sim.plant_side.actuate`); the native callback then runs
:func:`drive_step` every ``consts.loop_dt`` of physics time, on the tick's arrays
(:class:`~trimule_mj.sim.tick_arrays.TickArrays`), with the plant side's layouts.
"""

from __future__ import annotations

import math

from numba import njit

from trimule_mj.jit import JIT
from trimule_mj.sim.plant_side import COL, Arrays, F, I, K, tick_array


@njit(**JIT)
def drive_step(k: int, record: bool, arrays: Arrays) -> None:
    """One update of the drive's velocity loop on the three screw motors (a run whose law
    commands velocity on a drive with the loop, ``icfg.velocity_command`` and
    ``icfg.velocity_loop``): called by the native callback every ``consts.loop_dt`` of
    physics time, after tick k's :func:`actuate` at the tick's first step.

    The loop's own rate estimate is the backward difference of the encoder counts over its
    period T_v, low-passed (``consts.loop_alpha``); the torque is

    .. math:: \\tau = \\tau_{ff} + K_p e_\\omega + K_i \\int e_\\omega

    with e_w = omega_c - the estimate (rad/s), limited at the torque limit (the integral held
    while the torque is limited and the error drives it further), written to ``ctrl`` (the
    current loop's input); ``record``: the tick's first update, whose torque is the trace
    row's ``tau`` (N m).
    """
    qpos, ctrl, icfg = (
        tick_array(arrays, "qpos"),
        tick_array(arrays, "ctrl"),
        tick_array(arrays, "icfg"),
    )
    consts, rows, work = (
        tick_array(arrays, "consts"),
        tick_array(arrays, "rows"),
        tick_array(arrays, "work"),
    )
    dt, alpha = consts[F.loop_dt], consts[F.loop_alpha]
    for j in range(3):
        theta = qpos[icfg[I.qpos_adr + j]] * consts[F.scale + j]
        counts = consts[F.counts + j]
        if counts > 0.0:
            theta = math.floor(theta * counts) / counts
        rate = (theta - work[K.loop_prev + j]) / dt
        work[K.loop_prev + j] = theta
        if alpha > 0.0:
            rate = work[K.loop_rate + j] + alpha * (rate - work[K.loop_rate + j])
        work[K.loop_rate + j] = rate
        err = work[K.omega_cmd + j] - rate
        integral = work[K.loop_integral + j] + consts[F.loop_ki + j] * err * dt
        limit = consts[F.limits + j]
        u = work[K.tau_ff + j] + consts[F.loop_kp + j] * err + integral
        if abs(u) > limit and u * err > 0.0:  # limited: the integral does not wind up
            integral = work[K.loop_integral + j]
            u = work[K.tau_ff + j] + consts[F.loop_kp + j] * err + integral
        work[K.loop_integral + j] = integral
        u = min(max(u, -limit), limit)
        ctrl[j] = u
        if record:
            rows[k, COL.tau + j] = u
