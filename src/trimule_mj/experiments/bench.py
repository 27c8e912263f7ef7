"""Benchmarks of the costs that matter, measured side by side in one process (``trimule bench``).

Every ratio compares two measurements of the same run, interleaved and best-of-N (the machine
may be shared): (a) the floor: ``mujoco.rollout`` stepping the same plant in C from the run's
first state with the run's own applied torques (ctrl and the disturbance's qfrc_applied, so
the loops stay closed and the trajectory is the run's: ``floor_replay_max_dq`` says how far
the replay strays, 0 when bit-identical); (b) the MSMC closed loop per physics step, from the
native callback and from the Python callback; (c) the user-visible run (``wall_time_s``:
spec to metrics) against the floor, with its shares of reference sampling and setup (spec
to the first step) and of the metrics, in this process and in a fresh ``trimule run`` process
(its ``startup_s``, the kernels' loading, apart); (d) one evaluation of forward
kinematics + (M_J, C_J, G_J) timed inside compiled code, and from Python, beside the numpy
reference; (e) the batched analytic torque; (f) one control tick under each law, a Python
user law and a compiled user law; (g) the robustness study's throughput, runs per second on
one core (a tiny study in quick mode); the cost of writing a run's Rerun recording
(``recording_wall_s``) and of ``trimule reproduce``. Nothing here asserts a time: CI runs
``--quick`` only to keep the benchmark working.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np
from numba import njit

import trimule_mj
from trimule_mj.control.base import NumbaLaw
from trimule_mj.control.observation import OUT, O, Observation
from trimule_mj.jit import JIT
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.model.compiled import FastModel, model_terms_from_encoders
from trimule_mj.names import LAWS
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.closed_loop import (
    RunSpec,
    clear_reference_cache,
    prepare_run,
    run_closed_loop,
)
from trimule_mj.sim.torque_check import analytic_torques

BENCH_SPEC = RunSpec("msmc", "dis1", 0, name="bench")
"""The measured run (its duration set by the mode): dis1 puts no force on the tool."""


class BenchProgress:
    """A tqdm bar on stderr over the benchmark's steps (a run, a repeat, a study point...),
    naming the measurement under way; its updates fall between the timed sections (but for
    the study's, one a point: microseconds against a run's tenths of a second).

    The steps differ in cost (``trimule reproduce`` alone is one step), so the bar shows the
    steps done and the elapsed time, not tqdm's estimate of the time left."""

    def __init__(self, total: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            desc="trimule bench",
            unit="step",
            file=sys.stderr,
            disable=not enabled,
            bar_format="{desc}: {n}/{total} steps |{bar}| {elapsed} elapsed{postfix}",
        )

    def start(self, what: str) -> None:
        """Name the measurement under way (shown at once)."""
        self.bar.set_postfix_str(what)

    def step(self) -> None:
        """One step done."""
        self.bar.update(1)

    def refresh(self) -> None:
        """Redraw (the elapsed time) during a long step."""
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def floor_us_per_step(
    robot: trimule_mj.Robot, joints0: np.ndarray, n_steps: int, repeats: int
) -> float:
    """(a) us per physics step of mujoco.rollout with constant (gravity-holding) ctrl."""
    from trimule_mj.plant.probe import PlantProbe

    model = robot.model
    data = mujoco.MjData(model)
    qpos, qvel = robot.plant_state(joints0, np.zeros(5))
    probe = PlantProbe(robot)
    probe.set_state(qpos, qvel)
    hold, _ = probe.inverse_dynamics(np.zeros(model.nv))
    data.qpos[:], data.qvel[:] = qpos, qvel
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    ctrl = np.tile(hold, (1, n_steps, 1))
    mujoco.rollout.rollout(model, data, state0[None], ctrl[:, :10])  # warm-up
    return (
        1e6
        * _best(lambda: mujoco.rollout.rollout(model, data, state0[None], ctrl), repeats)
        / n_steps
    )


