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
(``recording_wall_s``) and of ``trimule reproduce``; (h) the Gymnasium environment's step,
one tick a step (``env``) and with the action held for :data:`HELD_TICKS` ticks
(``env_held``), in steps and ticks per second, interleaved. Nothing here asserts a time: CI runs
``--quick`` only to keep the benchmark working.

One measurement family a module: ``floor`` (a), ``closed_loop`` (b, c: both callbacks, the
run's shares, the servo drive, two threads), ``model`` (d, e), ``ticks`` (f), ``environment``
(h), ``programs`` (c', g: a fresh ``trimule run``, the study, the recording, reproduce);
``command`` runs them in order into the JSON document, ``table`` prints it, ``common`` holds
the measured run's spec, the timer and the progress bar.
"""

from __future__ import annotations

from trimule_mj.experiments.bench.closed_loop import closed_loop_costs, servo_costs, threaded_runs
from trimule_mj.experiments.bench.command import run_benchmarks
from trimule_mj.experiments.bench.common import BENCH_SPEC, BenchProgress, bench_spec
from trimule_mj.experiments.bench.environment import HELD_TICKS, env_costs
from trimule_mj.experiments.bench.floor import floor_replay
from trimule_mj.experiments.bench.model import model_costs, model_eval_native_us
from trimule_mj.experiments.bench.programs import (
    fresh_run,
    recording_wall,
    reproduce_wall,
    study_points,
    study_runs_per_s,
)
from trimule_mj.experiments.bench.table import format_table
from trimule_mj.experiments.bench.ticks import tick_costs, tick_laws

__all__ = [
    "BENCH_SPEC",
    "HELD_TICKS",
    "BenchProgress",
    "bench_spec",
    "closed_loop_costs",
    "env_costs",
    "floor_replay",
    "format_table",
    "fresh_run",
    "model_costs",
    "model_eval_native_us",
    "recording_wall",
    "reproduce_wall",
    "run_benchmarks",
    "servo_costs",
    "study_points",
    "study_runs_per_s",
    "threaded_runs",
    "tick_costs",
    "tick_laws",
]
