"""Kinematics of the TriMule: inverse/forward position, velocity and acceleration (eqs. 1-22).

The parallel module (3-UPS + 1-UP) has three degrees of freedom, the platform position r_A;
the passive limb fixes the platform orientation R = Rx(alpha) Ry(beta) with w4 = R e_z and
r_A = q4 w4 (eq. 2). The A/C wrist adds theta_C (hinge about z_A through P) and theta_A
(hinge about the C body's x axis through P); the tool axis is t = R Rz(theta_C) Rx(theta_A) e_z
and the tool tip C = P + (l5 + l6) t with P = r_A + l4 w4.

Hooke-joint spin. Every Hooke joint here has its first axis x fixed in the base and its second
axis the rotated y, so a link with direction w = Rx(a) Ry(b) e_z turns with

.. math:: \\omega = w \\times \\dot w + \\dot a \\sin b \\, w = K(w) (w \\times \\dot w),
          \\quad K(w) = E + \\frac{w_x}{1 - w_x^2} w e_x^T .

The paper's eqs. (6) and (10) take omega perpendicular to w (K = E). ``variant="exact"``
(default) keeps K; ``variant="paper"`` uses K = E, as printed.

Joint order everywhere: theta_1, theta_2, theta_3 (motor angles, rad, theta_i = 2 pi q_i / p),
theta_C, theta_A (rad). Units: m, rad, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from trimule_mj.errors import ConvergenceError, SingularityError, WorkspaceError
from trimule_mj.names import check_variant
from trimule_mj.parameters import TRIMULE, TriMuleParameters

"""Names of the velocity relations: "exact" keeps the Hooke-joint spin, "paper" is eq. (6)."""

JACOBIAN_CONDITION_LIMIT = 1.0e3
"""Largest accepted condition number of J (eq. 8). At the workspace centre cond(J) is 3.95."""

WRIST_SINGULARITY_SIN = 1.0e-2
"""Smallest accepted sin(theta_A): at theta_A = 0 the C axis and the tool axis coincide."""

FK_TOLERANCE = 1.0e-12
"""Forward kinematics stops when the limb-length residual is below this (m)."""

E3 = np.eye(3)
EX = np.array([1.0, 0.0, 0.0])


def skew(v: npt.ArrayLike) -> np.ndarray:
    """The cross-product matrix [v x], so that skew(v) @ u = v x u."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix about x by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation matrix about y by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation matrix about z by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hooke_angles(w: np.ndarray) -> tuple[float, float]:
    """Hooke-joint angles (a, b) (rad) with Rx(a) Ry(b) e_z = w for a unit vector w."""
    return math.atan2(-w[1], w[2]), math.asin(max(-1.0, min(1.0, w[0])))


def hooke_rates(w: np.ndarray, w_dot: np.ndarray) -> tuple[float, float]:
    """Rates (a_dot, b_dot) (rad/s) of the Hooke angles of a unit vector w moving at w_dot."""
    cb2 = 1.0 - w[0] ** 2
    a_dot = (w[1] * w_dot[2] - w[2] * w_dot[1]) / cb2
    b_dot = w_dot[0] / math.sqrt(cb2)
    return a_dot, b_dot


def _check_variant(variant: str) -> None:
    check_variant(variant)