class _PythonGravityPD:
    """A Python user law (numpy on the Observation): tau = G_J - diag(M_J)(w^2 e + 2 w e_dot)."""

    name = "python_user_law"
    uses_model = True

    def reset(self) -> None:
        """Stateless."""

    def __call__(self, obs: Observation) -> np.ndarray:
        w = 100.0
        assert obs.M_J is not None and obs.G_J is not None
        return obs.G_J - np.diag(obs.M_J) * (w * w * obs.e + 2.0 * w * obs.e_dot)


@njit(**JIT)
def _gravity_pd_kernel(
    obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray
) -> None:
    """The same law as a compiled user kernel (gains: w)."""
    w = gains[0]
    for i in range(3):
        pd = w * w * obs[O.e + i] + 2.0 * w * obs[O.e_dot + i]
        out[OUT.tau + i] = obs[O.G_J + i] - obs[O.M_J + 4 * i] * pd


def tick_laws(quick: bool) -> dict[str, Any]:
    """The laws :func:`tick_costs` times, by name: every built-in law (quick mode: MSMC), a
    Python user law and a compiled user law."""
    laws: dict[str, Any] = {name: name for name in (("msmc",) if quick else LAWS)}
    laws["python_user_law"] = _PythonGravityPD()
    laws["compiled_user_law"] = NumbaLaw(
        _gravity_pd_kernel, [100.0], uses_model=True, name="compiled_user_law"
    )
    return laws


def tick_costs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    duration: float,
    repeats: int,
    quick: bool = False,
    done: Callable[[], object] | None = None,
) -> dict[str, float]:
    """(f) best us per control tick (one physics step, the callback and the law) per law of
    :func:`tick_laws`; ``done`` is called after each law's runs."""
    n_ticks = int(round(duration / 0.001))
    out = {}
    for name, law in tick_laws(quick).items():
        obj = None if isinstance(law, str) else law
        short = RunSpec(name, "dis1", 0, duration=0.05, law=obj)
        run_closed_loop(robot, path, short, progress=False)  # compile
        spec = RunSpec(name, "dis1", 0, duration=duration, law=obj)
        walls = [
            run_closed_loop(robot, path, spec, progress=False).metrics["stepping_wall_s"]
            for _ in range(repeats)
        ]
        out[name] = 1e6 * min(walls) / n_ticks
        if done is not None:
            done()
    return out


def floor_replay(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    spec: RunSpec,
    traces: dict[str, np.ndarray],
) -> tuple[Callable[[], Any], float]:
    """(a) The floor of ``spec``'s run: a rollout of its plant from its first state with its
    applied ctrl and qfrc_applied per step. Returns (the timed rollout, the largest |qpos|
    difference from the run's trace, rad or m)."""
    prepared = prepare_run(robot, path, spec)
    model, data = prepared.model, prepared.data
    if np.any(io.SCHEDULE.view(prepared.schedule, "tool_force")):
        raise ValueError("the floor replays runs without a tool force")
    steps_per_tick = prepared.n_steps // prepared.n_ticks
    n = prepared.n_steps
    qfrc = np.zeros((prepared.n_ticks, model.nv))
    dofs = io.ICFG.view(prepared.icfg, "dof_adr")[:3]
    scale = io.CONSTS.view(prepared.consts, "scale")[:3]
    qfrc[:, dofs] = scale * io.SCHEDULE.view(prepared.schedule, "dist")
    control = np.repeat(np.hstack([traces["tau"], qfrc]), steps_per_tick, axis=0)[None]
    control_spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, data, state0, full)

    def run() -> Any:
        return mujoco.rollout.rollout(model, data, state0[None], control, control_spec=control_spec)

    states = run()[0][0]
    qpos = states[steps_per_tick - 1 :: steps_per_tick, 1 : 1 + model.nq]
    replay = float(np.max(np.abs(qpos[:-1] - traces["qpos"][1:]))) if n > 1 else 0.0
    return run, replay


@njit(**JIT)
def _model_loop(
    theta: np.ndarray,
    theta_dot: np.ndarray,
    exact: bool,
    pvec: np.ndarray,
    r_state: np.ndarray,
    M: np.ndarray,
    C: np.ndarray,
    G: np.ndarray,
) -> int:
    """model_terms_from_encoders along the samples (warm-started as in the loop)."""
    total = 0
    for k in range(theta.shape[0]):
        total += model_terms_from_encoders(
            theta[k, :3], theta_dot[k, :3], theta[k, 3], theta[k, 4], exact, pvec, r_state, M, C, G
        )
    return total


