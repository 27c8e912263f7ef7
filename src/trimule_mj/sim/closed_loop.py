"""Closed-loop runs: a control law in MuJoCo's control callback, tracking a trajectory.

The law sees only what the drives' encoders see: the angles and rates of the three active
motors (motor angles theta_i = 2 pi q_i / p), and the analytic model's M_J, C_J, G_J if it
asks. The package owns the plant side (:mod:`trimule_mj.sim.plant_side`): encoders, the
model evaluation, the wrist PID, saturation at the drive limits, disturbances (on the plant
only), the milling force, traces, loop-closure and divergence checks. The law runs at the
control rate with a zero-order hold over physics steps.
"""

from __future__ import annotations

import copy
import time
import weakref
from typing import Any

import mujoco
import numpy as np

from trimule_mj.argtypes import check_memory
from trimule_mj.control.base import CompiledLaw
from trimule_mj.control.gains import GainSet
from trimule_mj.control.pid import WristPID
from trimule_mj.errors import InputError, SimulationError
from trimule_mj.model.compiled import FastModel
from trimule_mj.parameters import TriMuleParameters
from trimule_mj.path.program import Reference
from trimule_mj.path.programs import rapid_ticks
from trimule_mj.plant.disturbance import make_disturbance
from trimule_mj.plant.drive import check_command, plant_side_values, torque_limits
from trimule_mj.plant.probe import CONNECT_SITES, held_state
from trimule_mj.plant.robot import Robot, plant_model
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.held_start import apply_holding, hold_law
from trimule_mj.sim.metrics import CHATTER_SKIP, CONTROL_DT, check_declared
from trimule_mj.sim.run_metrics import chattering_index, compute_metrics
from trimule_mj.sim.spec import PreparedRun, RunResult, RunSpec, resolve_gains, validate_spec
from trimule_mj.sim.stepping import (
    CHECK_EVERY,
    DIVERGENCE_LIMIT,
    law_name,
    mujoco_warnings,
    step,
)
from trimule_mj.sim.ticks import PythonTick, compiled_tick

__all__ = [
    "CHATTER_SKIP",
    "CHECK_EVERY",
    "DIVERGENCE_LIMIT",
    "CONTROL_DT",
    "PreparedRun",
    "RunResult",
    "RunSpec",
    "chattering_index",
    "clear_reference_cache",
    "compute_metrics",
    "law_name",
    "prepare_run",
    "resolve_gains",
    "run_closed_loop",
    "step",
    "validate_spec",
]

CLOSURE_LIMIT = 1.0e-3
"""A run whose loops open by more than this (m) has diverged."""


def _law_and_wrist(spec: RunSpec, gains: GainSet) -> tuple[Any, WristPID]:
    built, wrist = gains.build()
    return (built if spec.law is None else spec.law), wrist


def _plant_of(
    robot: Robot, spec: RunSpec, plant_params: TriMuleParameters | None
) -> tuple[Robot, mujoco.MjModel, int]:
    """The run's plant (its own model, a copy of the robot's or one built for the spec's
    plant, parameters and drive) and its physics steps per control tick.

    Raises:
        InputError: the model's timestep does not divide the control period.
    """
    params = robot.params if plant_params is None else plant_params
    if spec.plant == "nominal" and params == robot.params and spec.drive is None:
        plant, model = robot, copy.copy(robot.model)
    else:
        model = plant_model(params, spec.plant, drive=spec.drive)
        plant = Robot(model, params)
    steps_per_tick = max(1, round(CONTROL_DT / model.opt.timestep))
    if abs(steps_per_tick * model.opt.timestep - CONTROL_DT) > 1e-12:
        raise InputError(
            f"control period {CONTROL_DT} s is not a multiple of timestep {model.opt.timestep}"
        )
    return plant, model, steps_per_tick


