"""The cost of one MuJoCo step of the plant, by pipeline stage, for the ideal and the servo plant.

Each stage of ``mj_step`` is called alone, many times, on a state at the workspace centre (the
loops closed, at rest), and its best time per call over a few repeats is printed in
microseconds, less the cost of an empty binding call. The stages' sum is close to the whole
step's (``mj_step`` also integrates and runs the control callback, none installed here).
With ``--options`` it then tries cheaper settings of each plant: ``mujoco.rollout`` replays a
closed-loop run's own torques (MSMC under dis1, each tick's torque held over its physics steps)
on the plant as bundled and on each variant, interleaved, and prints each one's cost per step
and how far its joint trace strays from the bundled plant's (a variant is kept only if that is
under 1e-9 rad: a candidate when it is also over 3 % faster). docs/design.md ("Speed")
quotes one run.

    .venv/bin/python scripts/profile_step.py [--calls N] [--quick] [--options]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import mujoco
import numpy as np

from trimule_mj.experiments.bench.common import best_of
from trimule_mj.plant.drive import load_drive
from trimule_mj.plant.robot import Robot, home_joints, load_robot, plant_model


def best_us(call: Callable[[], object], n: int, repeats: int = 5) -> float:
    """Best wall time per call (us) of ``n`` calls of ``call``, over ``repeats`` tries."""

    def calls() -> None:
        for _ in range(n):
            call()

    return 1e6 * best_of(calls, repeats) / n


def stages(m: mujoco.MjModel, d: mujoco.MjData) -> dict[str, Callable[[], object]]:
    """The whole step and its stages (``mj_forward``'s, with the position stage's parts)."""
    return {
        "mj_step, whole": lambda: mujoco.mj_step(m, d),
        "position stage (mj_fwdPosition)": lambda: mujoco.mj_fwdPosition(m, d),
        "  kinematics (mj_kinematics)": lambda: mujoco.mj_kinematics(m, d),
        "  centres of mass (mj_comPos)": lambda: mujoco.mj_comPos(m, d),
        "  composite inertia (mj_crb)": lambda: mujoco.mj_crb(m, d),
        "  factor M (mj_factorM)": lambda: mujoco.mj_factorM(m, d),
        "  constraint rows (mj_makeConstraint)": lambda: mujoco.mj_makeConstraint(m, d),
        "velocity stage (mj_fwdVelocity)": lambda: mujoco.mj_fwdVelocity(m, d),
        "  bias forces (mj_rne)": lambda: mujoco.mj_rne(m, d, 0, d.qfrc_bias),
        "  passive forces (mj_passive)": lambda: mujoco.mj_passive(m, d),
        "actuation (mj_fwdActuation)": lambda: mujoco.mj_fwdActuation(m, d),
        "acceleration (mj_fwdAcceleration)": lambda: mujoco.mj_fwdAcceleration(m, d),
        "constraint solver (mj_fwdConstraint)": lambda: mujoco.mj_fwdConstraint(m, d),
    }


def profile(robot: Robot, model: mujoco.MjModel, label: str, n: int) -> None:
    """Print ``model``'s stage costs at the workspace centre, at rest."""
    d = mujoco.MjData(model)
    theta = home_joints(robot.params)
    d.qpos[:], d.qvel[:] = Robot(model, robot.params).plant_state(theta, np.zeros(5))
    mujoco.mj_forward(model, d)
    empty = best_us(mujoco.mj_resetCallbacks, n)
    print(
        f"{label}: nv {model.nv}, bodies {model.nbody}, constraint rows {d.nefc}, step "
        f"{model.opt.timestep:g} s; an empty binding call {empty:.3f} us (subtracted)"
    )
    whole = None
    for name, call in stages(model, d).items():
        us = best_us(call, n) - empty
        whole = us if whole is None else whole
        print(f"  {name:42s} {us:6.2f} us  {100 * us / whole:5.1f} %")


