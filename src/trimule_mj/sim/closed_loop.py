"""Closed-loop runs: the controller in MuJoCo's control callback, tracking a trajectory.

The controller sees only what the drives' encoders see: the angles and rates of the five
actuated joints (motor angles theta_i = 2 pi q_i / p, wrist angles). Anything else it needs
(platform pose, M_J, C_J, G_J) comes from the analytic model. It runs at the control rate with
a zero-order hold over physics steps; torques saturate at the drive limits. Disturbances act
on the plant only.
"""

from __future__ import annotations

import copy
import time
import weakref
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from trimule_mj.control import GainSet, bundled_gains_path, load_gains, tick
from trimule_mj.errors import InputError, SimulationError
from trimule_mj.model.compiled import FastModel
from trimule_mj.names import check_variant
from trimule_mj.parameters import TriMuleParameters
from trimule_mj.path.motion import Trajectory
from trimule_mj.plant.disturbance import check_disturbance, make_disturbance
from trimule_mj.plant.probe import CONNECT_SITES
from trimule_mj.plant.robot import Robot, plant_model

CONTROL_DT = 0.001
"""Control period (s): 1 kHz."""
DIVERGENCE_LIMIT = 50.0
"""A run whose |e| on any motor exceeds this (rad of motor angle, 80 mm of limb) has diverged."""
CLOSURE_LIMIT = 1.0e-3
"""A run whose loops open by more than this (m) has diverged."""
CHATTER_SKIP = 0.5
"""The chattering index ignores the first CHATTER_SKIP seconds (s) of the run."""
CHECK_EVERY = 100
"""Physics steps between divergence checks."""


@dataclass(frozen=True)
class RunSpec:
    """What to run.

    Attributes:
        controller: "pid", "smc" or "msmc".
        disturbance: "dis0", "dis1" or "dis2".
        seed: seed of every random draw of the run.
        variant: analytic model variant for the controller, "exact" or "paper".
        duration: simulated time (s); None runs the whole trajectory.
        gains: validated gains; None takes the bundled file of the controller.
        name: a label for messages and outputs.
    """

    controller: str = "msmc"
    disturbance: str = "dis1"
    seed: int = 0
    variant: str = "exact"
    duration: float | None = None
    gains: GainSet | None = None
    name: str = ""

    def label(self) -> str:
        """The run's name, or controller/disturbance/seed."""
        return self.name or f"{self.controller}-{self.disturbance}-seed{self.seed}"


@dataclass
class RunResult:
    """Traces (one row per control tick) and metrics of a finished run."""

    spec: RunSpec
    traces: dict[str, np.ndarray]
    metrics: dict[str, Any] = field(default_factory=dict)


def resolve_gains(spec: RunSpec) -> GainSet:
    """The spec's gains, or the bundled ones of its controller, checked against the controller."""
    if spec.gains is None:
        return load_gains(bundled_gains_path(spec.controller), spec.controller)
    if spec.gains.controller != spec.controller:
        raise InputError(
            f"gains from {spec.gains.source} are for {spec.gains.controller!r}, "
            f"not {spec.controller!r}"
        )
    return spec.gains


def validate_spec(spec: RunSpec, trajectory: Trajectory) -> tuple[GainSet, float]:
    """Check a spec before any work: returns (gains, duration). Raises InputError."""
    check_variant(spec.variant)
    gains = resolve_gains(spec)
    check_disturbance(spec.disturbance)
    duration = trajectory.duration if spec.duration is None else float(spec.duration)
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {spec.duration!r}")
    if isinstance(spec.seed, bool) or not isinstance(spec.seed, int) or spec.seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {spec.seed!r}")
    return gains, duration