def _spin_matrix(w: np.ndarray, w_dot: np.ndarray, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """K(w) of the module docstring and its time derivative (E and 0 for the paper variant)."""
    if variant == "paper":
        return E3, np.zeros((3, 3))
    x = w[0]
    k = x / (1.0 - x * x)
    dk = (1.0 + x * x) / (1.0 - x * x) ** 2
    K = E3 + k * np.outer(w, EX)
    K_dot = dk * w_dot[0] * np.outer(w, EX) + k * np.outer(w_dot, EX)
    return K, K_dot


@dataclass
class ModuleKinematics:
    """Position, velocity and acceleration analysis of the parallel module at (r_A, v_A).

    Matrices map the platform velocity v_A (m/s) to the named rates; ``*_dot`` are their time
    derivatives along v_A. Index i = 0, 1, 2 is active limb i + 1. All vectors in B4-xyz.

    Attributes:
        r_A: platform centre A (m). q4, w4: passive-limb length (m) and unit vector.
        R: platform orientation. alpha, beta: passive Hooke angles (rad).
        a_g: (3, 3) rows a_i expressed in B4-xyz (m). q: (3,) limb lengths (m).
        w: (3, 3) rows w_i. J: (3, 3) eq. (8), q_dot = J v_A. J_w4: eq. (6).
        J_wi: (3, 3, 3) eq. (11). J_vi: (3, 3, 3) eq. (19), centre of mass D_i of the
        stretchable link. J_vosc: (3, 3, 3) centre of mass D'_i of the oscillating link.
        J_v4: eq. (17), centre of mass D4 of the passive link.
    """

    variant: str
    r_A: np.ndarray
    v_A: np.ndarray
    q4: float
    w4: np.ndarray
    R: np.ndarray
    alpha: float
    beta: float
    a_g: np.ndarray
    q: np.ndarray
    w: np.ndarray
    J: np.ndarray
    J_w4: np.ndarray
    J_wi: np.ndarray
    J_vi: np.ndarray
    J_vosc: np.ndarray
    J_v4: np.ndarray
    q_dot: np.ndarray
    q4_dot: float
    w4_dot: np.ndarray
    w_dot: np.ndarray
    omega_A: np.ndarray
    omega_i: np.ndarray
    J_dot: np.ndarray
    J_w4_dot: np.ndarray
    J_wi_dot: np.ndarray
    J_vi_dot: np.ndarray
    J_vosc_dot: np.ndarray
    J_v4_dot: np.ndarray

    def platform_point_jacobian(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Jacobian (and its derivative) of a point fixed to the platform at offset c from A.

        Args:
            c: offset of the point from A in B4-xyz (m).

        Returns:
            (J_c, J_c_dot) with v_c = J_c v_A.
        """
        return _platform_point_jacobian(self.omega_A, self.J_w4, self.J_w4_dot, c)


def _platform_point_jacobian(
    omega_A: np.ndarray, J_w4: np.ndarray, J_w4_dot: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """J_c = E - [c x] J_w4 and its derivative, for a point at offset c (m) from A."""
    c_dot = np.cross(omega_A, c)
    return E3 - skew(c) @ J_w4, -skew(c_dot) @ J_w4 - skew(c) @ J_w4_dot


def module_kinematics(
    r_A: npt.ArrayLike,
    v_A: npt.ArrayLike | None = None,
    variant: str = "exact",
    params: TriMuleParameters = TRIMULE,
) -> ModuleKinematics:
    """Velocity and acceleration analysis of eqs. (5)-(22) at platform position r_A.

    Args:
        r_A: platform centre A in B4-xyz (m).
        v_A: platform velocity (m/s); zero if omitted (then every ``*_dot`` is zero).
        variant: "exact" (Hooke-joint spins kept) or "paper" (eqs. 6 and 10 as printed).
        params: robot parameters.

    Returns:
        A :class:`ModuleKinematics` holding every Jacobian and its time derivative.
    """
    _check_variant(variant)
    r_A = np.asarray(r_A, dtype=float)
    v_A = np.zeros(3) if v_A is None else np.asarray(v_A, dtype=float)
    q4 = float(np.linalg.norm(r_A))
    w4 = r_A / q4
    alpha, beta = hooke_angles(w4)
    R = rot_x(alpha) @ rot_y(beta)
    q4_dot = float(w4 @ v_A)
    w4_dot = (v_A - q4_dot * w4) / q4

    # Eq. (6): omega_A = J_w4 v_A, with the spin factor K for the exact variant.
    K4, K4_dot = _spin_matrix(w4, w4_dot, variant)
    S4 = skew(w4) / q4
    S4_dot = skew(w4_dot) / q4 - q4_dot * skew(w4) / q4**2
    J_w4 = K4 @ S4
    J_w4_dot = K4_dot @ S4 + K4 @ S4_dot
    omega_A = J_w4 @ v_A

    b = np.array(params.base_points)
    a_g = np.array(params.platform_points) @ R.T
    J = np.empty((3, 3))
    J_dot = np.empty((3, 3))
    q = np.empty(3)
    q_dot = np.empty(3)
    w = np.empty((3, 3))
    w_dot = np.empty((3, 3))
    omega_i = np.empty((3, 3))
    J_wi = np.empty((3, 3, 3))
    J_wi_dot = np.empty((3, 3, 3))
    J_vi = np.empty((3, 3, 3))
    J_vi_dot = np.empty((3, 3, 3))
    J_vosc = np.empty((3, 3, 3))
    J_vosc_dot = np.empty((3, 3, 3))
    for i in range(3):
        # Velocity of A_i: v_Ai = v_A + omega_A x a_i (eq. 3).
        J_vAi, J_vAi_dot = _platform_point_jacobian(omega_A, J_w4, J_w4_dot, a_g[i])
        u = r_A + a_g[i] - b[i]
        qi = float(np.linalg.norm(u))
        wi = u / qi
        v_Ai = J_vAi @ v_A
        qi_dot = float(wi @ v_Ai)
        wi_dot = (v_Ai - qi_dot * wi) / qi
        # Eqs. (5), (8): q_dot_i = w_i . v_Ai.
        J[i] = wi @ J_vAi
        J_dot[i] = wi_dot @ J_vAi + wi @ J_vAi_dot
        # Eq. (11): omega_i = K(w_i) [w_i x] v_Ai / q_i.
        Ki, Ki_dot = _spin_matrix(wi, wi_dot, variant)
        Si = skew(wi) / qi
        Si_dot = skew(wi_dot) / qi - qi_dot * skew(wi) / qi**2
        J_wi[i] = Ki @ Si @ J_vAi
        J_wi_dot[i] = Ki_dot @ Si @ J_vAi + Ki @ Si_dot @ J_vAi + Ki @ Si @ J_vAi_dot
        # Eq. (19): D_i = b_i + (q_i - d_i) w_i.
        lever = params.d_rod - qi
        J_vi[i] = np.outer(wi, J[i]) + lever * skew(wi) @ J_wi[i]
        J_vi_dot[i] = (
            np.outer(wi_dot, J[i])
            + np.outer(wi, J_dot[i])
            - qi_dot * skew(wi) @ J_wi[i]
            + lever * (skew(wi_dot) @ J_wi[i] + skew(wi) @ J_wi_dot[i])
        )
        # D'_i = b_i + d'_i w_i turns about the fixed point B_i.
        J_vosc[i] = -params.d_osc * skew(wi) @ J_wi[i]
        J_vosc_dot[i] = -params.d_osc * (skew(wi_dot) @ J_wi[i] + skew(wi) @ J_wi_dot[i])
        q[i], q_dot[i], w[i], w_dot[i] = qi, qi_dot, wi, wi_dot
        omega_i[i] = J_wi[i] @ v_A

    # Eq. (17): D4 = (q4 - d4) w4.
    lever4 = params.d4 - q4
    J_v4 = np.outer(w4, w4) + lever4 * skew(w4) @ J_w4
    J_v4_dot = (
        np.outer(w4_dot, w4)
        + np.outer(w4, w4_dot)
        - q4_dot * skew(w4) @ J_w4
        + lever4 * (skew(w4_dot) @ J_w4 + skew(w4) @ J_w4_dot)
    )
    return ModuleKinematics(
        variant=variant, r_A=r_A, v_A=v_A, q4=q4, w4=w4, R=R, alpha=alpha, beta=beta,
        a_g=a_g, q=q, w=w, J=J, J_w4=J_w4, J_wi=J_wi, J_vi=J_vi, J_vosc=J_vosc, J_v4=J_v4,
        q_dot=q_dot, q4_dot=q4_dot, w4_dot=w4_dot, w_dot=w_dot, omega_A=omega_A,
        omega_i=omega_i, J_dot=J_dot, J_w4_dot=J_w4_dot, J_wi_dot=J_wi_dot,
        J_vi_dot=J_vi_dot, J_vosc_dot=J_vosc_dot, J_v4_dot=J_v4_dot,
    )  # fmt: skip


def link_rates(
    mk: ModuleKinematics, v_A: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """Link rates at the pose of ``mk`` for platform velocity v_A (m/s), without derivatives.

    Returns:
        (q_dot (3,) m/s, w_dot (3, 3) rows d/dt w_i, q4_dot m/s, w4_dot (3,)): eqs. (3)-(5).
    """
    v_A = np.asarray(v_A, dtype=float)
    omega_A = mk.J_w4 @ v_A
    q4_dot = float(mk.w4 @ v_A)
    w4_dot = (v_A - q4_dot * mk.w4) / mk.q4
    v_Ai = v_A + np.cross(omega_A, mk.a_g)
    q_dot = np.einsum("ij,ij->i", mk.w, v_Ai)
    w_dot = (v_Ai - q_dot[:, None] * mk.w) / mk.q[:, None]
    return q_dot, w_dot, q4_dot, w4_dot


def limb_lengths(r_A: npt.ArrayLike, params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Active limb lengths q_1..q_3 (m) at platform position r_A (m), eq. (1)."""
    r_A = np.asarray(r_A, dtype=float)
    w4 = r_A / np.linalg.norm(r_A)
    alpha, beta = hooke_angles(w4)
    R = rot_x(alpha) @ rot_y(beta)
    u = r_A + np.array(params.platform_points) @ R.T - np.array(params.base_points)
    return np.linalg.norm(u, axis=1)


def forward_module(
    q: npt.ArrayLike,
    guess: npt.ArrayLike | None = None,
    params: TriMuleParameters = TRIMULE,
    max_iterations: int = 20,
) -> np.ndarray:
    """Forward kinematics of the parallel module: r_A (m) from limb lengths q (m).

    Newton's method on q(r_A) = q with the Jacobian J of eq. (8) (quadratic convergence),
    started from ``guess`` (the last solution, for warm starts) or the workspace centre.

    Raises:
        ConvergenceError: no solution to FK_TOLERANCE within ``max_iterations``.
    """
    q = np.asarray(q, dtype=float)
    r = params.workspace_centre if guess is None else np.array(guess, dtype=float)
    residual = limb_lengths(r, params) - q
    for _ in range(max_iterations):
        if np.max(np.abs(residual)) < FK_TOLERANCE:
            return r
        J = module_kinematics(r, None, "exact", params).J
        r = r - np.linalg.solve(J, residual)
        residual = limb_lengths(r, params) - q
    if np.max(np.abs(residual)) < FK_TOLERANCE:
        return r
    raise ConvergenceError(
        f"forward kinematics did not converge for limb lengths {q.tolist()} m: "
        f"residual {np.max(np.abs(residual)):.3e} m after {max_iterations} iterations"
    )


@dataclass(frozen=True)
class PlatformPose:
    """Pose of the platform: centre A (m), orientation R, and the passive-limb coordinates.

    Attributes:
        r_A: platform centre in B4-xyz (m).
        R: platform orientation (columns x_A, y_A, z_A in B4-xyz).
        q4: passive-limb length (m).
        alpha, beta: passive Hooke angles (rad), R = Rx(alpha) Ry(beta).
    """

    r_A: np.ndarray
    R: np.ndarray
    q4: float
    alpha: float
    beta: float


def platform_pose(r_A: npt.ArrayLike) -> PlatformPose:
    """The platform pose fixed by the passive limb at platform position r_A (m)."""
    r_A = np.asarray(r_A, dtype=float)
    q4 = float(np.linalg.norm(r_A))
    alpha, beta = hooke_angles(r_A / q4)
    return PlatformPose(r_A, rot_x(alpha) @ rot_y(beta), q4, alpha, beta)


def check_module_pose(
    r_A: npt.ArrayLike, params: TriMuleParameters = TRIMULE, where: str = ""
) -> ModuleKinematics:
    """Raise WorkspaceError or SingularityError unless r_A (m) is a valid module pose.

    Checks the passive stroke, all eight Hooke angles, the three limb lengths, and the
    condition number of J against JACOBIAN_CONDITION_LIMIT. Returns the kinematics.
    """
    mk = module_kinematics(r_A, None, "exact", params)
    pre = f"{where}: " if where else ""
    if not params.q4_min <= mk.q4 <= params.q4_max:
        raise WorkspaceError(
            f"{pre}passive-limb length q4 = {mk.q4:.6f} m is outside the stroke "
            f"[{params.q4_min}, {params.q4_max}] m"
        )
    lim = params.hooke_limit
    hooke = [("passive limb", mk.alpha, mk.beta)] + [
        (f"limb {i + 1}", *hooke_angles(mk.w[i])) for i in range(3)
    ]
    for name, a, b in hooke:
        for label, angle in (("first", a), ("second", b)):
            if abs(angle) > lim:
                raise WorkspaceError(
                    f"{pre}{name} Hooke joint {label} angle {math.degrees(angle):.3f} deg is "
                    f"beyond the +/-{math.degrees(lim):.1f} deg limit"
                )
    for i in range(3):
        if not params.limb_min <= mk.q[i] <= params.limb_max:
            raise WorkspaceError(
                f"{pre}limb {i + 1} length q{i + 1} = {mk.q[i]:.6f} m is outside "
                f"[{params.limb_min}, {params.limb_max}] m"
            )
    cond = float(np.linalg.cond(mk.J))
    if not cond < JACOBIAN_CONDITION_LIMIT:
        raise SingularityError(
            f"{pre}Jacobian J is near-singular: condition number {cond:.3e} exceeds "
            f"{JACOBIAN_CONDITION_LIMIT:.0e}"
        )
    return mk


def _wrist_from_local_axis(y: np.ndarray) -> tuple[float, float]:
    """(theta_C, theta_A) (rad) with Rz(theta_C) Rx(theta_A) e_z = y (platform-frame axis)."""
    theta_a = math.acos(max(-1.0, min(1.0, y[2])))
    theta_c = math.atan2(y[0], -y[1])
    return theta_c, theta_a


def check_wrist(theta_c: float, theta_a: float, params: TriMuleParameters, where: str = "") -> None:
    """Raise WorkspaceError / SingularityError for wrist angles (rad) beyond limits or singular."""
    pre = f"{where}: " if where else ""
    if abs(math.sin(theta_a)) < WRIST_SINGULARITY_SIN:
        raise SingularityError(
            f"{pre}wrist singularity: theta_A = {math.degrees(theta_a):.4f} deg puts the tool "
            f"axis on the C axis (|sin theta_A| < {WRIST_SINGULARITY_SIN})"
        )
    if not params.theta_a_min <= theta_a <= params.theta_a_max:
        raise WorkspaceError(
            f"{pre}theta_A = {math.degrees(theta_a):.3f} deg is outside "
            f"[{math.degrees(params.theta_a_min):.1f}, {math.degrees(params.theta_a_max):.1f}] deg"
        )
    if abs(theta_c) > params.theta_c_limit:
        raise WorkspaceError(
            f"{pre}theta_C = {math.degrees(theta_c):.3f} deg is beyond "
            f"+/-{math.degrees(params.theta_c_limit):.1f} deg"
        )


def tool_to_platform(
    tool_tip: npt.ArrayLike, tool_axis: npt.ArrayLike, params: TriMuleParameters = TRIMULE
) -> tuple[np.ndarray, np.ndarray]:
    """Platform position r_A (m) and unit tool axis for a tool task, without limit checks."""
    tip = np.asarray(tool_tip, dtype=float).reshape(3)
    axis = np.asarray(tool_axis, dtype=float).reshape(3)
    n = float(np.linalg.norm(axis))
    if not (np.all(np.isfinite(tip)) and np.all(np.isfinite(axis))) or n < 1e-9:
        raise WorkspaceError(f"tool task not finite or tool axis of zero length: {tip}, {axis}")
    axis = axis / n
    P = tip - params.tool_length * axis
    rho = float(np.linalg.norm(P))
    return (rho - params.l4) * P / rho, axis


def inverse_kinematics(
    tool_tip: npt.ArrayLike,
    tool_axis: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
    check: bool = True,
) -> np.ndarray:
    """Joint coordinates (theta_1..3 motor angles, theta_C, theta_A; rad) for a tool task.

    Args:
        tool_tip: tool-tip position C in B4-xyz (m).
        tool_axis: tool-axis direction t (normalised here), pointing from P to C.
        params: robot parameters.
        check: raise for poses beyond a limit or near a singularity.

    Raises:
        WorkspaceError: a joint or stroke limit is exceeded (the message names it and the value).
        SingularityError: cond(J) or the wrist is beyond its bound.
    """
    r_A, axis = tool_to_platform(tool_tip, tool_axis, params)
    if check:
        check_module_pose(r_A, params)
    pose = platform_pose(r_A)
    theta_c, theta_a = _wrist_from_local_axis(pose.R.T @ axis)
    if check:
        check_wrist(theta_c, theta_a, params)
    q = limb_lengths(r_A, params)
    return np.concatenate([params.screw_ratio * q, [theta_c, theta_a]])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def _spin(w: np.ndarray, n: np.ndarray, n_dot: np.ndarray, w_dot: np.ndarray):
    """omega = K(w) n and its derivative for n = w x w_dot, batched over leading axes."""
    x = w[..., 0]
    k = x / (1.0 - x * x)
    dk = (1.0 + x * x) / (1.0 - x * x) ** 2
    nx, nx_dot = n[..., 0], n_dot[..., 0]
    omega = n + (k * nx)[..., None] * w
    omega_dot = (
        n_dot
        + (dk * w_dot[..., 0] * nx + k * nx_dot)[..., None] * w
        + (k * nx)[..., None] * w_dot
    )
    return omega, omega_dot


def joint_motion(
    tip: npt.ArrayLike,
    tip_vel: npt.ArrayLike,
    tip_acc: npt.ArrayLike,
    axis: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
    check: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint positions, velocities and accelerations for a tool-tip motion with a fixed axis.

    Exact kinematics (Hooke-joint spins included), vectorised over samples. Rates come from
    differentiating the closed-form position analysis (the relations behind eqs. 5-14), not
    from finite differences; ``tests/test_kinematics.py`` checks them against both.

    Args:
        tip, tip_vel, tip_acc: (N, 3) tool-tip position (m), velocity (m/s), acceleration (m/s^2).
        axis: (3,) constant tool-axis direction.
        params: robot parameters.
        check: raise for samples beyond a limit or near a singularity (the message names the
            sample index and the tool tip).

    Returns:
        (theta, theta_dot, theta_ddot), each (N, 5): rad, rad/s, rad/s^2.
    """
    C = np.atleast_2d(np.asarray(tip, dtype=float))
    C_dot = np.atleast_2d(np.asarray(tip_vel, dtype=float))
    C_ddot = np.atleast_2d(np.asarray(tip_acc, dtype=float))
    t = np.asarray(axis, dtype=float).reshape(3)
    t = t / np.linalg.norm(t)
    if not (np.all(np.isfinite(C)) and np.all(np.isfinite(C_dot)) and np.all(np.isfinite(C_ddot))):
        raise WorkspaceError("tool-tip motion is not finite")
    # P = C - L t; r_A = (rho - l4) w4 with rho = |P|, w4 = P / rho (eq. 2).
    P = C - params.tool_length * t
    rho = np.linalg.norm(P, axis=1)
    w4 = P / rho[:, None]
    rho_dot = _dot(w4, C_dot)
    w4_dot = (C_dot - rho_dot[:, None] * w4) / rho[:, None]
    rho_ddot = _dot(w4_dot, C_dot) + _dot(w4, C_ddot)
    w4_ddot = (C_ddot - rho_ddot[:, None] * w4 - 2.0 * rho_dot[:, None] * w4_dot) / rho[:, None]
    q4 = rho - params.l4
    r_A = q4[:, None] * w4
    if check:
        bad = np.flatnonzero(~_module_poses_ok(r_A, params))
        if bad.size:
            check_module_pose(r_A[bad[0]], params, _sample_where(int(bad[0]), C[bad[0]]))
    v_A = rho_dot[:, None] * w4 + q4[:, None] * w4_dot
    a_A = rho_ddot[:, None] * w4 + 2.0 * rho_dot[:, None] * w4_dot + q4[:, None] * w4_ddot
    # Platform orientation and its rates through the passive Hooke joint.
    alpha = np.arctan2(-w4[:, 1], w4[:, 2])
    beta = np.arcsin(np.clip(w4[:, 0], -1.0, 1.0))
    R = np.einsum("nij,njk->nik", _rot_x_batch(alpha), _rot_y_batch(beta))
    n = np.cross(w4, w4_dot)
    omega, omega_dot = _spin(w4, n, np.cross(w4, w4_ddot), w4_dot)
    # Active limbs: u_i = r_A + R a_i - b_i, q_i = |u_i|.
    a_loc = np.array(params.platform_points)
    b = np.array(params.base_points)
    a_g = np.einsum("nij,kj->nki", R, a_loc)  # (N, 3 limbs, 3)
    u = r_A[:, None, :] + a_g - b[None]
    q = np.linalg.norm(u, axis=2)
    w = u / q[..., None]
    om = omega[:, None, :]
    om_dot = omega_dot[:, None, :]
    a_g_dot = np.cross(om, a_g)
    v_Ai = v_A[:, None, :] + a_g_dot
    a_Ai = a_A[:, None, :] + np.cross(om_dot, a_g) + np.cross(om, a_g_dot)
    q_dot = _dot(w, v_Ai)
    w_dot = (v_Ai - q_dot[..., None] * w) / q[..., None]
    q_ddot = _dot(w_dot, v_Ai) + _dot(w, a_Ai)
    # Tool axis in the platform frame, y = R^T t with t constant.
    z = -np.cross(omega, t)
    y = np.einsum("nji,j->ni", R, t)
    y_dot = np.einsum("nji,nj->ni", R, z)
    y_ddot = np.einsum("nji,nj->ni", R, -np.cross(omega_dot, t) - np.cross(omega, z))
    theta_a = np.arccos(np.clip(y[:, 2], -1.0, 1.0))
    theta_c = np.arctan2(y[:, 0], -y[:, 1])
    if check:
        bad = np.flatnonzero(
            (np.abs(np.sin(theta_a)) < WRIST_SINGULARITY_SIN)
            | (theta_a < params.theta_a_min) | (theta_a > params.theta_a_max)
            | (np.abs(theta_c) > params.theta_c_limit)
        )  # fmt: skip
        if bad.size:
            k = int(bad[0])
            check_wrist(float(theta_c[k]), float(theta_a[k]), params, _sample_where(k, C[k]))
    sa = np.sin(theta_a)
    ta_dot = -y_dot[:, 2] / sa
    ta_ddot = -(y_ddot[:, 2] + np.cos(theta_a) * ta_dot**2) / sa
    X, Y = -y[:, 1], y[:, 0]
    Xd, Yd = -y_dot[:, 1], y_dot[:, 0]
    Xdd, Ydd = -y_ddot[:, 1], y_ddot[:, 0]
    nrm = X * X + Y * Y
    num = X * Yd - Y * Xd
    tc_dot = num / nrm
    tc_ddot = (X * Ydd - Y * Xdd) / nrm - num * 2.0 * (X * Xd + Y * Yd) / nrm**2
    s = params.screw_ratio
    theta = np.column_stack([s * q, theta_c, theta_a])
    theta_dot = np.column_stack([s * q_dot, tc_dot, ta_dot])
    theta_ddot = np.column_stack([s * q_ddot, tc_ddot, ta_ddot])
    return theta, theta_dot, theta_ddot


def _sample_where(k: int, tip: np.ndarray) -> str:
    return f"sample {k} (tool tip {np.round(tip * 1e3, 4).tolist()} mm)"


def _module_poses_ok(r_A: np.ndarray, params: TriMuleParameters) -> np.ndarray:
    """Batched form of :func:`check_module_pose`: True where every check passes.

    Uses J_i = w_i + [(c_i x w4) + k(w4x) (c_i . w4) (e_x x w4)] / q4 with c_i = a_i x w_i, the
    exact J of eq. (8) written out row by row.
    """
    q4 = np.linalg.norm(r_A, axis=1)
    w4 = r_A / q4[:, None]
    alpha = np.arctan2(-w4[:, 1], w4[:, 2])
    beta = np.arcsin(np.clip(w4[:, 0], -1.0, 1.0))
    R = np.einsum("nij,njk->nik", _rot_x_batch(alpha), _rot_y_batch(beta))
    a_g = np.einsum("nij,kj->nki", R, np.array(params.platform_points))
    u = r_A[:, None, :] + a_g - np.array(params.base_points)[None]
    q = np.linalg.norm(u, axis=2)
    w = u / q[..., None]
    lim = params.hooke_limit
    ok = (q4 >= params.q4_min) & (q4 <= params.q4_max)
    ok &= (np.abs(alpha) <= lim) & (np.abs(beta) <= lim)
    ok &= np.all(np.abs(np.arctan2(-w[..., 1], w[..., 2])) <= lim, axis=1)
    ok &= np.all(np.abs(np.arcsin(np.clip(w[..., 0], -1.0, 1.0))) <= lim, axis=1)
    ok &= np.all((q >= params.limb_min) & (q <= params.limb_max), axis=1)
    c = np.cross(a_g, w)
    x = w4[:, 0]
    k = (x / (1.0 - x * x))[:, None, None]
    w4b = w4[:, None, :]
    ex_w4 = np.cross(np.array([1.0, 0.0, 0.0]), w4)[:, None, :]
    J = w + (np.cross(c, w4b) + k * _dot(c, w4b)[..., None] * ex_w4) / q4[:, None, None]
    ok &= np.linalg.cond(J) < JACOBIAN_CONDITION_LIMIT
    return ok


def _rot_x_batch(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(angle), np.zeros_like(angle)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], 1)


def _rot_y_batch(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(angle), np.zeros_like(angle)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], 1)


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
    pose: PlatformPose, theta_c: float, theta_a: float, params: TriMuleParameters = TRIMULE
) -> WristFrames:
    """The wrist's frames and the tool tip for a platform pose and wrist angles (rad)."""
    P = pose.r_A + params.l4 * pose.R[:, 2]
    R_C = pose.R @ rot_z(theta_c)
    R_Ab = R_C @ rot_x(theta_a)
    t = R_Ab[:, 2]
    return WristFrames(P, R_C, R_Ab, t, P + params.tool_length * t)