def prepare_run(
    robot: Robot,
    trajectory: Reference,
    spec: RunSpec,
    plant_params: TriMuleParameters | None = None,
    validated: tuple[GainSet, float] | None = None,
) -> PreparedRun:
    """Everything of :func:`run_closed_loop` before the first physics step (same arguments;
    ``validated`` is what :func:`validate_spec` returned for ``spec``, if it ran already)."""
    gains, duration = validate_spec(spec, trajectory) if validated is None else validated
    drive = spec.drive
    plant, model, steps_per_tick = _plant_of(robot, spec, plant_params)
    dt = CONTROL_DT
    n_motion = int(round(duration / dt))
    hold = int(round(spec.settle / dt))
    n_ticks = hold + n_motion
    # The trace buffer, the traces made from it and the reference schedule: about three
    # float64 rows of the buffer's width per tick, held at once.
    check_memory(
        3 * 8 * n_ticks * (io.TRACE.size + model.nq),
        f"{n_ticks} control ticks",
        f"duration = {duration!r} s",
    )
    t, (ref, ref_dot, ref_ddot), tip_r, disturbance = _schedule(trajectory, spec, n_motion, hold)
    disturbance.apply_to_model(model, plant)
    law, wrist = _law_and_wrist(spec, gains)
    reset = getattr(law, "reset", None)
    if callable(reset):
        reset()
    wrist.reset()

    data = mujoco.MjData(model)
    qpos0, qvel0 = plant.plant_state(ref[0], np.zeros(5))
    holding = None
    if drive is not None and drive.held_start:  # servo-on: held in static equilibrium
        qpos0, holding = held_state(plant, drive, qpos0[plant.encoder_qpos])
        apply_holding(model, data, holding)
    data.qpos[:] = qpos0
    data.qvel[:] = qvel0

    run, icfg, consts, work = _packed(robot, plant, model, spec, law, wrist, hold, qpos0, holding)
    schedule = io.pack_schedule(
        ref,
        ref_dot,
        ref_ddot,
        disturbance.motor_torque,
        disturbance.tool_force,
        spec.friction_feedforward(ref_dot),
    )
    rows = io.TRACE.new(model.nq, rows=n_ticks)
    n_steps = n_ticks * steps_per_tick
    tick = run if isinstance(law, CompiledLaw) else None
    return PreparedRun(
        spec,
        law,
        model,
        data,
        tick,
        run,
        icfg,
        consts,
        schedule,
        rows,
        work,
        n_ticks,
        hold,
        n_steps,
        t,
        (ref, ref_dot, ref_ddot),
        disturbance,
        tip_r,
    )


def _schedule(
    trajectory: Reference, spec: RunSpec, n_motion: int, hold: int
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray, Any]:
    """The run's tick times (s; the hold's negative), its reference (theta_r and its two
    derivatives, with the hold at the first pose at rest), the reference tool tip (m) and the
    disturbance (its draws from ``spec.seed``)."""
    dt = CONTROL_DT
    t_motion = np.arange(n_motion) * dt
    ref, ref_dot, ref_ddot, tip_r = _reference(trajectory, n_motion, dt)
    tip_vel, axes = None, None
    if spec.disturbance == "cut":
        tip_vel, axes = trajectory.cartesian(t_motion)[1], trajectory.tool_axes(t_motion)
        rapid = rapid_ticks(trajectory, t_motion)
        if rapid is not None:  # a G0 cuts no metal
            tip_vel[rapid] = 0.0
    disturbance = make_disturbance(spec.disturbance, t_motion, spec.seed, tip_vel, axes, hold)
    t = (np.arange(hold + n_motion) - hold) * dt  # the path's time: the hold before t = 0
    if hold:  # held at the first pose, at rest
        ref = np.vstack([np.repeat(ref[:1], hold, axis=0), ref])
        ref_dot = np.vstack([np.zeros((hold, 5)), ref_dot])
        ref_ddot = np.vstack([np.zeros((hold, 5)), ref_ddot])
        tip_r = np.vstack([np.repeat(tip_r[:1], hold, axis=0), tip_r])
    return t, (ref, ref_dot, ref_ddot), tip_r, disturbance


