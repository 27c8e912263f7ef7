"""(b)-(c) The closed loop against its floor: the native and the Python callback per physics
step, the user-visible run with its shares of setup and metrics, the servo drive, two threads."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import trimule_mj
from trimule_mj.experiments.bench.common import BenchProgress, bench_spec, physics_steps
from trimule_mj.experiments.bench.floor import floor_replay
from trimule_mj.sim.closed_loop import (
    RunResult,
    RunSpec,
    clear_reference_cache,
    run_closed_loop,
)


def warm_up(robot: trimule_mj.Robot, path: trimule_mj.Trajectory, spec: RunSpec) -> None:
    """Compile the kernels and load the caches: a short run of ``spec``'s law under each
    callback."""
    short = RunSpec(spec.controller, spec.disturbance, spec.seed, duration=0.05)
    run_closed_loop(robot, path, short, progress=False)
    run_closed_loop(robot, path, short, native=False, progress=False)


def closed_loop_costs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    duration: float,
    repeats: int,
    bar: BenchProgress,
) -> tuple[dict[str, float], RunResult]:
    """(a)-(c) The measured run (:func:`bench_spec` of ``duration`` s) against its floor, the
    floor and both callbacks interleaved (the three see the same machine load), best of
    ``repeats``. Returns the document's entries (us per physics step and their ratios to the
    floor, the run's wall time and its shares of reference sampling and setup and of the
    metrics) and the first run. 2 + 1 per repeat steps on ``bar``."""
    spec, n_steps = bench_spec(duration), physics_steps(robot, duration)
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
    costs = {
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
    }
    return costs, first


def servo_costs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    spec: RunSpec,
    repeats: int,
    bar: BenchProgress,
) -> dict[str, Any]:
    """The measured run on the servo drive against its own floor: MuJoCo stepping the same
    servo plant (its physics steps per tick) with the run's torques and disturbance
    (us per physics step; the law runs once per tick, not per step), the stepping alone and
    the whole call (``run_ratio``), and the cascade's run, whose drive velocity loop runs at
    every physics step, against the same floor. 1 + 1 per repeat steps."""
    from dataclasses import replace

    from trimule_mj.plant.drive import load_drive

    bar.start("the servo drive: its run and its floor")
    servo_spec = replace(spec, drive=load_drive("servo"), name=f"{spec.name}-servo")
    first = run_closed_loop(robot, path, servo_spec, progress=False)
    floor_run, replay = floor_replay(robot, path, servo_spec, first.traces)
    floor_run()
    bar.step()
    cascade_spec = replace(servo_spec, controller="cascade", name=f"{spec.name}-cascade-servo")
    run_closed_loop(robot, path, cascade_spec, progress=False)
    floors, runs, cascades = [], [], []
    for k in range(repeats):
        bar.start(f"servo drive: floor and native callback, repeat {k + 1} of {repeats}")
        t0 = time.perf_counter()
        floor_run()
        floors.append(time.perf_counter() - t0)
        clear_reference_cache()
        runs.append(run_closed_loop(robot, path, servo_spec, progress=False).metrics)
        clear_reference_cache()
        cascades.append(run_closed_loop(robot, path, cascade_spec, progress=False).metrics)
        bar.step()
    n_ticks = len(first.traces["t"])
    steps_per_tick = servo_spec.drive.steps_per_tick  # type: ignore[union-attr]
    n_steps = n_ticks * steps_per_tick
    floor = 1e6 * min(floors) / n_steps
    closed = 1e6 * min(m["stepping_wall_s"] for m in runs) / n_steps
    run_us = 1e6 * min(m["wall_time_s"] for m in runs) / n_steps
    cascade = 1e6 * min(m["stepping_wall_s"] for m in cascades) / n_steps
    return {
        "steps_per_tick": steps_per_tick,
        "floor_us_per_step": floor,
        "closed_loop_us_per_step": closed,
        "step_cost_ratio": closed / floor,
        "run_us_per_step": run_us,
        "run_ratio": run_us / floor,
        "cascade_us_per_step": cascade,
        "cascade_cost_ratio": cascade / floor,
        "floor_replay_max_dq": replay,
    }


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
