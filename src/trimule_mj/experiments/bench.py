"""Benchmarks of the costs that matter, measured side by side in one process (``trimule bench``).

(a) the floor: MuJoCo stepping the plant with constant ctrl through ``mujoco.rollout``;
(b) the MSMC closed-loop S-path run (dis1, the real controller in the callback);
(c) one evaluation of forward kinematics + (M_J, C_J, G_J) from encoder values, beside the
    numpy reference for the ratio; (d) the batched analytic torque over the S path samples;
(e) the wall time of ``trimule reproduce``; the cost of writing a run's Rerun recording
against the run's own wall time (``recording_overhead``); and (f) the cost of one control tick
(physics step included) under every built-in law, a Python user law and a compiled user law
(``tick_us``). Nothing here asserts a time: CI
runs ``--quick`` only to keep the benchmark working.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np
from numba import njit

import trimule_mj
from trimule_mj.control.base import NumbaLaw
from trimule_mj.control.observation import O_E, O_E_DOT, O_G_J, O_M_J, OUT_TAU, Observation
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.model.compiled import FastModel
from trimule_mj.names import LAWS
from trimule_mj.sim.closed_loop import RunSpec, clear_reference_cache, run_closed_loop
from trimule_mj.sim.torque_check import analytic_torques


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def floor_us_per_step(robot: trimule_mj.Robot, joints0: np.ndarray, n_steps: int,
                      repeats: int) -> float:  # fmt: skip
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
    return 1e6 * _best(lambda: mujoco.rollout.rollout(model, data, state0[None], ctrl),
                       repeats) / n_steps  # fmt: skip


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


@njit(cache=True, error_model="numpy")
def _gravity_pd_kernel(obs: np.ndarray, gains: np.ndarray, state: np.ndarray,
                       out: np.ndarray) -> None:  # fmt: skip
    """The same law as a compiled user kernel (gains: w)."""
    w = gains[0]
    for i in range(3):
        pd = w * w * obs[O_E + i] + 2.0 * w * obs[O_E_DOT + i]
        out[OUT_TAU + i] = obs[O_G_J + i] - obs[O_M_J + 4 * i] * pd


def tick_costs(robot: trimule_mj.Robot, path: trimule_mj.Trajectory, duration: float,
               repeats: int) -> dict[str, float]:  # fmt: skip
    """(f) best us per control tick (one physics step, the callback and the law) per law."""
    laws: dict[str, Any] = {name: name for name in LAWS}
    laws["python_user_law"] = _PythonGravityPD()
    laws["compiled_user_law"] = NumbaLaw(_gravity_pd_kernel, [100.0], uses_model=True,
                                         name="compiled_user_law")  # fmt: skip
    n_ticks = int(round(duration / 0.001))
    out = {}
    for name, law in laws.items():
        obj = None if isinstance(law, str) else law
        run_closed_loop(robot, path, RunSpec(name, "dis1", 0, duration=0.05, law=obj))  # compile
        spec = RunSpec(name, "dis1", 0, duration=duration, law=obj)
        walls = [run_closed_loop(robot, path, spec).metrics["stepping_wall_s"]
                 for _ in range(repeats)]  # fmt: skip
        out[name] = 1e6 * min(walls) / n_ticks
    return out


def run_benchmarks(quick: bool = False, reproduce: bool = True) -> dict[str, Any]:
    """All measurements as the JSON document ``trimule bench`` prints."""
    robot = trimule_mj.load_robot()
    path = trimule_mj.s_path()
    duration = 2.0 if quick else path.duration
    repeats = 1 if quick else 3
    n_steps = int(round(duration / robot.model.opt.timestep))
    ref, ref_dot, ref_ddot = path.sample(np.arange(0.0, path.duration, 0.001))

    floor = floor_us_per_step(robot, ref[0], n_steps, repeats)
    spec = RunSpec("msmc", "dis1", 0, duration=duration, name="bench")
    run_closed_loop(robot, path, RunSpec("msmc", "dis1", 0, duration=0.05))  # compile/cache
    runs = []
    for _ in range(repeats):
        clear_reference_cache()  # every measured run samples its own reference
        result = run_closed_loop(robot, path, spec)
        runs.append(result.metrics)
    t_record = _recording_wall(robot, path, result, repeats)
    ticks = tick_costs(robot, path, duration, repeats)
    fastest = min(runs, key=lambda m: m["wall_time_s"])
    stepping = min(m["stepping_wall_s"] for m in runs)
    closed = 1e6 * stepping / n_steps

    fast = FastModel(robot.params, "exact")
    samples = ref[:: 1 if not quick else 10]
    rates = ref_dot[:: 1 if not quick else 10]
    fast.terms(samples[0], rates[0])
    t_fast = _best(lambda: [fast.terms(samples[k], rates[k]) for k in range(len(samples))],
                   repeats) / len(samples)  # fmt: skip
    n_ref = 30 if quick else 200
    s = robot.params.screw_ratio

    def reference() -> None:
        r_A = None
        for k in range(n_ref):
            r_A = kin.forward_module(samples[k, :3] / s, r_A)
            dyn.joint_space_terms_at(r_A, rates[k, :3], samples[k, 3], samples[k, 4])

    t_ref = _best(reference, repeats) / n_ref
    batch = slice(None, None, 1 if not quick else 10)
    t_batch = _best(lambda: analytic_torques(robot, ref[batch], ref_dot[batch], ref_ddot[batch]),
                    repeats)  # fmt: skip
    out: dict[str, Any] = {
        "quick": quick,
        "floor_us_per_step": floor,
        "closed_loop_us_per_step": closed,
        "step_cost_ratio": closed / floor,
        "closed_loop_wall_s": fastest["wall_time_s"],
        "closed_loop_setup_s": fastest["wall_time_s"] - fastest["stepping_wall_s"],
        "simulated_s": duration,
        "realtime_factor": duration / fastest["wall_time_s"],
        "model_eval_us": 1e6 * t_fast,
        "model_eval_reference_us": 1e6 * t_ref,
        "model_eval_speedup": t_ref / t_fast,
        "batched_samples_per_s": len(ref[batch]) / t_batch,
        "recording_wall_s": t_record,
        "recording_overhead": t_record / fastest["wall_time_s"],
        "reproduce_wall_s": _reproduce_wall(quick) if reproduce else None,
        "tick_us": ticks,
        "versions": {
            "trimule_mj": trimule_mj.__version__, "mujoco": mujoco.__version__,
            "numpy": np.__version__, "python": platform.python_version(),
        },
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpu_count": os.cpu_count()},
    }  # fmt: skip
    return out


def _recording_wall(robot: trimule_mj.Robot, path: trimule_mj.Trajectory, result: Any,
                    repeats: int) -> float:  # fmt: skip
    """Best wall time (s) of writing a run's Rerun recording (to a new file each time)."""
    from trimule_mj.record import write_run_recording

    tips = path.tool_tip(result.traces["t"][::40])
    with tempfile.TemporaryDirectory() as tmp:
        write_run_recording(f"{tmp}/warm.rrd", result.traces, result.metrics, robot.model, "warm",
                            reference_tip=tips)  # fmt: skip
        names = iter(range(10**6))
        return _best(lambda: write_run_recording(f"{tmp}/{next(names)}.rrd", result.traces,
                                                 result.metrics, robot.model, "bench",
                                                 reference_tip=tips), repeats)  # fmt: skip


def _reproduce_wall(quick: bool) -> float | None:
    """(e) wall time (s) of ``trimule reproduce`` in a fresh process (--quick in quick mode)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "trimule_mj.cli", "reproduce", "--out", f"{tmp}/r"]
        if quick:
            cmd.append("--quick")
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"trimule reproduce failed during the benchmark: {proc.stderr[-500:]}")
    return wall