def _packed(
    robot: Robot,
    plant: Robot,
    model: mujoco.MjModel,
    spec: RunSpec,
    law: Any,
    wrist: Any,
    hold: int,
    qpos0: np.ndarray,
    holding: np.ndarray | None = None,
) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """The run's tick (compiled or Python-called) and its packed plant side: the integer
    configuration, the constants and the work state (:mod:`trimule_mj.sim.plant_side`).

    ``holding`` (N m, 5): a held start's drive torques (:func:`held_state`), the delayed
    command's start; the law and the wrist PID then start holding what the analytic model
    says holds the encoders' start angles (:func:`~trimule_mj.sim.held_start.hold_law`)."""
    dt = CONTROL_DT
    drive = spec.drive
    p = robot.params if spec.model is None else spec.model  # the law's analytic model
    uses_model = bool(getattr(law, "uses_model", False))
    velocity = check_command(drive, getattr(law, "command", "torque"), law_name(law))
    pairs = [[model.site(a).id, model.site(b).id] for a, b in CONNECT_SITES]
    icfg = io.pack_config(
        plant.encoder_qpos,
        plant.encoder_dof,
        model.site("tool_tip").id,
        model.body("a_axis").id,
        uses_model,
        spec.variant == "exact",
        pairs,
        hold,
        drive,
        velocity,
    )
    fast = FastModel(p, spec.variant)
    theta0 = qpos0[plant.encoder_qpos] * plant.encoder_scale
    c = np.asarray(plant_side_values(drive, "consts")["counts"], dtype=float)  # 0: exact
    theta0 = np.where(c > 0, np.floor(theta0 * c) / np.where(c > 0, c, 1.0), theta0)
    if holding is not None:
        hold_law(fast, law, wrist, theta0, p)
    if isinstance(law, CompiledLaw):
        run: Any = compiled_tick(law.kernel)
        law_gains, law_state = law.gain_vector(), law.state
    else:
        run = PythonTick(law, uses_model)
        law_gains, law_state = np.zeros(0), np.zeros(0)
    limits = torque_limits(drive, p)  # a servo drive's motors' peak, the ideal drive's own
    consts = io.pack_constants(
        plant.encoder_scale,
        limits,
        DIVERGENCE_LIMIT,
        dt,
        wrist.kernel_gains(),
        fast.parameter_vector,
        law_gains,
        drive,
        law.velocity_loop_gains() if velocity else ((0.0,) * 3, (0.0,) * 3),
    )
    pending = np.zeros(5) if holding is None else holding
    work = io.pack_work(fast.r_A, wrist.integral, law_state, theta0, pending)
    return run, icfg, consts, work


def run_closed_loop(
    robot: Robot,
    trajectory: Reference,
    spec: RunSpec,
    plant_params: TriMuleParameters | None = None,
    native: bool | None = None,
    progress: bool | None = None,
) -> RunResult:
    """Simulate the plant under ``spec``'s law along ``trajectory``.

    Args:
        robot: the robot; its analytic model feeds the law.
        trajectory: the reference (starts at its t = 0 point, at rest).
        spec: law, disturbance, seed, variant, duration, gains.
        plant_params: parameters of the simulated plant (default: the robot's own). The
            law's analytic model keeps ``robot.params``: it does not know the difference
            (uncertainty studies). The disturbance's damping goes into a copy of the plant
            model, never into the robot's.
        native: run a compiled law's tick natively (None: every compiled law does; False
            calls it from Python, as a Python law's always is).
        progress: show simulated time, real-time factor and time left on stderr once the
            run has been slower than real time for a few seconds (None: when stderr is a
            terminal; False: never).

    Returns:
        The run's traces and metrics.

    Raises:
        InputError: a bad spec (before anything runs).
        SimulationError: the run diverged, or the law failed (the message names the run,
            the law, the time and the reason); the control callback is removed either way.
    """
    validated = validate_spec(spec, trajectory)  # a bad spec fails before any kernel loads
    startup = load_kernels(robot, trajectory, spec)
    wall0 = time.perf_counter()
    prepared = prepare_run(robot, trajectory, spec, plant_params, validated)
    if native is None:
        native = prepared.tick is not None
    if native and prepared.tick is None:
        raise InputError(
            f"law {law_name(prepared.law)!r} is Python: it runs in the Python "
            "callback (native=True needs a compiled law)"
        )
    # Every run, compiled or Python, is a row of the one native callback (routed by its
    # mjData, so runs in threads never meet); a Python law's tick, or a compiled one with
    # native=False, is called back into Python from it.
    session = prepared.session(
        prepared.tick if native else prepared.python_tick, through_python=not native
    )
    law, work = prepared.law, prepared.work
    step0 = time.perf_counter()
    try:
        step(prepared, session, progress)
    finally:
        if isinstance(law, CompiledLaw):
            law.state[:] = io.WORK.view(work, "law_state")
    stepping_wall = time.perf_counter() - step0
    return collect_run(
        prepared,
        robot,
        trajectory,
        wall0=wall0,
        step0=step0,
        stepping_wall=stepping_wall,
        startup=startup,
    )


