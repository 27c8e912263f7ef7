"""The A/C wrist: its angles for a tool axis and the frames of its bodies on the platform.

The wrist adds theta_C (hinge about z_A through P) and theta_A (hinge about the C body's x
axis through P); the tool axis is t = R Rz(theta_C) Rx(theta_A) e_z and the tool tip
C = P + (l5 + l6) t with P = r_A + l4 w4. Every function broadcasts over leading batch axes.
Units: m, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from trimule_mj.model.kinematics import PlatformPose
from trimule_mj.model.rotations import rot_x, rot_z
from trimule_mj.parameters import TRIMULE, TriMuleParameters


def wrist_angles(local_axis: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(theta_C, theta_A) (rad) with Rz(theta_C) Rx(theta_A) e_z = y, the platform-frame axis."""
    y = np.asarray(local_axis, dtype=float)
    theta_a = np.arccos(np.clip(y[..., 2], -1.0, 1.0))
    theta_c = np.arctan2(y[..., 0], -y[..., 1])
    return theta_c, theta_a


@dataclass(frozen=True)
class WristFrames:
    """Frames of the wrist bodies for wrist angles (theta_C, theta_A) on a platform pose.

    Attributes:
        P: intersection of the A and C axes (m). R_C, R_Abody: orientations of the C-axis and
        A-axis bodies. tool_axis: t. tool_tip: C (m).
    """

    P: np.ndarray
    R_C: np.ndarray
    R_Abody: np.ndarray
    tool_axis: np.ndarray
    tool_tip: np.ndarray


def wrist_frames(
    pose: PlatformPose,
    theta_c: npt.ArrayLike,
    theta_a: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
) -> WristFrames:
    """The wrist's frames and the tool tip for platform poses and wrist angles (rad)."""
    P = pose.r_A + params.l4 * pose.R[..., :, 2]
    R_C = pose.R @ rot_z(theta_c)
    R_Ab = R_C @ rot_x(theta_a)
    t = R_Ab[..., :, 2]
    return WristFrames(P, R_C, R_Ab, t, P + params.tool_length * t)


def wrist_holding_torque(
    pose: PlatformPose, theta_c: float, theta_a: float, params: TriMuleParameters = TRIMULE
) -> np.ndarray:
    """(2,) the torques (N m) that hold the wrist's hinges (theta_C, theta_A) still against
    gravity on a platform pose at rest: the analytic model's wrist gravity term.

    Both axes pass through P. The A-axis body's centre of mass lies ``a_axis_com`` along the
    tool axis from P, the C-axis body's ``c_axis_com`` behind P along z_A; the A hinge holds
    the A body's weight about the C body's x axis, the C hinge both bodies' about z_A:
    tau = -u . sum_b (r_b x m_b g).
    """
    w = wrist_frames(pose, theta_c, theta_a, params)
    g = np.array([0.0, -params.gravity, 0.0])
    r_a = w.R_Abody @ np.array([0.0, 0.0, params.a_axis_com])
    r_c = w.R_C @ np.array([0.0, 0.0, -params.c_axis_com])
    moment_a = np.cross(r_a, params.a_axis.mass * g)
    moment_c = np.cross(r_c, params.c_axis.mass * g)
    return -np.array([w.R_C[:, 2] @ (moment_a + moment_c), w.R_C[:, 0] @ moment_a])