def run_closed_loop(
    robot: Robot,
    trajectory: Trajectory,
    spec: RunSpec,
    plant_params: TriMuleParameters | None = None,
) -> RunResult:
    """Simulate the plant under ``spec``'s controller along ``trajectory``.

    Args:
        robot: the robot; its analytic model feeds the controller.
        trajectory: the reference (starts at its t = 0 point, at rest).
        spec: controller, disturbance, seed, variant, duration, gains.
        plant_params: parameters of the simulated plant (default: the robot's own). The
            controller's analytic model keeps ``robot.params``: it does not know the
            difference (uncertainty studies). The disturbance's damping goes into a copy of
            the plant model, never into the robot's.

    Returns:
        The run's traces and metrics.

    Raises:
        InputError: a bad spec (before anything runs).
        SimulationError: the run diverged (the message names the run, time and reason).
    """
    gains, duration = validate_spec(spec, trajectory)
    wall0 = time.perf_counter()
    if plant_params is None or plant_params == robot.params:
        plant = robot
        model = copy.copy(robot.model)
    else:
        model = plant_model(plant_params)
        plant = Robot(model, plant_params)
    dt = CONTROL_DT
    steps_per_tick = max(1, round(dt / model.opt.timestep))
    if abs(steps_per_tick * model.opt.timestep - dt) > 1e-12:
        raise InputError(
            f"control period {dt} s is not a multiple of timestep {model.opt.timestep}"
        )
    n_ticks = int(round(duration / dt))
    t = np.arange(n_ticks) * dt
    ref, ref_dot, ref_ddot = _reference(trajectory, n_ticks, dt)
    tip_vel = trajectory.cartesian(t)[1] if spec.disturbance == "cut" else None
    disturbance = make_disturbance(spec.disturbance, t, spec.seed, tip_vel, trajectory.tool_axis)
    disturbance.apply_to_model(model, plant)
    law, wrist = gains.build()
    law.reset()
    wrist.reset()

    data = mujoco.MjData(model)
    qpos0, qvel0 = plant.plant_state(ref[0], np.zeros(5))
    data.qpos[:] = qpos0
    data.qvel[:] = qvel0

    p = robot.params
    s = plant.params.screw_ratio  # the encoders and drives belong to the plant
    scale = np.array([s, s, s, 1.0, 1.0])
    limits = np.array([p.motor_torque_limit] * 3 + [p.wrist_torque_limit] * 2)
    adr = np.r_[plant.actuated_qpos, plant.actuated_dof].astype(np.int64)
    rows = np.zeros((n_ticks, tick.COL_QPOS + model.nq))
    integral = np.zeros(5)
    fast = FastModel(p, spec.variant)
    pvec, r_state = fast.parameter_vector, fast.r_A.copy()
    M_J, C_J, G_J = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3)
    gain_vec = law.kernel_gains()
    wrist_vec = wrist.kernel_gains()
    exact = spec.variant == "exact"
    dist = np.ascontiguousarray(disturbance.motor_torque)
    tool_force = np.ascontiguousarray(disturbance.tool_force)
    tool_site, tool_body = model.site("tool_tip").id, model.body("a_axis").id
    state = {"tick": -1, "status": tick.OK, "time": 0.0}
    run = tick.control_tick
    site_pairs = np.array([[model.site(a).id, model.site(b).id] for a, b in CONNECT_SITES])

    def control(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if d is not data:
            return
        k = int(round(d.time / dt))
        if k == state["tick"] or k >= n_ticks:
            return
        state["tick"] = k
        status = run(k, d.qpos, d.qvel, d.ctrl, d.qfrc_applied, adr, scale, ref, ref_dot,
                     ref_ddot, dist, law.law_id, gain_vec, wrist_vec, integral, limits, exact,
                     pvec, r_state, DIVERGENCE_LIMIT, M_J, C_J, G_J, rows, dt, d.site_xpos,
                     site_pairs, tool_force, d.xfrc_applied, d.xipos, tool_site,
                     tool_body)  # fmt: skip
        if status != tick.OK and state["status"] == tick.OK:
            state["status"], state["time"] = status, d.time

    n_steps = n_ticks * steps_per_tick
    step0 = time.perf_counter()
    mujoco.set_mjcb_control(control)
    try:
        done = 0
        while done < n_steps:
            chunk = min(CHECK_EVERY, n_steps - done)
            mujoco.mj_step(model, data, chunk)
            done += chunk
            reason = _tick_failure(state, rows) or _plant_failure(data)
            if reason:
                raise SimulationError(f"run {spec.label()} diverged: {reason}")
    finally:
        mujoco.set_mjcb_control(None)
    stepping_wall = time.perf_counter() - step0
    sim_wall = time.perf_counter() - wall0

    tr = {
        "theta": rows[:, tick.COL_THETA : tick.COL_THETA + 5],
        "theta_dot": rows[:, tick.COL_THETA_DOT : tick.COL_THETA_DOT + 5],
        "s": rows[:, tick.COL_S : tick.COL_S + 3],
        "epsilon": rows[:, tick.COL_EPS : tick.COL_EPS + 3],
        "tau": rows[:, tick.COL_TAU : tick.COL_TAU + 5],
        "qpos": rows[:, tick.COL_QPOS :],
        "loop_closure": rows[:, tick.COL_CLOSURE],
    }
    traces = {
        "t": t, "theta_r": ref, "theta_r_dot": ref_dot, "theta_r_ddot": ref_ddot,
        **tr, "e": tr["theta"] - ref, "e_dot": tr["theta_dot"] - ref_dot,
        "disturbance": disturbance.motor_torque, "tool_force": disturbance.tool_force,
    }  # fmt: skip
    if np.max(traces["loop_closure"]) > CLOSURE_LIMIT:
        raise SimulationError(
            f"run {spec.label()} diverged: loops opened by {np.max(traces['loop_closure']):.3e} m"
        )
    metrics = compute_metrics(traces, spec, sim_wall)
    metrics["stepping_wall_s"] = float(stepping_wall)
    return RunResult(spec, traces, metrics)


_REFERENCES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def clear_reference_cache() -> None:
    """Forget every cached reference (benchmarks measure a run that samples its own)."""
    _REFERENCES.clear()


def _reference(trajectory: Trajectory, n_ticks: int, dt: float):
    """theta_r and its rates at the ticks, sampled once per trajectory and tick grid."""
    cache = _REFERENCES.setdefault(trajectory, {})
    if (n_ticks, dt) not in cache:
        arrays = trajectory.sample(np.arange(n_ticks) * dt)
        for a in arrays:
            a.setflags(write=False)
        cache[(n_ticks, dt)] = arrays
    return cache[(n_ticks, dt)]


def _tick_failure(state: dict[str, Any], rows: np.ndarray) -> str:
    if state["status"] == tick.DIVERGED:
        k = int(round(state["time"] / CONTROL_DT))
        last = rows[max(k - 1, 0), tick.COL_THETA : tick.COL_THETA + 3]
        return (f"|e| beyond {DIVERGENCE_LIMIT} rad (or non-finite torque) at t = "
                f"{state['time']:.3f} s; last motor angles {np.round(last, 3).tolist()} rad")
    if state["status"] == tick.FK_FAILED:
        return f"forward kinematics of the encoder angles failed at t = {state['time']:.3f} s"
    return ""


def _plant_failure(data: mujoco.MjData) -> str:
    if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
        return f"MuJoCo reported a bad acceleration at t = {data.time:.3f} s"
    if not np.all(np.isfinite(data.qpos)):
        return f"non-finite state at t = {data.time:.3f} s"
    return ""


def chattering_index(tau: np.ndarray, t: np.ndarray, skip: float = CHATTER_SKIP) -> np.ndarray:
    """Total variation of each motor torque per second after ``skip`` seconds (N m/s).

    .. math:: \\chi_i = \\frac{1}{t_{end} - t_0}\\sum_k |\\tau_{i,k+1} - \\tau_{i,k}|
    """
    keep = t >= skip
    if keep.sum() < 2:
        return np.zeros(tau.shape[1])
    span = t[keep][-1] - t[keep][0]
    return np.sum(np.abs(np.diff(tau[keep], axis=0)), axis=0) / span


def compute_metrics(traces: dict[str, np.ndarray], spec: RunSpec, wall: float) -> dict[str, Any]:
    """The metrics of metrics.json from a run's traces (rad, N m/s, m, s)."""
    e = traces["e"]
    t = traces["t"]
    sim_time = float(len(t) * CONTROL_DT)
    return {
        "controller": spec.controller,
        "disturbance": spec.disturbance,
        "seed": spec.seed,
        "variant": spec.variant,
        "rmse_rad": np.sqrt(np.mean(e[:, :3] ** 2, axis=0)).tolist(),
        "rmse_rad_all": float(np.sqrt(np.mean(e[:, :3] ** 2))),
        "max_abs_err_rad": np.max(np.abs(e[:, :3]), axis=0).tolist(),
        "wrist_rmse_rad": np.sqrt(np.mean(e[:, 3:] ** 2, axis=0)).tolist(),
        "chattering": chattering_index(traces["tau"][:, :3], t).tolist(),
        "loop_closure_max_m": float(np.max(traces["loop_closure"])),
        "sim_time_s": sim_time,
        "wall_time_s": float(wall),
        "realtime_factor": float(sim_time / wall),
    }