def collect_run(
    prepared: PreparedRun,
    robot: Robot,
    trajectory: Reference,
    *,
    wall0: float,
    step0: float,
    stepping_wall: float,
    startup: float,
) -> RunResult:
    """A stepped run's :class:`RunResult`: its traces from the trace rows and its metrics
    (:func:`compute_metrics`), the timings given as :func:`time.perf_counter` values (``wall0``
    the spec's start, ``step0`` the first physics step's) and durations (s).

    Raises:
        SimulationError: the loops opened beyond :data:`CLOSURE_LIMIT`.
    """
    spec, rows = prepared.spec, prepared.rows
    sim_wall = time.perf_counter() - wall0
    t, (ref, ref_dot, ref_ddot) = prepared.t, prepared.reference
    disturbance = prepared.disturbance

    tr = io.TRACE.unpack(
        rows, ("theta", "theta_dot", "s", "epsilon", "tau", "qpos", "loop_closure")
    )
    traces = {
        "t": t,
        "theta_r": ref,
        "theta_r_dot": ref_dot,
        "theta_r_ddot": ref_ddot,
        **tr,
        "e": tr["theta"] - ref,
        "e_dot": tr["theta_dot"] - ref_dot,
        "disturbance": disturbance.motor_torque,
        "tool_force": disturbance.tool_force,
    }
    if prepared.spec.drive is not None:
        traces.update(
            servo_traces(prepared.spec.drive, Robot(prepared.model, robot.params), tr["qpos"])
        )
    if np.max(traces["loop_closure"]) > CLOSURE_LIMIT:
        raise SimulationError(
            f"run {spec.label()} diverged: loops opened by {np.max(traces['loop_closure']):.3e} m"
        )
    tip, axis = io.TRACE.view(rows, "tip"), io.TRACE.view(rows, "axis")
    hold = prepared.hold_ticks
    # The metrics judge the motion: a settled start's hold is left out.
    motion = {key: value[hold:] for key, value in traces.items()} if hold else traces
    metrics = compute_metrics(
        motion,
        spec,
        sim_wall,
        prepared.model,
        trajectory,
        (tip[hold:], axis[hold:]),
        prepared.reference_tip[hold:],
    )
    if hold:
        traces["tip"], traces["tip_r"] = tip, prepared.reference_tip
        traces["settling"] = t < 0.0
        if "contour" in motion:  # a part program's per-tick contour error, the hold's too
            held = trajectory.contour_distance(tip[:hold])
            traces["contour"] = np.concatenate([held, motion["contour"]])
    # Every MuJoCo warning of the run, by name (all zero: any of them fails the run).
    metrics["mujoco_warnings"] = mujoco_warnings(prepared.data)
    # The user-visible run: spec to metrics, the metrics' own arithmetic included.
    wall = time.perf_counter() - wall0
    metrics["wall_time_s"] = float(wall)
    metrics["realtime_factor"] = float(metrics["sim_time_s"] / wall)
    metrics["stepping_wall_s"] = float(stepping_wall)
    # Spec to the first physics step: the reference sampling and the run's setup.
    metrics["setup_wall_s"] = float(step0 - wall0)
    # Before the spec: this process loading (or, on a cold cache, compiling) the kernels.
    metrics["startup_s"] = float(startup)
    check_declared(metrics)  # a key metrics.json holds is declared in sim.metrics.METRICS
    return RunResult(spec, traces, metrics, model=prepared.model)