def _variants(xml: str) -> dict[str, Callable[[mujoco.MjModel], object] | str]:
    """Cheaper settings to try: a change of the compiled model's options, or other MJCF."""
    import re

    def opt(**changes: object) -> Callable[[mujoco.MjModel], object]:
        return lambda m: [setattr(m.opt, k, v) for k, v in changes.items()]

    def disable(flag: int) -> Callable[[mujoco.MjModel], object]:
        return lambda m: setattr(m.opt, "disableflags", m.opt.disableflags | flag)

    f = mujoco.mjtDisableBit
    return {
        "solver CG": opt(solver=mujoco.mjtSolver.mjSOL_CG),
        "solver PGS": opt(solver=mujoco.mjtSolver.mjSOL_PGS),
        "sparse Jacobian": opt(jacobian=mujoco.mjtJacobian.mjJAC_SPARSE),
        "iterations 1": opt(iterations=1),
        "tolerance 1e-6": opt(tolerance=1e-6),
        "no warm start": disable(f.mjDSBL_WARMSTART),
        "joint limits off": disable(f.mjDSBL_LIMIT),
        "springs, dampers off": disable(f.mjDSBL_SPRING | f.mjDSBL_DAMPER),
        "friction loss off": disable(f.mjDSBL_FRICTIONLOSS),
        "no ctrl clamping": disable(f.mjDSBL_CLAMPCTRL),
        "no constraint islands": disable(f.mjDSBL_ISLAND),
        "no visual geoms": re.sub(r"\s*<geom [^>]*/>", "", xml),
    }


def options(model: mujoco.MjModel, label: str, drive: object, seconds: float) -> None:
    """Print the cost per step and the trace's departure of each variant of ``model``."""
    import copy

    import mujoco.rollout

    from trimule_mj.api import simulate

    result = simulate("msmc", disturbance="dis1", duration=seconds, drive=drive)
    steps = round(1e-3 / model.opt.timestep)
    ctrl = np.repeat(result.traces["tau"], steps, axis=0)[None]
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS

    def start(m: mujoco.MjModel) -> tuple[mujoco.MjData, np.ndarray]:
        d = mujoco.MjData(m)
        d.qpos[:] = result.traces["qpos"][0]
        state = np.empty(mujoco.mj_stateSize(m, full))
        mujoco.mj_getState(m, d, state, full)
        return d, state

    models: dict[str, mujoco.MjModel] = {"as bundled": model}
    for name, change in _variants(_xml_of(model)).items():
        if isinstance(change, str):
            models[name] = mujoco.MjModel.from_xml_string(change)
        else:
            m = copy.copy(model)
            change(m)
            models[name] = m
    runs = {}
    for name, m in models.items():
        d, state = start(m)
        runs[name] = (m, d, state)
    times: dict[str, float] = {name: np.inf for name in runs}
    traces: dict[str, np.ndarray] = {}
    for _ in range(3):  # interleaved: every variant sees the same machine load
        for name, (m, d, state) in runs.items():
            t0 = time.perf_counter()
            out = mujoco.rollout.rollout(m, d, state[None], ctrl)[0][0]
            times[name] = min(times[name], time.perf_counter() - t0)
            traces[name] = out[:, 1 : 1 + m.nq]
    n = ctrl.shape[1]
    base = times["as bundled"]
    print(f"{label}: replaying {seconds:g} s of MSMC under dis1 ({n} steps)")
    for name in runs:
        dq = float(np.max(np.abs(traces[name] - traces["as bundled"])))
        candidate = dq <= 1e-9 and times[name] < 0.97 * base
        print(
            f"  {name:22s} {1e6 * times[name] / n:6.2f} us/step  {times[name] / base:5.2f}x  "
            f"max |dq| {dq:.1e}  {'a candidate' if candidate else ''}"
        )


def _xml_of(model: mujoco.MjModel) -> str:
    """The MJCF text ``model`` was compiled from, saved back by MuJoCo."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "model.xml")
        mujoco.mj_saveLastXML(path, model)
        with open(path) as f:
            return f.read()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000, help="calls per timing (default 20000)")
    parser.add_argument("--quick", action="store_true", help="200 calls: a smoke run")
    parser.add_argument("--options", action="store_true", help="then try cheaper settings")
    args = parser.parse_args()
    n = 200 if args.quick else args.calls
    robot = load_robot()
    profile(robot, robot.model, "ideal plant (models/scene.xml)", n)
    drive = load_drive("servo")
    servo = plant_model(robot.params, "nominal", drive=drive)
    profile(robot, servo, "servo plant (drives/servo.toml)", n)
    if args.options:
        seconds = 0.05 if args.quick else 2.0
        options(robot.model, "ideal plant", None, seconds)
        options(servo, "servo plant", drive, seconds)


if __name__ == "__main__":
    main()