def model_eval_native_us(
    fast: FastModel, theta: np.ndarray, theta_dot: np.ndarray, repeats: int
) -> float:
    """(d) us per FK + (M_J, C_J, G_J) call from compiled code, along encoder samples."""
    M, C, G = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    pvec, exact = fast.parameter_vector, fast.variant == "exact"
    r0 = np.array(fast.r_A, dtype=float)

    def loop() -> None:
        _model_loop(theta, theta_dot, exact, pvec, r0.copy(), M, C, G)

    loop()
    return 1e6 * _best(loop, repeats) / len(theta)


def study_points(quick: bool) -> list[dict[str, Any]]:
    """The points :func:`study_runs_per_s` runs: the robustness study's (quick mode: its first
    3 points, for 0.2 s each)."""
    from trimule_mj.experiments.study.points import expand_points
    from trimule_mj.experiments.study.spec import load_study

    points = expand_points(load_study("robustness"))
    if quick:
        points = [dict(p, duration_s=0.2) for p in points[:3]]
    return points


def study_runs_per_s(quick: bool, done: Callable[[], object] | None = None) -> tuple[float, int]:
    """(g) The robustness study's points (:func:`study_points`) run one after another on one
    core: (runs/s, runs); ``done`` is called after each point (inside the timing: a progress
    bar's update costs microseconds against a run's tenths of a second)."""
    from trimule_mj.experiments.study.execution import run_point

    points = study_points(quick)
    t0 = time.perf_counter()
    for point in points:
        run_point(point)
        if done is not None:
            done()
    return len(points) / (time.perf_counter() - t0), len(points)


def threaded_runs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    spec: RunSpec,
    repeats: int,
    done: Callable[[], object] | None = None,
) -> dict[str, float]:
    """Two native runs of ``spec`` one after the other, then in two threads (best wall times,
    s, interleaved): MuJoCo's step releases the GIL and the callback routes by mjData, so the
    two may overlap on two cores; the speed-up is sequential / threaded. ``done`` is called
    after each repeat (outside the timing)."""
    from concurrent.futures import ThreadPoolExecutor

    def one(_: int = 0) -> None:
        run_closed_loop(robot, path, spec, progress=False)

    sequential, threaded = [], []
    with ThreadPoolExecutor(max_workers=2) as pool:
        for _ in range(repeats):
            t0 = time.perf_counter()
            one()
            one()
            sequential.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            list(pool.map(one, range(2)))
            threaded.append(time.perf_counter() - t0)
            if done is not None:
                done()
    return {
        "sequential_s": min(sequential),
        "threads_s": min(threaded),
        "speedup": min(sequential) / min(threaded),
    }


def env_costs(duration: float, repeats: int) -> dict[str, float]:
    """(h) The Gymnasium environment (:mod:`trimule_mj.envs`): best us per ``step`` over an
    episode of ``duration`` s with MSMC's torque and a zero residual (``residual_to="msmc"``;
    the same bits as the native run), and the steps per second on this one core."""
    from trimule_mj.envs.tracking import TrackingEnv

    env = TrackingEnv("dis1", residual_to="msmc", duration=duration)
    zero = np.zeros(3)

    def episode() -> int:
        env.reset(seed=0)
        n, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(zero)
            n, done = n + 1, terminated or truncated
        return n

    steps = episode()  # loads the kernels
    best = _best(episode, repeats)
    return {"us_per_step": 1e6 * best / steps, "steps_per_s": steps / best, "steps": steps}


