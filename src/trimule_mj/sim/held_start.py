"""A servo-on held start (``[start] held`` in a drive file; docs/design.md, "The held start"):
the drives' state at the holding torque, and the law side's, from what the controller knows.
Units: N m, rad."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from trimule_mj.control.pid import WristPID
from trimule_mj.model import kinematics as kin
from trimule_mj.model.compiled import FastModel
from trimule_mj.model.wrist import wrist_holding_torque


def apply_holding(model: mujoco.MjModel, data: mujoco.MjData, torque: np.ndarray) -> None:
    """A held start's drives (``torque``, N m, the five drive actuators in order): the command
    and the current loop's filter state at the holding torque."""
    for k in range(5):
        data.ctrl[k] = torque[k]
        if model.actuator_actadr[k] >= 0:  # the current loop's lag (filterexact)
            data.act[model.actuator_actadr[k]] = torque[k]


def hold_law(fast: FastModel, law: Any, wrist: WristPID, theta0: np.ndarray, p: Any) -> None:
    """A held start's law side, from what the controller can know: the analytic model at the
    encoders' start angles ``theta0`` (rad). The law holds G_J (:meth:`Law.hold`; a law without
    ``hold`` starts as it is), the wrist PID the model's wrist gravity term
    (:func:`~trimule_mj.model.wrist.wrist_holding_torque`)."""
    G_J = fast.terms(theta0, np.zeros(5))[2].copy()
    hold = getattr(law, "hold", None)
    if callable(hold):
        hold(G_J)
    pose = kin.platform_pose(fast.r_A)
    wrist.hold(wrist_holding_torque(pose, float(theta0[3]), float(theta0[4]), p))
