"""One control tick: the plant kernels around a law, compiled together or with Python between.

A compiled law's tick is one machine-code call: :func:`~trimule_mj.control.plant_io.sense`,
the law's kernel on views of the run's arrays, then
:func:`~trimule_mj.control.plant_io.actuate`. Every tick function has the signature

    tick(k, qpos, qvel, site_xpos, site_xmat, xipos, ctrl, qfrc_applied, xfrc_applied,
         icfg, consts, schedule, rows, work) -> status

(arrays as in :mod:`~trimule_mj.control.plant_io`). The built-in laws' ticks are written out
in one function, :func:`builtin_tick`, which numba caches on disk (it cannot cache a function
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
from trimule_mj.jit import JIT

_ND = np.ndarray

BUILTIN_LAWS = (pid_law, smc_law, msmc_law, ctc_law, bl_smc_law, st_smc_law)
"""The built-in law kernels, by their number in :func:`builtin_tick`."""


@njit(**JIT)
def builtin_tick(
    law: int, k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, site_xmat: _ND, xipos: _ND,
    ctrl: _ND, qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND, consts: _ND, schedule: _ND,
    rows: _ND, work: _ND,
) -> int:  # fmt: skip
    """The tick of built-in law number ``law`` (of :data:`BUILTIN_LAWS`).

    One compiled function for all six laws: the plant kernels and the model are compiled
    into it once, not once per law.
    """
    status = sense(k, qpos, qvel, icfg, consts, schedule, rows, work)
    if status != OK:
        return status
    obs, gains = work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:]
    state, out = work[K_LAW_STATE:], work[K_OUT : K_OUT + N_OUT]
    if law == 0:
        pid_law(obs, gains, state, out)
    elif law == 1:
        smc_law(obs, gains, state, out)
    elif law == 2:
        msmc_law(obs, gains, state, out)
    elif law == 3:
        ctc_law(obs, gains, state, out)
    elif law == 4:
        bl_smc_law(obs, gains, state, out)
    elif law == 5:
        st_smc_law(obs, gains, state, out)
    return actuate(k, qpos, site_xpos, site_xmat, xipos, ctrl, qfrc_applied, xfrc_applied, icfg,
                   consts, schedule, rows, work)  # fmt: skip


class BuiltinTick:
    """A built-in law's tick: ``tick(k, qpos, ..., work) -> status`` calls :func:`builtin_tick`
    with the law's number (``law``), which the native callback passes on directly."""

    def __init__(self, law: int) -> None:
        self.law = law

    def __call__(self, k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, site_xmat: _ND,
                 xipos: _ND, ctrl: _ND, qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND,
                 consts: _ND, schedule: _ND, rows: _ND, work: _ND) -> int:  # fmt: skip
        return int(builtin_tick(self.law, k, qpos, qvel, site_xpos, site_xmat, xipos, ctrl,
                                qfrc_applied, xfrc_applied, icfg, consts, schedule, rows,
                                work))  # fmt: skip


BUILTIN_TICKS = {kernel: BuiltinTick(law) for law, kernel in enumerate(BUILTIN_LAWS)}
"""The tick of each built-in law kernel."""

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
        def tick(k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, site_xmat: _ND, xipos: _ND,
                 ctrl: _ND, qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND, consts: _ND,
                 schedule: _ND, rows: _ND, work: _ND) -> int:  # fmt: skip
            status = sense(k, qpos, qvel, icfg, consts, schedule, rows, work)
            if status != OK:
                return status
            kernel(work[K_OBS : K_OBS + N_OBS], consts[F_LAW_GAINS:], work[K_LAW_STATE:],
                   work[K_OUT : K_OUT + N_OUT])  # fmt: skip
            return actuate(k, qpos, site_xpos, site_xmat, xipos, ctrl, qfrc_applied,
                           xfrc_applied, icfg, consts, schedule, rows, work)  # fmt: skip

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

    def __call__(self, k: int, qpos: _ND, qvel: _ND, site_xpos: _ND, site_xmat: _ND,
                 xipos: _ND, ctrl: _ND, qfrc_applied: _ND, xfrc_applied: _ND, icfg: _ND,
                 consts: _ND, schedule: _ND, rows: _ND, work: _ND) -> int:  # fmt: skip
        """Run tick k; returns the plant's status, raises LawFailure if the law misbehaves."""
        status = sense(k, qpos, qvel, icfg, consts, schedule, rows, work)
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
        return int(actuate(k, qpos, site_xpos, site_xmat, xipos, ctrl, qfrc_applied,
                           xfrc_applied, icfg, consts, schedule, rows, work))  # fmt: skip