def run_benchmarks(
    quick: bool = False, reproduce: bool = True, progress: bool | None = None
) -> dict[str, Any]:
    """All measurements as the JSON document ``trimule bench --json`` writes.

    Args:
        quick: short horizons (2 s runs, 2 repeats, a 3-point study), as CI runs it.
        reproduce: also time ``trimule reproduce`` (``--quick`` in quick mode).
        progress: a progress bar of the steps on stderr (:class:`BenchProgress`); None shows
            it when stderr is a terminal.
    """
    repeats = 2 if quick else 5
    total = 7 + 4 * repeats + len(tick_laws(quick)) + len(study_points(quick)) + int(reproduce)
    bar = BenchProgress(total, sys.stderr.isatty() if progress is None else bool(progress))
    try:
        return _run_benchmarks(quick, reproduce, repeats, bar)
    finally:
        bar.close()


def _run_benchmarks(
    quick: bool, reproduce: bool, repeats: int, bar: BenchProgress
) -> dict[str, Any]:
    """:func:`run_benchmarks`, its steps counted on ``bar`` (7 + 4 per repeat + one per tick
    law and per study point + 1 for reproduce)."""
    bar.start("loading the robot and compiling the kernels")
    robot = trimule_mj.load_robot()
    path = trimule_mj.s_path()
    duration = 2.0 if quick else path.duration
    n_steps = int(round(duration / robot.model.opt.timestep))
    ref, ref_dot, ref_ddot = path.sample(np.arange(0.0, path.duration, 0.001))
    spec = RunSpec(
        BENCH_SPEC.controller,
        BENCH_SPEC.disturbance,
        BENCH_SPEC.seed,
        duration=duration,
        name=BENCH_SPEC.name,
    )
    short = RunSpec(spec.controller, spec.disturbance, spec.seed, duration=0.05)
    run_closed_loop(robot, path, short, progress=False)  # compile / load the caches
    run_closed_loop(robot, path, short, native=False, progress=False)
    bar.step()
    bar.start(f"the measured run ({duration:g} s of MSMC under dis1)")
    first = run_closed_loop(robot, path, spec, progress=False)
    bar.step()
    bar.start("the floor: mujoco.rollout replaying the run")
    floor_run, replay = floor_replay(robot, path, spec, first.traces)
    floor_run()
    bar.step()
    floors, natives, pythons = [], [], []
    for k in range(repeats):  # interleaved: the three see the same machine load
        bar.start(f"floor, native and Python callback, repeat {k + 1} of {repeats}")
        t0 = time.perf_counter()
        floor_run()
        floors.append(time.perf_counter() - t0)
        clear_reference_cache()  # every measured run samples its own reference
        natives.append(run_closed_loop(robot, path, spec, progress=False).metrics)
        clear_reference_cache()
        pythons.append(run_closed_loop(robot, path, spec, native=False, progress=False).metrics)
        bar.step()
    floor = 1e6 * min(floors) / n_steps
    fastest = min(natives, key=lambda m: m["wall_time_s"])
    closed = 1e6 * min(m["stepping_wall_s"] for m in natives) / n_steps
    closed_py = 1e6 * min(m["stepping_wall_s"] for m in pythons) / n_steps
    run_us = 1e6 * fastest["wall_time_s"] / n_steps
    # Reference sampling and setup (spec to the first step), and the metrics after the last.
    setup = fastest["setup_wall_s"]
    after = fastest["wall_time_s"] - fastest["stepping_wall_s"] - setup
    servo = servo_costs(robot, path, spec, repeats, bar)
    bar.start("writing the run's Rerun recording")
    t_record = _recording_wall(robot, path, first, repeats)
    bar.step()
    bar.start("one control tick under each law")
    ticks = tick_costs(robot, path, duration, repeats, quick, done=bar.step)

    bar.start("the analytic model: compiled, from Python, numpy, batched")
    fast = FastModel(robot.params, "exact")
    every = 10 if quick else 1
    samples, rates = ref[::every], ref_dot[::every]
    s = robot.params.screw_ratio
    t_native = model_eval_native_us(fast, samples, rates, repeats)
    fast.terms(samples[0], rates[0])
    t_fast = _best(
        lambda: [fast.terms(samples[k], rates[k]) for k in range(len(samples))], repeats
    ) / len(samples)
    n_ref = 30 if quick else 200

    def reference() -> None:
        r_A = None
        for k in range(n_ref):
            r_A = kin.forward_module(samples[k, :3] / s, r_A)
            dyn.joint_space_terms_at(r_A, rates[k, :3], samples[k, 3], samples[k, 4])

    t_ref = _best(reference, repeats) / n_ref
    batch = slice(None, None, every)
    t_batch = _best(
        lambda: analytic_torques(robot, ref[batch], ref_dot[batch], ref_ddot[batch]), repeats
    )
    bar.step()
    bar.start("the robustness study's points on one core")
    study_rate, study_runs = study_runs_per_s(quick, done=bar.step)
    bar.start("trimule run in fresh processes")
    fresh = fresh_run(duration, repeats, done=bar.step)
    bar.start("two native runs in two threads")
    threads = threaded_runs(robot, path, spec, repeats, done=bar.step)
    bar.start("the Gymnasium environment, one step per tick")
    env = env_costs(duration, repeats)
    bar.step()
    reproduce_wall = None
    if reproduce:
        bar.start("trimule reproduce" + (" --quick" if quick else "") + " in a fresh process")
        reproduce_wall = _reproduce_wall(quick, waiting=bar.refresh)
        bar.step()
    out: dict[str, Any] = {
        "quick": quick,
        "repeats": repeats,
        "simulated_s": duration,
        "floor_us_per_step": floor,
        "floor_replay_max_dq": replay,
        "closed_loop_us_per_step": closed,
        "step_cost_ratio": closed / floor,
        "python_callback_us_per_step": closed_py,
        "python_callback_ratio": closed_py / floor,
        "run_us_per_step": run_us,
        "run_ratio": run_us / floor,
        "closed_loop_wall_s": fastest["wall_time_s"],
        "closed_loop_setup_s": setup,
        "setup_share": setup / fastest["wall_time_s"],
        "closed_loop_metrics_s": after,
        "metrics_share": after / fastest["wall_time_s"],
        "realtime_factor": duration / fastest["wall_time_s"],
        "fresh_run": fresh,
        "fresh_run_ratio": 1e6 * fresh["wall_time_s"] / n_steps / floor,
        "fresh_run_setup_share": fresh["setup_wall_s"] / fresh["wall_time_s"],
        "fresh_run_realtime_factor": duration / fresh["wall_time_s"],
        "model_eval_native_us": t_native,
        "model_eval_us": 1e6 * t_fast,
        "model_eval_reference_us": 1e6 * t_ref,
        "model_eval_speedup": t_ref / t_fast,
        "batched_samples_per_s": len(ref[batch]) / t_batch,
        "recording_wall_s": t_record,
        "recording_overhead": t_record / fastest["wall_time_s"],
        "reproduce_wall_s": reproduce_wall,
        "tick_us": ticks,
        "servo": servo,
        "two_native_runs_in_two_threads": threads,
        "env": {**env, "ratio_to_native_tick": env["us_per_step"] / closed},
        "study_runs_per_s_per_core": study_rate,
        "study_runs": study_runs,
        "versions": {
            "trimule_mj": trimule_mj.__version__,
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cpu_count": os.cpu_count(),
        },
    }
    return out


