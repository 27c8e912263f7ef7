"""How the bundled gains are designed: one closed-loop bandwidth for every law.

The baselines follow the same rule: computed-torque control gets K_d = C + k, K_p = C k (the
same poles, no switching term); boundary-layer and super-twisting SMC keep C = k and have
their switching parameters chosen by the same grid search with a gain margin.

Fairness rule (docs/tuning.md): every controller's linear part gets the same closed-loop poles.
The sliding-mode laws cancel the model and leave e_ddot = -(C + k) e_dot - C k e, poles at -C
and -k, so C = k = BANDWIDTH. The PID knows no model; it is tuned like a drive engineer would,
by pole placement on the inertia identified at the workspace centre (a rigid axis of inertia
I under PID has I s^3 + k_d s^2 + k_p s + k_i), with a triple pole at -BANDWIDTH:
k_d = 3 I w, k_p = 3 I w^2, k_i = I w^3. The wrist's PID is designed the same way.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from trimule_mj.control.base import BuiltinLaw, DesignInputs
from trimule_mj.control.pid import WRIST_GAINS
from trimule_mj.control.registry import law_classes
from trimule_mj.layout import Layout
from trimule_mj.model import dynamics as dyn
from trimule_mj.plant.robot import Robot

BANDWIDTH = 100.0
"""Closed-loop pole (rad/s) of every law on the ideal drive: time constant 10 ms, ten control
periods."""

SERVO_BANDWIDTH = 35.0
"""Closed-loop pole (rad/s) of every law on the servo drive (docs/tuning.md section 4): the
largest on a grid stepping by sqrt(2) down from BANDWIDTH at which the PID keeps a 2x gain
margin on the bundled servo drive (scripts/tune_switching.py --bandwidth)."""

SERVO_LAW_BANDWIDTH: dict[str, float] = {}
"""The bandwidth (rad/s) of a law's linear part in the servo gain set where the acceptance
search (scripts/tune_servo.py, docs/tuning.md section 5) lowered it below
:data:`SERVO_BANDWIDTH`; a law not listed keeps SERVO_BANDWIDTH. The wrist's PID keeps
SERVO_BANDWIDTH under every law."""

SERVO_UNABLE: tuple[str, ...] = ()
"""The laws the acceptance search found unable to meet the acceptance limits at any gains of
their form on the bundled servo drive (docs/tuning.md section 5); their servo gains are the
point nearest the limits."""

GAIN_SETS: dict[str, float] = {"ideal": BANDWIDTH, "servo": SERVO_BANDWIDTH}
"""The bundled gain sets, named after the drive each was designed for, and their bandwidth
(rad/s): ``controllers/<law>.toml`` (ideal) and ``controllers/servo/<law>.toml``."""


def identified_inertias(robot: Robot) -> np.ndarray:
    """(5,) inertia each drive sees at the workspace centre (kg m^2, motor-angle coordinates).

    Motors: the diagonal of M_J of the analytic model (rotor included); wrist: the diagonal of
    the plant's mass matrix at the home keyframe (armature included), as a bench test on the
    wrist axes would measure it.
    """
    p = robot.params
    M_J = dyn.joint_space_terms_at(p.workspace_centre, np.zeros(3), *p.home_wrist, "exact", p).M_J
    d = mujoco.MjData(robot.model)
    mujoco.mj_resetDataKeyframe(robot.model, d, robot.model.key("home").id)
    mujoco.mj_forward(robot.model, d)
    M = np.zeros((robot.model.nv, robot.model.nv))
    mujoco.mj_fullM(robot.model, d, M)
    return np.r_[np.diag(M_J), np.diag(M)[robot.actuated_dof[3:]]]


def pole_placement_pid(inertia: np.ndarray, omega: float = BANDWIDTH) -> dict[str, np.ndarray]:
    """PID gains with a triple closed-loop pole at -omega for axes of the given inertia.

    Returns kp (N m/rad), ki (N m/(rad s)), kd (N m s/rad).
    """
    inertia = np.asarray(inertia, dtype=float)
    return {"kp": 3 * inertia * omega**2, "ki": inertia * omega**3, "kd": 3 * inertia * omega}


def _row(x: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(v)) for v in x) + "]"


def _gain_lines(layout: Layout, values: dict[str, Any]) -> list[str]:
    """``key = value   # meaning (unit)`` for each gain of ``layout``, in its order."""
    return [f"{s.name} = {_value(values[s.name])}   # {s.doc} ({s.unit})" for s in layout]


