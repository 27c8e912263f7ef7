"""The benchmark runs and reports every key (it asserts nothing about time)."""

from __future__ import annotations

import math
import re

import pytest

from trimule_mj.experiments import bench
from trimule_mj.experiments.bench import (
    HELD_TICKS,
    format_table,
    run_benchmarks,
    study_points,
    tick_laws,
)


def test_quick_benchmark_reports_every_measurement(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_benchmarks(quick=True, reproduce=False, progress=True)
    for key in (
        "floor_us_per_step",
        "closed_loop_us_per_step",
        "step_cost_ratio",
        "realtime_factor",
        "model_eval_us",
        "batched_samples_per_s",
        "recording_wall_s",
        "recording_overhead",
    ):
        assert math.isfinite(out[key]) and out[key] > 0, key
    assert out["step_cost_ratio"] == out["closed_loop_us_per_step"] / out["floor_us_per_step"]
    assert set(out["versions"]) >= {"trimule_mj", "mujoco", "numpy", "python"}
    for key in (
        "python_callback_ratio",
        "run_ratio",
        "model_eval_native_us",
        "study_runs_per_s_per_core",
        "setup_share",
        "metrics_share",
        "fresh_run_ratio",
        "fresh_run_setup_share",
    ):
        assert math.isfinite(out[key]) and out[key] > 0, key
    # The floor replays the run itself: same plant, first state and applied torques.
    assert out["floor_replay_max_dq"] == 0.0
    assert out["run_ratio"] >= out["step_cost_ratio"] * (1 - out["setup_share"]) * 0.5
    assert out["setup_share"] + out["metrics_share"] < 1.0
    fresh = out["fresh_run"]
    assert fresh["setup_wall_s"] + fresh["stepping_wall_s"] < fresh["wall_time_s"]
    assert fresh["wall_time_s"] + fresh["startup_s"] < fresh["process_s"]
    # The servo drive against its own floor: the same servo plant, stepped as often per tick.
    from trimule_mj.plant.drive import load_drive

    servo = out["servo"]
    assert servo["steps_per_tick"] == load_drive("servo").steps_per_tick
    assert servo["step_cost_ratio"] == servo["closed_loop_us_per_step"] / servo["floor_us_per_step"]
    assert servo["floor_replay_max_dq"] == 0.0  # the floor replays the servo run itself
    assert servo["run_ratio"] == servo["run_us_per_step"] / servo["floor_us_per_step"]
    assert servo["run_ratio"] >= servo["step_cost_ratio"]  # the call holds its stepping
    assert "servo drive: closed loop" in format_table(out)
    assert "servo drive: the whole run call" in format_table(out)
    # The study's runs step the plant most of their time; the program is planned and run.
    assert 0.0 < out["study_stepping_share"] < 1.0
    program = out["program"]
    assert program["cycle_s"] == pytest.approx(0.2)  # quick mode: its first 0.2 s
    assert program["realtime_factor"] == program["cycle_s"] / program["run_s"]
    assert program["plan_s"] > 0.0 and "five-axis program" in format_table(out)
    threads = out["two_native_runs_in_two_threads"]
    assert threads["speedup"] == threads["sequential_s"] / threads["threads_s"] > 0
    table = format_table(out)
    assert "native callback" in table and "robustness study" in table and "2 threads" in table
    assert "rad or m of qpos" in table.splitlines()[0]  # the replay error has its unit
    # Its progress went to stderr, step by step, naming each measurement, and ended at the
    # total it announced.
    err = capsys.readouterr().err
    counts = [(int(a), int(b)) for a, b in re.findall(r"trimule bench: (\d+)/(\d+) steps", err)]
    total = 8 + 4 * out["repeats"] + len(tick_laws(True)) + len(study_points(True))
    assert counts[0] == (0, total) and counts[-1] == (total, total)
    assert [n for n, _ in counts] == sorted(n for n, _ in counts)
    env = out["env"]  # the Gymnasium environment's step beside the native tick
    assert env["steps"] == round(out["simulated_s"] / 1e-3) and env["steps_per_s"] > 0
    from trimule_mj.plant.mjcf import TIMESTEP

    assert out["steps_per_tick"] == round(1e-3 / TIMESTEP)  # a native tick steps that often
    native_tick = out["closed_loop_us_per_step"] * out["steps_per_tick"]
    assert env["ratio_to_native_tick"] == env["us_per_step"] / native_tick
    assert env["ticks_per_step"] == 1 and env["ticks_per_s"] == env["steps_per_s"]
    assert "Gymnasium env step" in table
    # ... and with the action held over HELD_TICKS ticks, measured in the same run.
    held = out["env_held"]
    assert held["ticks_per_step"] == HELD_TICKS
    assert held["steps"] == math.ceil(env["steps"] / HELD_TICKS)
    assert held["ticks_per_s"] == pytest.approx(held["steps_per_s"] * env["steps"] / held["steps"])
    assert held["speedup_per_tick"] == held["ticks_per_s"] / env["ticks_per_s"] > 0
    assert f"with ticks_per_step={HELD_TICKS}" in table and "ticks/s/core" in table
    for what in (
        "the measured run",
        "one control tick",
        "robustness study",
        "two threads",
        "Gymnasium",
    ):
        assert what in err, what


def test_bench_progress_follows_its_option(monkeypatch: pytest.MonkeyPatch) -> None:
    """``--no-progress`` turns the bar off; without it, the terminal decides (None)."""
    from trimule_mj.cli import main

    seen: list[object] = []

    class Stop(Exception):
        pass

    def record(**kwargs: object) -> None:
        seen.append(kwargs["progress"])
        raise Stop

    monkeypatch.setattr(bench, "run_benchmarks", record)
    for argv in (["bench", "--quick", "--no-progress"], ["bench", "--quick"]):
        with pytest.raises(Stop):
            main(argv)
    assert seen == [False, None]


def test_the_step_profile_script_prints_every_stage_of_both_plants() -> None:
    """scripts/profile_step.py --quick (what docs/design.md's profile came from) runs and
    names every stage of both plants; its numbers are timings, asserted nothing of."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "profile_step.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--quick", "--options"],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert out.count("constraint solver (mj_fwdConstraint)") == 2
    assert "ideal plant" in out and "servo plant" in out and "constraint rows 9" in out
    # The options' replay: the bundled plant against itself strays by nothing; a solver that
    # is not Newton's changes the trace (so the departure column can tell).
    import re

    rows = dict(re.findall(r"^  (as bundled|solver CG) .*max \|dq\| (\S+)", out, re.M))
    assert float(rows["as bundled"]) == 0.0 and float(rows["solver CG"]) > 1e-12
