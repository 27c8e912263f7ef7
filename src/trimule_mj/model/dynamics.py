"""The analytic rigid-body model of the parallel module by virtual work (eqs. 16-40).

This module is the readable reference of the model: numpy, one body at a time, following the
paper. It never reads MuJoCo state; it knows the robot only through the parameters.

Bodies: per active limb the oscillating link S'_i (turning about B_i with omega_i) and the
stretchable link S_i; the passive link; the platform; and the A/C wrist lumped on the platform
(assumption 4): the C-axis and A-axis bodies are carried rigidly at the current wrist angles.
With J_vk, J_wk mapping v_A to the centre-of-mass velocity and angular velocity of body k,
the virtual work of eq. (36) gives the limb forces

.. math:: f = J^{-T}\\sum_k \\left[J_{vk}^T m_k(\\dot v_k - g)
          + J_{\\omega k}^T(I_k\\dot\\omega_k + \\omega_k\\times I_k\\omega_k)\\right]
          + M_m\\ddot q ,

which, with theta = (2 pi / p) q and tau = (p / 2 pi) f (eq. 39), is eq. (40):
tau = M_J theta_ddot + C_J theta_dot + G_J with (s = 2 pi / p)

.. math:: M_J = s^{-2}(J^{-T} M_A J^{-1} + M_m),\\quad
          C_J = s^{-2} J^{-T}(B - M_A J^{-1}\\dot J) J^{-1},\\quad
          G_J = -s^{-1} J^{-T}\\sum_k J_{vk}^T m_k g,

M_A = sum_k (J_vk^T m_k J_vk + J_wk^T I_k J_wk), B = sum_k (J_vk^T m_k J_vk_dot +
J_wk^T I_k J_wk_dot + J_wk^T [omega_k x] I_k J_wk). The "paper" variant uses the printed
Jacobians (no Hooke-joint spin) and drops the gyroscopic term omega x I omega as eqs. (24),
(26), (31), (34) do; "exact" keeps both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from trimule_mj.model import kinematics as kin
from trimule_mj.model.rotations import hooke_rotation, skew
from trimule_mj.model.wrist import wrist_frames
from trimule_mj.parameters import TRIMULE, TriMuleParameters


@dataclass(frozen=True)
class BodyTerm:
    """One rigid body's share: mass (kg), world inertia about its centre (kg m^2), Jacobians."""

    name: str
    mass: float
    inertia: np.ndarray
    J_v: np.ndarray
    J_v_dot: np.ndarray
    J_w: np.ndarray
    J_w_dot: np.ndarray


def _world_inertia(R: np.ndarray, diag: tuple[float, float, float]) -> np.ndarray:
    return R @ np.diag(diag) @ R.T


def body_terms(
    mk: kin.ModuleKinematics,
    theta_c: float,
    theta_a: float,
    params: TriMuleParameters = TRIMULE,
) -> list[BodyTerm]:
    """Every moving body's mass, world inertia and Jacobians at the kinematic state ``mk``.

    Args:
        mk: module kinematics (its variant decides the Jacobians).
        theta_c, theta_a: wrist angles (rad), frozen: the wrist is lumped on the platform.
        params: robot parameters.
    """
    p = params
    out: list[BodyTerm] = []
    for i in range(3):
        R_i = hooke_rotation(mk.w[i])
        out.append(
            BodyTerm(
                f"osc{i + 1}",
                p.osc.mass,
                _world_inertia(R_i, p.osc.inertia),
                mk.J_vosc[i],
                mk.J_vosc_dot[i],
                mk.J_wi[i],
                mk.J_wi_dot[i],
            )
        )
        out.append(
            BodyTerm(
                f"rod{i + 1}",
                p.rod.mass,
                _world_inertia(R_i, p.rod.inertia),
                mk.J_vi[i],
                mk.J_vi_dot[i],
                mk.J_wi[i],
                mk.J_wi_dot[i],
            )
        )
    out.append(
        BodyTerm(
            "passive",
            p.passive.mass,
            _world_inertia(mk.R, p.passive.inertia),
            mk.J_v4,
            mk.J_v4_dot,
            mk.J_w4,
            mk.J_w4_dot,
        )
    )
    pose = kin.PlatformPose(mk.r_A, mk.R, mk.q4, mk.alpha, mk.beta, mk.w4)
    frames = wrist_frames(pose, theta_c, theta_a, p)
    P_off = frames.P - mk.r_A
    platform_bodies = (
        ("platform", p.platform, np.zeros(3), mk.R),
        ("c_axis", p.c_axis, P_off - p.c_axis_com * mk.w4, frames.R_C),
        ("a_axis", p.a_axis, P_off + p.a_axis_com * frames.tool_axis, frames.R_Abody),
    )
    for name, part, offset, R_b in platform_bodies:
        J_c, J_c_dot = mk.platform_point_jacobian(offset)
        out.append(
            BodyTerm(
                name,
                part.mass,
                _world_inertia(R_b, part.inertia),
                J_c,
                J_c_dot,
                mk.J_w4,
                mk.J_w4_dot,
            )
        )
    return out


