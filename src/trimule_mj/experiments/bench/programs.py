"""(c') and (g) What a user starts: ``trimule run`` in a fresh process, the robustness study,
a run's Rerun recording and ``trimule reproduce``."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import trimule_mj
from trimule_mj.experiments.bench.common import BENCH_SPEC, best_of
from trimule_mj.sim.closed_loop import RunResult


def study_points(quick: bool) -> list[dict[str, Any]]:
    """The points :func:`study_runs_per_s` runs: the robustness study's (quick mode: its first
    3 points, for 0.2 s each)."""
    from trimule_mj.experiments.study.points import expand_points
    from trimule_mj.experiments.study.spec import load_study

    points = expand_points(load_study("robustness"))
    if quick:
        points = [dict(p, duration_s=0.2) for p in points[:3]]
    return points


def study_runs_per_s(
    quick: bool, done: Callable[[], object] | None = None
) -> tuple[float, int, float]:
    """(g) The robustness study's points (:func:`study_points`) run one after another on one
    core: (runs/s, runs, the share of the time its runs spent stepping the plant: what is not
    physics is the study's own cost per point); ``done`` is called after each point (inside
    the timing: a progress bar's update costs microseconds against a run's tenths of a
    second)."""
    from trimule_mj.experiments.study.execution import run_point

    points = study_points(quick)
    stepping = 0.0
    t0 = time.perf_counter()
    for point in points:
        stepping += run_point(point).get("stepping_wall_s", 0.0)
        if done is not None:
            done()
    elapsed = time.perf_counter() - t0
    return len(points) / elapsed, len(points), stepping / elapsed


def program_cycle(quick: bool, repeats: int) -> dict[str, float]:
    """(g') The bundled five-axis part program: planning it (parse, feed plan, sampling; s),
    running MSMC along it (s, the whole ``simulate`` call), its cycle (the program's simulated
    time, s) and the run's real-time factor, best of ``repeats``. Quick mode runs its first
    0.2 s."""
    from trimule_mj.path.programs import bundled_program_path, load_program

    file = bundled_program_path("five_axis.nc")
    program = load_program(file)
    duration = 0.2 if quick else None
    plan = best_of(lambda: load_program(file), repeats)
    run = best_of(lambda: trimule_mj.simulate("msmc", path=program, duration=duration), repeats)
    cycle = 0.2 if quick else float(program.duration)
    return {"plan_s": plan, "run_s": run, "cycle_s": cycle, "realtime_factor": cycle / run}


def recording_wall(
    robot: trimule_mj.Robot, path: trimule_mj.Trajectory, result: RunResult, repeats: int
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
        return best_of(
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


def reproduce_wall(quick: bool, waiting: Callable[[], object] | None = None) -> float:
    """Wall time (s) of ``trimule reproduce`` in a fresh process (--quick in quick mode);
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