def servo_costs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    spec: RunSpec,
    repeats: int,
    bar: BenchProgress,
) -> dict[str, Any]:
    """The measured run on the servo drive against its own floor: MuJoCo stepping the same
    servo plant (its physics steps per tick) with the run's torques and disturbance
    (us per physics step; the law runs once per tick, not per step). 1 + 1 per repeat steps."""
    from dataclasses import replace

    from trimule_mj.plant.drive import load_drive

    bar.start("the servo drive: its run and its floor")
    servo_spec = replace(spec, drive=load_drive("servo"), name=f"{spec.name}-servo")
    first = run_closed_loop(robot, path, servo_spec, progress=False)
    floor_run, replay = floor_replay(robot, path, servo_spec, first.traces)
    floor_run()
    bar.step()
    floors, runs = [], []
    for k in range(repeats):
        bar.start(f"servo drive: floor and native callback, repeat {k + 1} of {repeats}")
        t0 = time.perf_counter()
        floor_run()
        floors.append(time.perf_counter() - t0)
        clear_reference_cache()
        runs.append(run_closed_loop(robot, path, servo_spec, progress=False).metrics)
        bar.step()
    n_ticks = len(first.traces["t"])
    steps_per_tick = servo_spec.drive.steps_per_tick  # type: ignore[union-attr]
    n_steps = n_ticks * steps_per_tick
    floor = 1e6 * min(floors) / n_steps
    closed = 1e6 * min(m["stepping_wall_s"] for m in runs) / n_steps
    return {
        "steps_per_tick": steps_per_tick,
        "floor_us_per_step": floor,
        "closed_loop_us_per_step": closed,
        "step_cost_ratio": closed / floor,
        "floor_replay_max_dq": replay,
    }


