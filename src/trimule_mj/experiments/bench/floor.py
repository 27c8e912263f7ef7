"""(a) The floor: MuJoCo's own ``mujoco.rollout`` stepping the plant, without a law."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np

import trimule_mj
from trimule_mj.experiments.bench.common import best_of
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.closed_loop import RunSpec, prepare_run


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
        * best_of(lambda: mujoco.rollout.rollout(model, data, state0[None], ctrl), repeats)
        / n_steps
    )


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