def servo_traces(drive: Any, plant: Robot, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """A servo run's plant-side traces from its qpos rows (the law saw ``theta``, the
    encoders' counts, and ``theta_dot``, their difference): ``theta_rotor`` (rad, 5: the
    rotors' true angles), ``theta_load`` (rad, 5: the slides' 2 pi q / p and the wrist
    hinges, where the load is), ``screw_force`` (N, 3: the springs' pull on the slides,
    -k (q - p theta_m / 2 pi)) and ``reducer_torque`` (N m, 2: -k_w (theta - theta_m))."""
    s = plant.params.screw_ratio
    rotor = qpos[:, plant.encoder_qpos]
    load = qpos[:, plant.actuated_qpos].copy()
    stretch = load[:, :3] - rotor[:, :3] / s
    load[:, :3] *= s
    return {
        "theta_rotor": rotor,
        "theta_load": load,
        "screw_force": -drive.screw_stiffness * stretch,
        "reducer_torque": -drive.wrist_stiffness * (load[:, 3:] - rotor[:, 3:]),
    }


def load_kernels(robot: Robot, trajectory: Reference, spec: RunSpec) -> float:
    """Load every compiled kernel a run of ``spec`` calls, from numba's disk cache (compiled
    there first on a cold cache, announced on stderr): the process's start-up, which a run's
    ``wall_time_s`` leaves out and ``startup_s`` reports. Returns the seconds it took (0.2-0.3 s
    in a fresh process, less when the command line has checked the cache first, microseconds
    once loaded).

    Loaded: the reference's kernels, the start state's FK, the model's, the native callback
    (every run's, a Python law's too) with its start-up self-check and, for a compiled user
    law, its tick (compiled here, once per process). A Python law's plant kernels load at its
    first tick.
    """
    from trimule_mj.sim import native

    t0 = time.perf_counter()
    law = spec.law
    kernel = law.kernel if isinstance(law, CompiledLaw) else None
    key = ("tick", kernel if kernel is not None else "builtin" if law is None else "python")
    if key in _LOADED:
        return time.perf_counter() - t0
    native.announce_cold_compile()
    if "reference" not in _LOADED:
        theta = trajectory.sample_with_tip(np.zeros(1))[0]
        robot.plant_state(theta[0], np.zeros(5))  # the compiled FK of the start state
        FastModel(robot.params, spec.variant)
        _LOADED.add("reference")
    native.dispatcher()  # the built-in laws' tick is compiled into it
    if kernel is not None:
        native.warm(compiled_tick(kernel))
    native.self_check(mujoco.MjData(robot.model))  # the internals it relies on, once
    _LOADED.add(key)
    return time.perf_counter() - t0


_LOADED: set[Any] = set()
"""What :func:`load_kernels` has loaded in this process: the reference and model kernels, and
the tick of each law kernel ("builtin": the built-in laws' native callback; "python": a
Python law, which needs the callback only)."""


_REFERENCES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def clear_reference_cache() -> None:
    """Forget every cached reference (benchmarks measure a run that samples its own)."""
    _REFERENCES.clear()


def _reference(trajectory: Reference, n_ticks: int, dt: float) -> tuple[np.ndarray, ...]:
    """theta_r and its rates at the ticks, and the reference tool tip there (m), sampled once
    per trajectory and tick grid."""
    cache = _REFERENCES.setdefault(trajectory, {})
    if (n_ticks, dt) not in cache:
        arrays = trajectory.sample_with_tip(np.arange(n_ticks) * dt)
        for a in arrays:
            a.setflags(write=False)
        cache[(n_ticks, dt)] = arrays
    return cache[(n_ticks, dt)]
