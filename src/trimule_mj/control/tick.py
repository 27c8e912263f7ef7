"""One control tick: the plant kernels around a law, compiled together or with Python between.

A compiled law's tick is one machine-code call: :func:`~trimule_mj.control.plant_io.sense`,
the law's kernel on views of the run's arrays, then
:func:`~trimule_mj.control.plant_io.actuate`. Every tick function has the signature

    tick(k, qpos, qvel, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied,
         icfg, consts, schedule, rows, work) -> status

(arrays as in :mod:`~trimule_mj.control.plant_io`). The built-in laws' ticks are written out
below, one line of law each, so that numba caches them on disk (it cannot cache a function
that receives another compiled function as a value); a user's kernel gets the same tick
compiled once per process by :func:`compiled_tick`. A Python law's tick
(:class:`PythonTick`) makes the same two plant calls with the law's ``__call__`` in between,
and checks what it returns.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from trimule_mj.control.bl_smc import bl_smc_law
from trimule_mj.control.ctc import ctc_law
from trimule_mj.control.msmc import msmc_law
from trimule_mj.control.observation import N_OBS, N_OUT, OUT_TAU, Observation
from trimule_mj.control.pid import pid_law
from trimule_mj.control.plant_io import (
    F_LAW_GAINS,
    K_LAW_STATE,
    K_OBS,
    K_OUT,
    OK,
    actuate,
    sense,
)
from trimule_mj.control.smc import smc_law
from trimule_mj.control.st_smc import st_smc_law

_JIT: dict[str, Any] = {"cache": True, "error_model": "numpy"}


@njit(**_JIT)
def _begin(k: int, qpos: np.ndarray, qvel: np.ndarray, icfg: np.ndarray, consts: np.ndarray,
           schedule: np.ndarray, rows: np.ndarray, work: np.ndarray) -> int:  # fmt: skip
    """:func:`sense`, then the output vector set to NaN (what a law leaves unwritten stays NaN)."""
    status = sense(k, qpos, qvel, icfg, consts, schedule, rows, work)
    for i in range(N_OUT):
        work[K_OUT + i] = np.nan
    return status


_ND = np.ndarray


@njit(**_JIT)
def pid_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of the PID."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    pid_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


@njit(**_JIT)
def smc_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of SMC."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    smc_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


@njit(**_JIT)
def msmc_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of MSMC."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    msmc_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


@njit(**_JIT)
def ctc_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of computed-torque control."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    ctc_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


@njit(**_JIT)
def bl_smc_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of boundary-layer SMC."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    bl_smc_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


@njit(**_JIT)
def st_smc_tick(
    k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND, qfrc_applied: _ND,
    xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND, rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of super-twisting SMC."""
    status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    st_smc_law(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
            work[K_OUT : K_OUT + N_OUT])  # fmt: skip
    return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg, consts,
                   schedule, rows, work)  # fmt: skip


BUILTIN_TICKS = {
    pid_law: pid_tick, smc_law: smc_tick, msmc_law: msmc_tick, ctc_law: ctc_tick,
    bl_smc_law: bl_smc_tick, st_smc_law: st_smc_tick,
}  # fmt: skip
"""The cached tick of each built-in law kernel."""

_TICKS: dict[Any, Any] = {}


def compiled_tick(kernel: Any) -> Any:
    """The tick of a law kernel ``kernel(obs, gains, state, out)``: cached, or built once.

    A kernel that is not built in gets a tick specialised on it (a closure): compiled once
    per process and kernel, about 2 s (the plant kernels and the law load from numba's cache,
    the tick itself cannot be cached).
    """
    if kernel in BUILTIN_TICKS:
        return BUILTIN_TICKS[kernel]
    if kernel not in _TICKS:

        @njit(error_model="numpy")
        def tick(k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND,
                 qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND,
                 rows: _ND, work: _ND) -> int:  # fmt: skip
            status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
            if status != OK:
                return status
            kernel(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
                   work[K_OUT : K_OUT + N_OUT])  # fmt: skip
            return actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg,
                           consts, schedule, rows, work)  # fmt: skip

        _TICKS[kernel] = tick
    return _TICKS[kernel]


class LawFailure(Exception):
    """A Python law misbehaved at a tick (what went wrong, in words)."""


class PythonTick:
    """The tick of a Python law: sense, ``law(Observation)``, check the torques, actuate.

    Args:
        law: the object with ``__call__(obs) -> (3,)`` torques (N m).
        uses_model: whether to hand it M_J, C_J, G_J.
    """

    def __init__(self, law: Any, uses_model: bool) -> None:
        self.law = law
        self.uses_model = uses_model

    def __call__(self, k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, xipos: _ND, ctrl: _ND,
                 qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND,
                 rows: _ND, work: _ND) -> int:  # fmt: skip
        """Run tick k; returns the plant's status, raises LawFailure if the law misbehaves."""
        status = _begin(k, qpos, qvel, icfg, consts, schedule, rows, work)
        if status != OK:
            return int(status)
        obs = Observation.from_vector(work[K_OBS : K_OBS + N_OBS], self.uses_model)
        try:
            tau = self.law(obs)
        except Exception as exc:  # the law's own error, whatever it is, ends the run
            raise LawFailure(f"raised {type(exc).__name__}: {exc}") from exc
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError) as exc:
            raise LawFailure(f"returned {tau!r}, not 3 torques ({exc})") from None
        if tau.shape != (3,):
            raise LawFailure(f"returned an array of shape {tau.shape}, expected (3,)")
        if not np.all(np.isfinite(tau)):
            raise LawFailure(f"returned non-finite torques {tau.tolist()} N m")
        work[K_OUT + OUT_TAU : K_OUT + OUT_TAU + 3] = tau
        return int(actuate(k, qpos, site_xpos, xipos, ctrl, qfrc_applied, xfrc_applied, icfg,
                           consts, schedule, rows, work))  # fmt: skip