def format_table(out: dict[str, Any]) -> str:
    """The benchmark as a readable table: each cost and its ratio to its reference."""
    floor = out["floor_us_per_step"]
    rows = [
        ("MuJoCo floor (rollout, same plant and torques)", f"{floor:.2f} us/step", "1.00x"),
        (
            "closed loop, native callback",
            f"{out['closed_loop_us_per_step']:.2f} us/step",
            f"{out['step_cost_ratio']:.2f}x floor",
        ),
        (
            "closed loop, Python callback",
            f"{out['python_callback_us_per_step']:.2f} us/step",
            f"{out['python_callback_ratio']:.2f}x floor",
        ),
        (
            "user-visible run (wall_time_s)",
            f"{out['run_us_per_step']:.2f} us/step",
            f"{out['run_ratio']:.2f}x floor",
        ),
        (
            "  of which reference and setup",
            f"{out['closed_loop_setup_s'] * 1e3:.1f} ms",
            f"{100 * out['setup_share']:.1f} % of the run",
        ),
        (
            "  of which metrics",
            f"{out['closed_loop_metrics_s'] * 1e3:.1f} ms",
            f"{100 * out['metrics_share']:.1f} % of the run",
        ),
        (
            "trimule run, fresh process (wall_time_s)",
            f"{out['fresh_run']['wall_time_s'] * 1e3:.1f} ms",
            f"{out['fresh_run_ratio']:.2f}x floor, "
            f"realtime x{out['fresh_run_realtime_factor']:.0f}",
        ),
        (
            "  of which reference and setup",
            f"{out['fresh_run']['setup_wall_s'] * 1e3:.1f} ms",
            f"{100 * out['fresh_run_setup_share']:.1f} % of the run",
        ),
        (
            "  before it: kernels loaded (startup_s)",
            f"{out['fresh_run']['startup_s']:.3f} s",
            f"process {out['fresh_run']['process_s']:.2f} s in all",
        ),
        (
            "model evaluation, in compiled code",
            f"{out['model_eval_native_us']:.2f} us/call",
            f"{out['model_eval_reference_us'] / out['model_eval_native_us']:.0f}x numpy",
        ),
        (
            "model evaluation, from Python",
            f"{out['model_eval_us']:.2f} us/call",
            f"{out['model_eval_speedup']:.0f}x numpy",
        ),
    ]
    for name, us in out["tick_us"].items():
        rows.append((f"tick: {name}", f"{us:.2f} us/tick", f"{us / floor:.2f}x floor"))
    env = out["env"]
    rows.append(
        (
            "Gymnasium env step (MSMC + zero residual)",
            f"{env['us_per_step']:.2f} us/step",
            f"{env['ratio_to_native_tick']:.1f}x native callback, "
            f"{env['steps_per_s']:.0f} steps/s/core",
        )
    )
    sv = out["servo"]
    rows += [
        (
            f"servo drive: MuJoCo floor ({sv['steps_per_tick']} steps per tick)",
            f"{sv['floor_us_per_step']:.2f} us/step",
            "1.00x",
        ),
        (
            "servo drive: closed loop, native callback",
            f"{sv['closed_loop_us_per_step']:.2f} us/step",
            f"{sv['step_cost_ratio']:.2f}x its floor (replay strays by "
            f"{sv['floor_replay_max_dq']:.1e})",
        ),
    ]
    th = out["two_native_runs_in_two_threads"]
    rows += [
        (
            "2 native runs: in 2 threads / one after another",
            f"{th['threads_s']:.3f} / {th['sequential_s']:.3f} s",
            f"speed-up {th['speedup']:.2f}x",
        ),
        (
            "robustness study",
            f"{out['study_runs_per_s_per_core']:.2f} runs/s/core",
            f"{out['study_runs']} runs",
        ),
        (
            "Rerun recording of the run",
            f"{out['recording_wall_s']:.3f} s",
            f"{out['recording_overhead']:.2f}x the run",
        ),
    ]
    if out["reproduce_wall_s"] is not None:
        rows.append(("trimule reproduce", f"{out['reproduce_wall_s']:.1f} s", ""))
    width = max(len(r[0]) for r in rows)
    mode = "quick" if out["quick"] else "full"
    lines = [
        f"trimule bench ({mode}: {out['simulated_s']:g} s of the S path, best of "
        f"{out['repeats']}, interleaved; the floor's replay strays by at most "
        f"{out['floor_replay_max_dq']:.1e} rad or m of qpos)"
    ]
    lines += [f"{a:<{width}}  {b:>18}  {c}" for a, b, c in rows]
    return "\n".join(lines)


