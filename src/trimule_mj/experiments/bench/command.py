"""``trimule bench``'s measurements in their order, and the JSON document they make."""

from __future__ import annotations

import os
import platform
import sys
from typing import Any

import mujoco
import numpy as np

import trimule_mj
from trimule_mj.experiments.bench.closed_loop import (
    closed_loop_costs,
    servo_costs,
    threaded_runs,
    warm_up,
)
from trimule_mj.experiments.bench.common import BenchProgress, bench_spec, physics_steps
from trimule_mj.experiments.bench.environment import HELD_TICKS, env_costs
from trimule_mj.experiments.bench.model import model_costs
from trimule_mj.experiments.bench.programs import (
    fresh_run,
    program_cycle,
    recording_wall,
    reproduce_wall,
    study_points,
    study_runs_per_s,
)
from trimule_mj.experiments.bench.ticks import tick_costs, tick_laws
from trimule_mj.sim.closed_loop import CONTROL_DT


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
    total = 8 + 4 * repeats + len(tick_laws(quick)) + len(study_points(quick)) + int(reproduce)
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
    spec = bench_spec(duration)
    warm_up(robot, path, spec)
    bar.step()
    closed, first = closed_loop_costs(robot, path, duration, repeats, bar)
    servo = servo_costs(robot, path, spec, repeats, bar)
    bar.start("writing the run's Rerun recording")
    t_record = recording_wall(robot, path, first, repeats)
    bar.step()
    bar.start("one control tick under each law")
    ticks = tick_costs(robot, path, duration, repeats, quick, done=bar.step)
    bar.start("the analytic model: compiled, from Python, numpy, batched")
    model = model_costs(robot, path, quick, repeats)
    bar.step()
    bar.start("the robustness study's points on one core")
    study_rate, study_runs, study_stepping = study_runs_per_s(quick, done=bar.step)
    bar.start("the bundled five-axis part program: plan and run")
    program = program_cycle(quick, repeats)
    bar.step()
    bar.start("trimule run in fresh processes")
    fresh = fresh_run(duration, repeats, done=bar.step)
    bar.start("two native runs in two threads")
    threads = threaded_runs(robot, path, spec, repeats, done=bar.step)
    bar.start(f"the Gymnasium environment, 1 and {HELD_TICKS} ticks per step")
    env = env_costs(duration, repeats, (1, HELD_TICKS))
    bar.step()
    reproduce_s = None
    if reproduce:
        bar.start("trimule reproduce" + (" --quick" if quick else "") + " in a fresh process")
        reproduce_s = reproduce_wall(quick, waiting=bar.refresh)
        bar.step()
    n_steps = physics_steps(robot, duration)
    floor, wall = closed["floor_us_per_step"], closed["closed_loop_wall_s"]
    steps_per_tick = round(CONTROL_DT / robot.model.opt.timestep)  # the ideal plant's
    native_tick = closed["closed_loop_us_per_step"] * steps_per_tick
    return {
        "quick": quick,
        "repeats": repeats,
        "simulated_s": duration,
        "steps_per_tick": steps_per_tick,
        **closed,
        "fresh_run": fresh,
        "fresh_run_ratio": 1e6 * fresh["wall_time_s"] / n_steps / floor,
        "fresh_run_setup_share": fresh["setup_wall_s"] / fresh["wall_time_s"],
        "fresh_run_realtime_factor": duration / fresh["wall_time_s"],
        **model,
        "recording_wall_s": t_record,
        "recording_overhead": t_record / wall,
        "reproduce_wall_s": reproduce_s,
        "tick_us": ticks,
        "servo": servo,
        "two_native_runs_in_two_threads": threads,
        "env": {**env[1], "ratio_to_native_tick": env[1]["us_per_tick"] / native_tick},
        "env_held": {
            **env[HELD_TICKS],
            "ratio_to_native_tick": env[HELD_TICKS]["us_per_tick"] / native_tick,
            "speedup_per_tick": env[HELD_TICKS]["ticks_per_s"] / env[1]["ticks_per_s"],
        },
        "study_runs_per_s_per_core": study_rate,
        "study_runs": study_runs,
        "study_stepping_share": study_stepping,
        "program": program,
        "versions": versions(),
        "machine": machine(),
    }


def versions() -> dict[str, str]:
    """The versions the measurements were taken with."""
    return {
        "trimule_mj": trimule_mj.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def machine() -> dict[str, Any]:
    """The machine they were taken on."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
    }