@dataclass(frozen=True)
class JointSpaceTerms:
    """Eq. (40) in motor-angle coordinates: tau = M_J theta_ddot + C_J theta_dot + G_J.

    Attributes:
        M_J: (3, 3) inertia matrix (kg m^2, N m per rad/s^2).
        C_J: (3, 3) Coriolis and centrifugal matrix (N m s/rad).
        G_J: (3,) gravity torques (N m).
    """

    M_J: np.ndarray
    C_J: np.ndarray
    G_J: np.ndarray

    def torque(self, theta_dot: npt.ArrayLike, theta_ddot: npt.ArrayLike) -> np.ndarray:
        """Motor torques (N m) for motor rates (rad/s) and accelerations (rad/s^2)."""
        return self.M_J @ np.asarray(theta_ddot) + self.C_J @ np.asarray(theta_dot) + self.G_J


def joint_space_terms_at(
    r_A: npt.ArrayLike,
    theta_dot: npt.ArrayLike,
    theta_c: float,
    theta_a: float,
    variant: str = "exact",
    params: TriMuleParameters = TRIMULE,
) -> JointSpaceTerms:
    """M_J, C_J, G_J (eq. 40) at platform position r_A (m), motor rates theta_dot (rad/s).

    The platform velocity is v_A = J^{-1} theta_dot / s with the variant's own J (eq. 8).

    Args:
        r_A: platform position (m), from forward kinematics of the motor angles.
        theta_dot: (3,) motor rates (rad/s).
        theta_c, theta_a: wrist angles (rad), frozen (assumption 4).
        variant: "exact" or "paper" (see the module docstring).
        params: robot parameters.
    """
    J0 = kin.module_kinematics(r_A, None, variant, params).J
    v_A = np.linalg.solve(J0, np.asarray(theta_dot, dtype=float) / params.screw_ratio)
    mk = kin.module_kinematics(r_A, v_A, variant, params)
    g = np.array([0.0, -params.gravity, 0.0])
    M_A = np.zeros((3, 3))
    B = np.zeros((3, 3))
    g_A = np.zeros(3)
    for body in body_terms(mk, theta_c, theta_a, params):
        I_Jw = body.inertia @ body.J_w
        M_A += body.mass * body.J_v.T @ body.J_v + body.J_w.T @ I_Jw
        B += body.mass * body.J_v.T @ body.J_v_dot + body.J_w.T @ body.inertia @ body.J_w_dot
        if variant == "exact":
            omega = body.J_w @ mk.v_A
            B += body.J_w.T @ skew(omega) @ I_Jw
        g_A -= body.mass * body.J_v.T @ g
    s = params.screw_ratio
    J_inv = np.linalg.inv(mk.J)
    M_m = params.reflected_rotor_mass * np.eye(3)
    M_J = (J_inv.T @ M_A @ J_inv + M_m) / s**2
    C_J = J_inv.T @ (B - M_A @ J_inv @ mk.J_dot) @ J_inv / s**2
    G_J = J_inv.T @ g_A / s
    return JointSpaceTerms(M_J, C_J, G_J)