def _recording_wall(
    robot: trimule_mj.Robot, path: trimule_mj.Trajectory, result: Any, repeats: int
) -> float:
    """Best wall time (s) of writing a run's Rerun recording (to a new file each time)."""
    from trimule_mj.record import write_run_recording

    tips = path.tool_tip(result.traces["t"][::40])
    with tempfile.TemporaryDirectory() as tmp:
        write_run_recording(
            f"{tmp}/warm.rrd",
            result.traces,
            result.metrics,
            robot.model,
            "warm",
            reference_tip=tips,
        )
        names = iter(range(10**6))
        return _best(
            lambda: write_run_recording(
                f"{tmp}/{next(names)}.rrd",
                result.traces,
                result.metrics,
                robot.model,
                "bench",
                reference_tip=tips,
            ),
            repeats,
        )


def fresh_run(
    duration: float, repeats: int, done: Callable[[], object] | None = None
) -> dict[str, float]:
    """(c') ``trimule run`` of the benchmark's spec in fresh processes, as a user starts it:
    the metrics.json of the run with the least ``wall_time_s`` (its ``startup_s`` apart), and
    the whole process's wall time (s) beside it. ``done`` is called after each process."""
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            cmd = [
                sys.executable,
                "-m",
                "trimule_mj.cli",
                "run",
                "--controller",
                BENCH_SPEC.controller,
                "--disturbance",
                BENCH_SPEC.disturbance,
                "--seed",
                str(BENCH_SPEC.seed),
                "--duration",
                repr(duration),
                "--no-rrd",
                "--out",
                f"{tmp}/{k}",
            ]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True)
            process = time.perf_counter() - t0
            if proc.returncode != 0:
                raise RuntimeError(f"trimule run failed during the benchmark: {proc.stderr[-500:]}")
            metrics = json.loads(Path(f"{tmp}/{k}/metrics.json").read_text())
            if not best or metrics["wall_time_s"] < best["wall_time_s"]:
                best = {
                    key: float(metrics[key])
                    for key in ("wall_time_s", "setup_wall_s", "stepping_wall_s", "startup_s")
                }
                best["process_s"] = process
            if done is not None:
                done()
    return best


def _reproduce_wall(quick: bool, waiting: Callable[[], object] | None = None) -> float:
    """(e) wall time (s) of ``trimule reproduce`` in a fresh process (--quick in quick mode);
    ``waiting`` is called about once a second while it runs (a progress bar's refresh: the
    full reproduce takes minutes)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "trimule_mj.cli", "reproduce", "--out", f"{tmp}/r"]
        if quick:
            cmd.append("--quick")
        t0 = time.perf_counter()
        with subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        ) as proc:
            try:
                while True:
                    try:
                        _, stderr = proc.communicate(timeout=1.0)  # returns at the process's end
                        break
                    except subprocess.TimeoutExpired:
                        if waiting is not None:
                            waiting()
            except BaseException:  # an interrupt: stop the child, as subprocess.run does
                proc.kill()
                raise
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"trimule reproduce failed during the benchmark: {stderr[-500:]}")
    return wall
