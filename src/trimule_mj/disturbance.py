"""Disturbance cases of the paper (Figs. 7, 9), applied to the plant only, seeded.

- ``dis0``: none.
- ``dis1``: white-noise torque on each active motor, N(0, 0.02): mean 0, variance 0.02 N^2 m^2
  (standard deviation 0.1414 N m), drawn at the control rate and held between ticks.
- ``dis2`` (the paper's "dis 3"): dis1 plus viscous damping the model does not know,
  0.01 N m s/rad on each motor and 0.5 N m s/rad on each wrist hinge.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.robot import Robot

DISTURBANCES = ("dis0", "dis1", "dis2")
NOISE_VARIANCE = 0.02
"""Variance of the motor disturbance torque (N^2 m^2)."""
MOTOR_DAMPING = 0.01
"""Unmodelled viscous damping on each active motor in dis2 (N m s/rad)."""
WRIST_DAMPING = 0.5
"""Unmodelled viscous damping on each wrist hinge in dis2 (N m s/rad)."""


@dataclass(frozen=True)
class Disturbance:
    """One disturbance case with its torque sequence.

    Attributes:
        name: dis0, dis1 or dis2.
        motor_torque: (n_ticks, 3) torque on the three active motors at each control tick (N m).
        damping: whether the plant gets the unmodelled damping.
    """

    name: str
    motor_torque: np.ndarray
    damping: bool

    def apply_to_model(self, model: mujoco.MjModel, robot: Robot) -> None:
        """Add this case's damping to a plant model (a copy: the robot's model stays clean).

        A motor's damping c (N m s/rad) is c s^2 (N s/m) on its slide, s = 2 pi / p.
        """
        if not self.damping:
            return
        s = robot.params.screw_ratio
        model.dof_damping[robot.actuated_dof[:3]] += MOTOR_DAMPING * s**2
        model.dof_damping[robot.actuated_dof[3:]] += WRIST_DAMPING


def make_disturbance(name: str, n_ticks: int, seed: int) -> Disturbance:
    """The disturbance ``name`` over ``n_ticks`` control ticks, its noise drawn from ``seed``.

    Raises:
        InputError: unknown case name.
    """
    if name not in DISTURBANCES:
        raise InputError(f"unknown disturbance {name!r}; expected one of {list(DISTURBANCES)}")
    torque = np.zeros((n_ticks, 3))
    if name in ("dis1", "dis2"):
        rng = np.random.default_rng(seed)
        torque = rng.normal(0.0, np.sqrt(NOISE_VARIANCE), size=(n_ticks, 3))
    return Disturbance(name, torque, damping=name == "dis2")
