"""(a) The floor: MuJoCo's own ``mujoco.rollout`` stepping the plant, without a law."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np

import trimule_mj
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.closed_loop import RunSpec, prepare_run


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
