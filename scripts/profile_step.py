"""The cost of one MuJoCo step of the plant, by pipeline stage, for the ideal and the servo plant.

Each stage of ``mj_step`` is called alone, many times, on a state at the workspace centre (the
loops closed, at rest), and its best time per call over a few repeats is printed in
microseconds, less the cost of an empty binding call. The stages' sum is close to the whole
step's (``mj_step`` also integrates and runs the control callback, none installed here).
docs/design.md ("Speed") quotes one run.

    .venv/bin/python scripts/profile_step.py [--calls N] [--quick]
"""

from __future__ import annotations

import argparse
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000, help="calls per timing (default 20000)")
    parser.add_argument("--quick", action="store_true", help="200 calls: a smoke run")
    args = parser.parse_args()
    n = 200 if args.quick else args.calls
    robot = load_robot()
    profile(robot, robot.model, "ideal plant (models/scene.xml)", n)
    servo = plant_model(robot.params, "nominal", drive=load_drive("servo"))
    profile(robot, servo, "servo plant (drives/servo.toml)", n)


if __name__ == "__main__":
    main()