def wrist_gains(robot: Robot, bandwidth: float) -> dict[str, Any]:
    """The wrist PID's gains at ``bandwidth`` (rad/s), as the gain files' [wrist] table."""
    g = pole_placement_pid(identified_inertias(robot)[3:], bandwidth)
    return {**g, "integral_limit_Nm": robot.params.wrist_torque_limit}


def wrist_table(robot: Robot, gain_set: str = "ideal") -> str:
    """The [wrist] table every bundled gain file of ``gain_set`` carries."""
    values = wrist_gains(robot, GAIN_SETS[gain_set])
    lines = ["[wrist]               # theta_C, theta_A: PID under every controller"]
    return "\n".join(lines + _gain_lines(WRIST_GAINS, values)) + "\n"


def law_bandwidth(law: str, gain_set: str = "ideal") -> float:
    """The bandwidth (rad/s) of ``law``'s linear part in ``gain_set``: the set's own
    (:data:`GAIN_SETS`), or in the servo set the acceptance search's
    (:data:`SERVO_LAW_BANDWIDTH`)."""
    if gain_set == "servo":
        return SERVO_LAW_BANDWIDTH.get(law, SERVO_BANDWIDTH)
    return GAIN_SETS[gain_set]


def design_inputs(
    robot: Robot, gain_set: str = "ideal", bandwidth: float | None = None, law: str = ""
) -> DesignInputs:
    """The inputs every law's gains in ``gain_set`` (:data:`GAIN_SETS`) are designed from, for
    ``robot`` (its identified inertias and torque limit); ``bandwidth`` (rad/s) replaces the
    set's own (the searches of scripts/tune_switching.py and scripts/tune_servo.py); ``law``
    given, the set's bandwidth is that law's (:func:`law_bandwidth`)."""
    from trimule_mj.plant.drive import load_drive

    w = (
        (GAIN_SETS[gain_set] if not law else law_bandwidth(law, gain_set))
        if bandwidth is None
        else bandwidth
    )
    three = np.full(3, w)
    inertia = identified_inertias(robot)[:3]
    pid = pole_placement_pid(inertia, w)
    surface = {"C": three, "k": three.copy()}
    p = robot.params
    drive = load_drive(gain_set)
    M_J = dyn.joint_space_terms_at(p.workspace_centre, np.zeros(3), *p.home_wrist, "exact", p).M_J
    return DesignInputs(
        w,
        pid,
        surface,
        p.motor_torque_limit,
        gain_set,
        inertia,
        M_J,
        p.rotor_inertia,
        p.screw_ratio,
        drive,
    )


def _value(x: Any) -> str:
    return _row(np.ravel(x)) if np.ndim(x) else repr(float(x))


def gain_file_text(law: type[BuiltinLaw], robot: Robot, d: DesignInputs | None = None) -> str:
    """The text of ``controllers/[servo/]<law>.toml``: the law's designed gains, each line with
    the unit and meaning its declaration gives, and the shared [wrist] table."""
    d = design_inputs(robot) if d is None else d
    values = law.design(d)
    drive = (
        []
        if d.gain_set == "ideal"
        else [f"# Designed for the {d.gain_set} drive (drives/{d.gain_set}.toml)."]
    )
    lines = [
        f"# {law.summary}",
        *drive,
        "# Motor-angle coordinates, e = theta - theta_r (rad). Generated by",
        "# trimule_mj.control.design (python -m trimule_mj.control.design); see",
        "# docs/tuning.md for how every number was chosen.",
        "version = 1",
        f'controller = "{law.name}"',
        "",
        "[active]              # the three ball-screw motors",
    ]
    body = "\n".join(lines + _gain_lines(law.gains, values))
    return body + "\n\n" + wrist_table(robot, d.gain_set)


def gain_files(robot: Robot, gain_set: str = "ideal") -> dict[str, str]:
    """The text of each built-in law's (names.LAWS) file in ``gain_set``, each at its own
    bandwidth (:func:`law_bandwidth`)."""
    return {
        law.name: gain_file_text(law, robot, design_inputs(robot, gain_set, law=law.name))
        for law in law_classes()
    }


if __name__ == "__main__":
    from trimule_mj.control.registry import gain_set_dir
    from trimule_mj.plant.robot import load_robot

    for gain_set in GAIN_SETS:
        for name, text in gain_files(load_robot(), gain_set).items():
            path = gain_set_dir(gain_set) / f"{name}.toml"
            path.parent.mkdir(exist_ok=True)
            path.write_text(text)
            print(path)
