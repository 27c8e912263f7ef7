"""Stepping a prepared closed-loop run: the law in the native or the Python control callback.

Both step MuJoCo in chunks of :data:`CHECK_EVERY` physics steps and, after each chunk, turn
the tick's status (:mod:`trimule_mj.sim.plant_side`) and the plant's state into a
:class:`~trimule_mj.errors.SimulationError` naming the run, the law, the time and the reason;
the control callback is removed either way.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from trimule_mj.control.observation import OUTPUT
from trimule_mj.errors import SimulationError
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.metrics import CONTROL_DT
from trimule_mj.sim.spec import PreparedRun, RunSpec
from trimule_mj.sim.ticks import LawFailure, first_class_quiet

DIVERGENCE_LIMIT = 50.0
"""A run whose |e| on any motor exceeds this (rad of motor angle, 80 mm of limb) has diverged."""
CHECK_EVERY = 100
"""Physics steps between divergence checks."""


def law_name(law: Any) -> str:
    """A law's ``name``, else its function's or class's name."""
    return str(getattr(law, "name", "") or getattr(law, "__name__", "") or type(law).__name__)


def _tick_failure(status: int, fail_time: float, rows: np.ndarray) -> str:
    if status == io.DIVERGED:
        k = int(round(fail_time / CONTROL_DT))
        last = io.TRACE.view(rows, "theta")[max(k - 1, 0), :3]
        return (
            f"|e| beyond {DIVERGENCE_LIMIT} rad on a motor at t = {fail_time:.3f} s; "
            f"last motor angles {np.round(last, 3).tolist()} rad"
        )
    if status == io.FK_FAILED:
        return f"forward kinematics of the encoder angles failed at t = {fail_time:.3f} s"
    return f"tick status {status} at t = {fail_time:.3f} s"


def _failure(
    spec: RunSpec,
    law: Any,
    status: int,
    fail_time: float,
    why: str,
    rows: np.ndarray,
    work: np.ndarray,
) -> SimulationError:
    """The SimulationError of a tick that returned ``status`` at ``fail_time`` (s)."""
    if status == io.BAD_TORQUE:
        if not why:
            tau = OUTPUT.view(io.WORK.view(work, "out"), "tau")
            why = f"returned non-finite torques {tau.tolist()} N m"
        return SimulationError(
            f"run {spec.label()} failed: law {law_name(law)!r} {why} at t = {fail_time:.3f} s"
        )
    return SimulationError(f"run {spec.label()} diverged: {_tick_failure(status, fail_time, rows)}")


def _step_in_chunks(prepared: PreparedRun, tick_failure: Any) -> None:
    """Step the run's ``n_steps`` physics steps in chunks of :data:`CHECK_EVERY`; after each,
    raise ``tick_failure()`` (a SimulationError, or None while the ticks are fine), then the
    plant's own failure."""
    model, data, n_steps = prepared.model, prepared.data, prepared.n_steps
    done = 0
    while done < n_steps:
        chunk = min(CHECK_EVERY, n_steps - done)
        mujoco.mj_step(model, data, chunk)
        done += chunk
        failure = tick_failure()
        if failure is not None:
            raise failure
        reason = _plant_failure(data)
        if reason:
            raise SimulationError(f"run {prepared.spec.label()} diverged: {reason}")


def step_native(prepared: PreparedRun, session: Any) -> None:
    """Step with the law in the native callback (``session``: the run's
    :class:`~trimule_mj.sim.native.NativeRun`); raises SimulationError on a failure."""
    spec, law, rows, work = prepared.spec, prepared.law, prepared.rows, prepared.work
    with session as run:
        _step_in_chunks(
            prepared,
            lambda: (
                None
                if run.status == io.OK
                else _failure(spec, law, run.status, run.fail_time, "", rows, work)
            ),
        )


def step_python(prepared: PreparedRun) -> None:
    """Step with the law's tick in a Python callback; raises SimulationError on a failure."""
    data, n_ticks = prepared.data, prepared.n_ticks
    spec, law, rows, work, run = (
        prepared.spec,
        prepared.law,
        prepared.rows,
        prepared.work,
        prepared.python_tick,
    )
    icfg, consts, schedule = prepared.icfg, prepared.consts, prepared.schedule
    dt = CONTROL_DT
    # MjData's arrays never move: their views are taken once, not at every tick.
    args = (
        data.qpos,
        data.qvel,
        data.site_xpos,
        data.site_xmat,
        data.xipos,
        data.ctrl,
        data.qfrc_applied,
        data.xfrc_applied,
        icfg,
        consts,
        schedule,
        rows,
        work,
    )
    state: dict[str, Any] = {"tick": -1, "status": io.OK, "time": 0.0, "why": ""}

    def control(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if d is not data or state["status"] != io.OK:
            return
        k = int(round(d.time / dt))
        if k == state["tick"] or k >= n_ticks:
            return
        state["tick"] = k
        try:
            status = run(k, *args)
        except LawFailure as exc:
            status, state["why"] = io.BAD_TORQUE, str(exc)
        except Exception as exc:  # a compiled law's own raise, or a law that is no function
            status, state["why"] = io.BAD_TORQUE, f"raised {type(exc).__name__}: {exc}"
        if status != io.OK:
            state["status"], state["time"] = status, d.time

    mujoco.set_mjcb_control(control)
    try:
        with first_class_quiet():  # a built-in tick's first call may compile it
            _step_in_chunks(
                prepared,
                lambda: (
                    None
                    if state["status"] == io.OK
                    else _failure(
                        spec, law, state["status"], state["time"], state["why"], rows, work
                    )
                ),
            )
    finally:
        mujoco.set_mjcb_control(None)


WARNINGS = tuple(w for name, w in mujoco.mjtWarning.__members__.items() if name != "mjNWARNING")
"""Every MuJoCo warning (``mjtWarning``): a run that raises any of them has failed."""


def mujoco_warnings(data: mujoco.MjData) -> dict[str, int]:
    """How often each MuJoCo warning was raised on ``data`` (``mjWARN_BADQACC``: 0, ...)."""
    return {w.name: int(data.warning[w].number) for w in WARNINGS}


def _plant_failure(data: mujoco.MjData) -> str:
    if not data.warning.number.any() and np.isfinite(data.qpos).all():
        return ""  # the check after every chunk: one look at the warning counters
    raised = {name: n for name, n in mujoco_warnings(data).items() if n}
    if raised:
        names = ", ".join(f"{name} ({n} time{'s' if n > 1 else ''})" for name, n in raised.items())
        return f"MuJoCo raised {names} by t = {data.time:.3f} s"
    if not np.all(np.isfinite(data.qpos)):
        return f"non-finite state at t = {data.time:.3f} s"
    return ""
