"""The benchmark's document as a readable table: each cost and its ratio to its reference."""

from __future__ import annotations

from typing import Any

Row = tuple[str, str, str]
"""(what was measured, its cost, the cost against its reference)."""


def _closed_loop_rows(out: dict[str, Any]) -> list[Row]:
    """The floor, the closed loop under both callbacks, the user-visible run in this process
    and in a fresh one, with their shares."""
    floor = out["floor_us_per_step"]
    fresh = out["fresh_run"]
    return [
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
            f"{fresh['wall_time_s'] * 1e3:.1f} ms",
            f"{out['fresh_run_ratio']:.2f}x floor, "
            f"realtime x{out['fresh_run_realtime_factor']:.0f}",
        ),
        (
            "  of which reference and setup",
            f"{fresh['setup_wall_s'] * 1e3:.1f} ms",
            f"{100 * out['fresh_run_setup_share']:.1f} % of the run",
        ),
        (
            "  before it: kernels loaded (startup_s)",
            f"{fresh['startup_s']:.3f} s",
            f"process {fresh['process_s']:.2f} s in all",
        ),
    ]


def _model_rows(out: dict[str, Any]) -> list[Row]:
    """One model evaluation, in compiled code and from Python, against the numpy reference."""
    return [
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


def _tick_rows(out: dict[str, Any]) -> list[Row]:
    """One tick under each law against the floor's tick (its physics steps), and the Gymnasium
    environment's step at one tick a step and with the action held over several."""
    floor = out["floor_us_per_step"] * out["steps_per_tick"]
    rows = [
        (f"tick: {name}", f"{us:.2f} us/tick", f"{us / floor:.2f}x floor")
        for name, us in out["tick_us"].items()
    ]
    env, held = out["env"], out["env_held"]
    rows.append(
        (
            "Gymnasium env step (MSMC + zero residual)",
            f"{env['us_per_step']:.2f} us/step",
            f"{env['ratio_to_native_tick']:.2f}x a native tick, "
            f"{env['steps_per_s']:.0f} steps/s/core",
        )
    )
    rows.append(
        (
            f"  with ticks_per_step={held['ticks_per_step']} (action held)",
            f"{held['us_per_step']:.2f} us/step",
            f"{held['steps_per_s']:.0f} steps/s, {held['ticks_per_s']:.0f} ticks/s/core "
            f"({held['speedup_per_tick']:.2f}x k=1's; {held['ratio_to_native_tick']:.2f}x "
            "a native tick, per tick)",
        )
    )
    return rows


def _servo_rows(out: dict[str, Any]) -> list[Row]:
    """The servo drive's floor and closed loop."""
    sv = out["servo"]
    return [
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
        (
            "servo drive: the whole run call",
            f"{sv['run_us_per_step']:.2f} us/step",
            f"{sv['run_ratio']:.2f}x its floor",
        ),
        (
            "servo drive: cascade, velocity loop every step",
            f"{sv['cascade_us_per_step']:.2f} us/step",
            f"{sv['cascade_cost_ratio']:.2f}x its floor",
        ),
    ]


def _program_rows(out: dict[str, Any]) -> list[Row]:
    """Two runs in two threads, the study's throughput, the recording and reproduce."""
    th = out["two_native_runs_in_two_threads"]
    rows = [
        (
            "2 native runs: in 2 threads / one after another",
            f"{th['threads_s']:.3f} / {th['sequential_s']:.3f} s",
            f"speed-up {th['speedup']:.2f}x",
        ),
        (
            "robustness study",
            f"{out['study_runs_per_s_per_core']:.2f} runs/s/core",
            f"{out['study_runs']} runs, {100 * out['study_stepping_share']:.0f} % stepping",
        ),
        (
            "five-axis program: plan / MSMC run",
            f"{out['program']['plan_s']:.3f} / {out['program']['run_s']:.3f} s",
            f"cycle {out['program']['cycle_s']:.2f} s, "
            f"{out['program']['realtime_factor']:.1f}x real time",
        ),
        (
            "Rerun recording of the run",
            f"{out['recording_wall_s']:.3f} s",
            f"{out['recording_overhead']:.2f}x the run",
        ),
    ]
    if out["reproduce_wall_s"] is not None:
        rows.append(("trimule reproduce", f"{out['reproduce_wall_s']:.1f} s", ""))
    return rows


ROWS = (_closed_loop_rows, _model_rows, _tick_rows, _servo_rows, _program_rows)
"""The table's groups of rows, in its order."""


def format_table(out: dict[str, Any]) -> str:
    """The benchmark as a readable table: each cost and its ratio to its reference."""
    rows = [row for group in ROWS for row in group(out)]
    width = max(len(r[0]) for r in rows)
    mode = "quick" if out["quick"] else "full"
    lines = [
        f"trimule bench ({mode}: {out['simulated_s']:g} s of the S path, best of "
        f"{out['repeats']}, interleaved; the floor's replay strays by at most "
        f"{out['floor_replay_max_dq']:.1e} rad or m of qpos)"
    ]
    lines += [f"{a:<{width}}  {b:>18}  {c}" for a, b, c in rows]
    return "\n".join(lines)
