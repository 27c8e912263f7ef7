"""Disturbance cases, applied to the plant only and seeded.

- ``dis0``: none.
- ``dis1``: white-noise torque on each active motor, N(0, 0.02): mean 0, variance 0.02 N^2 m^2
  (standard deviation 0.1414 N m), drawn at the control rate and held between ticks.
- ``dis2`` (the paper's "dis 3"): dis1 plus viscous damping the model does not know,
  0.01 N m s/rad on each motor and 0.5 N m s/rad on each wrist hinge.
- ``cut``: dis1 plus a milling force at the tool tip (:class:`MillingParameters`, docs/studies.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.names import check_disturbance
from trimule_mj.plant.robot import Robot

NOISE_VARIANCE = 0.02
"""Variance of the motor disturbance torque (N^2 m^2)."""
MOTOR_DAMPING = 0.01
"""Unmodelled viscous damping on each active motor in dis2 (N m s/rad)."""
WRIST_DAMPING = 0.5
"""Unmodelled viscous damping on each wrist hinge in dis2 (N m s/rad)."""


@dataclass(frozen=True)
class MillingParameters:
    """Slot milling of aluminium with a two-flute end mill: the linear edge-force model.

    Per engaged tooth j at immersion angle phi_j, chip thickness h = f_z sin(phi_j) with the
    feed per tooth f_z = v / (flutes * spindle_rpm / 60) from the tool-tip speed v along the
    path, and forces F_t = a (K_tc h + K_te), F_r = a (K_rc h + K_re), F_a = a (K_ac h + K_ae)
    (Altintas, Manufacturing Automation, 2nd ed., 2012, ch. 2; the coefficients are his
    Al7075-T6 values). In the feed (X, along the path), normal (Y = t x X) and axial frame:
    F_X = sum(-F_t cos phi - F_r sin phi), F_Y = sum(F_t sin phi - F_r cos phi), and the
    axial force pushes the tool back along -t. Tooth-passing frequency flutes * rpm / 60.

    Attributes:
        spindle_rpm: spindle speed (rev/min). flutes: number of teeth.
        axial_depth_mm: a (mm). K_tc, K_rc, K_ac: cutting coefficients (N/mm^2).
        K_te, K_re, K_ae: edge coefficients (N/mm). start_deg, exit_deg: immersion (slot).
    """

    spindle_rpm: float = 6000.0
    flutes: int = 2
    axial_depth_mm: float = 0.5
    K_tc: float = 796.0
    K_rc: float = 168.0
    K_ac: float = 222.0
    K_te: float = 27.7
    K_re: float = 30.8
    K_ae: float = 1.8
    start_deg: float = 0.0
    exit_deg: float = 180.0

    @property
    def tooth_passing_hz(self) -> float:
        """flutes * spindle_rpm / 60 (Hz)."""
        return self.flutes * self.spindle_rpm / 60.0


MILLING = MillingParameters()


def milling_force(
    t: np.ndarray, tip_vel: np.ndarray, tool_axis: np.ndarray, mp: MillingParameters = MILLING
) -> np.ndarray:
    """(N, 3) force (N) of the workpiece on the tool tip in B4-xyz at times t (s).

    Args:
        t: (N,) times. tip_vel: (N, 3) tool-tip velocity (m/s). tool_axis: (3,) or (N, 3)
            unit t (a part program turns it).
    """
    speed = np.linalg.norm(tip_vel, axis=1)
    moving = speed > 1e-9
    feed_dir = np.zeros_like(tip_vel)
    feed_dir[moving] = tip_vel[moving] / speed[moving, None]
    if moving.any():  # at rest the feed direction is the nearest one in time
        idx = np.flatnonzero(moving)
        nearest = idx[np.clip(np.searchsorted(idx, np.arange(len(t))), 0, len(idx) - 1)]
        feed_dir[~moving] = feed_dir[nearest[~moving]]
    normal_dir = np.cross(tool_axis, feed_dir)
    a = mp.axial_depth_mm
    f_z = 1e3 * speed / (mp.flutes * mp.spindle_rpm / 60.0)  # mm per tooth
    omega = 2.0 * math.pi * mp.spindle_rpm / 60.0
    fx = np.zeros(len(t))
    fy = np.zeros(len(t))
    fa = np.zeros(len(t))
    lo, hi = math.radians(mp.start_deg), math.radians(mp.exit_deg)
    for j in range(mp.flutes):
        phi = np.mod(omega * t + 2.0 * math.pi * j / mp.flutes, 2.0 * math.pi)
        engaged = ((phi >= lo) & (phi <= hi) & moving).astype(float)
        h = f_z * np.sin(phi)
        ft = engaged * a * (mp.K_tc * h + mp.K_te)
        fr = engaged * a * (mp.K_rc * h + mp.K_re)
        fx += -ft * np.cos(phi) - fr * np.sin(phi)
        fy += ft * np.sin(phi) - fr * np.cos(phi)
        fa += engaged * a * (mp.K_ac * h + mp.K_ae)
    return fx[:, None] * feed_dir + fy[:, None] * normal_dir - fa[:, None] * tool_axis


@dataclass(frozen=True)
class Disturbance:
    """One disturbance case with its sequences, one row per control tick.

    Attributes:
        name: a name of DISTURBANCES.
        motor_torque: (n_ticks, 3) torque on the three active motors (N m).
        tool_force: (n_ticks, 3) force on the tool tip in B4-xyz (N).
        damping: whether the plant gets the unmodelled damping.
    """

    name: str
    motor_torque: np.ndarray
    tool_force: np.ndarray
    damping: bool

    def apply_to_model(self, model: mujoco.MjModel, robot: Robot) -> None:
        """Add this case's damping to a plant model (a copy: the robot's model stays clean).

        The damping acts where the encoders read: a motor's damping c (N m s/rad) is c s^2
        (N s/m) on its slide under the ideal drive (s = 2 pi / p), c on a servo plant's rotor.
        """
        if not self.damping:
            return
        scale = robot.encoder_scale
        model.dof_damping[robot.encoder_dof[:3]] += MOTOR_DAMPING * scale[:3] ** 2
        model.dof_damping[robot.encoder_dof[3:]] += WRIST_DAMPING * scale[3:] ** 2


def make_disturbance(
    name: str,
    t: np.ndarray,
    seed: int,
    tip_vel: np.ndarray | None = None,
    tool_axis: np.ndarray | None = None,
    hold_ticks: int = 0,
) -> Disturbance:
    """The disturbance ``name`` at tick times t (s) of the motion, its noise drawn from ``seed``.

    ``tip_vel`` (N, 3) and ``tool_axis`` (3,) or (N, 3) of the reference are needed for ``cut``.
    ``hold_ticks`` rows of a settled start come first: the noise goes on through the hold
    (drawn after the motion's, so the motion sees the same noise with or without a hold),
    and the tool, at rest, cuts nothing.
    """
    check_disturbance(name)
    n = len(t)
    torque = np.zeros((n, 3))
    force = np.zeros((n, 3))
    hold = np.zeros((hold_ticks, 3))
    if name != "dis0":
        rng = np.random.default_rng(seed)
        torque = rng.normal(0.0, np.sqrt(NOISE_VARIANCE), size=(n, 3))
        hold = rng.normal(0.0, np.sqrt(NOISE_VARIANCE), size=(hold_ticks, 3))
    if name == "cut":
        if tip_vel is None or tool_axis is None:
            raise InputError("the cut disturbance needs the reference tool-tip velocity and axis")
        force = milling_force(t, tip_vel, tool_axis)
    if hold_ticks:
        torque = np.vstack([hold, torque])
        force = np.vstack([np.zeros((hold_ticks, 3)), force])
    return Disturbance(name, torque, force, damping=name == "dis2")
