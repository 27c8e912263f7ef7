"""Workspace limits: stroke, Hooke-angle and wrist limits, singularities, and limit margins.

Each family of limits is one list of checks over a batch of poses; :func:`check_module_pose`
and :func:`check_wrist` raise for the first failing check of one pose (the message names the
limit and the value), :func:`module_poses_ok` and :func:`wrist_ok` screen many poses at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from trimule_mj.errors import SingularityError, TriMuleError, WorkspaceError
from trimule_mj.model.kinematics import ModuleKinematics, module_kinematics
from trimule_mj.model.rotations import hooke_angles
from trimule_mj.parameters import TRIMULE, TriMuleParameters

JACOBIAN_CONDITION_LIMIT = 1.0e3
"""Largest accepted condition number of J (eq. 8). At the workspace centre cond(J) is 3.95."""

WRIST_SINGULARITY_SIN = 1.0e-2
"""Smallest accepted sin(theta_A): at theta_A = 0 the C axis and the tool axis coincide."""

Index = tuple[int, ...]
"""Index of one pose in a batch (the empty tuple for a single pose)."""

Check = tuple[np.ndarray, type[TriMuleError], Callable[[Index], str]]
"""(mask of failing poses, error class, message for the pose at an index)."""


def _module_checks(mk: ModuleKinematics, params: TriMuleParameters) -> list[Check]:
    """The module's limits in the order they are reported: stroke, Hooke angles, limbs, cond."""
    checks: list[Check] = [
        (
            ~((mk.q4 >= params.q4_min) & (mk.q4 <= params.q4_max)),
            WorkspaceError,
            lambda k: (
                f"passive-limb length q4 = {float(mk.q4[k]):.6f} m is outside the stroke "
                f"[{params.q4_min}, {params.q4_max}] m"
            ),
        )
    ]
    lim = params.hooke_limit

    def hooke_message(name: str, label: str, angle: np.ndarray) -> Callable[[Index], str]:
        return lambda k: (
            f"{name} Hooke joint {label} angle {math.degrees(float(angle[k])):.3f} "
            f"deg is beyond the +/-{math.degrees(lim):.1f} deg limit"
        )

    def limb_message(i: int, q: np.ndarray) -> Callable[[Index], str]:
        return lambda k: (
            f"limb {i + 1} length q{i + 1} = {float(q[k]):.6f} m is outside "
            f"[{params.limb_min}, {params.limb_max}] m"
        )

    a, b = hooke_angles(mk.w)
    hooke = [("passive limb", mk.alpha, mk.beta)]
    hooke += [(f"limb {i + 1}", a[..., i], b[..., i]) for i in range(3)]
    for name, first, second in hooke:
        for label, angle in (("first", first), ("second", second)):
            checks.append(
                (~(np.abs(angle) <= lim), WorkspaceError, hooke_message(name, label, angle))
            )
    for i in range(3):
        q = mk.q[..., i]
        checks.append(
            (~((q >= params.limb_min) & (q <= params.limb_max)), WorkspaceError, limb_message(i, q))
        )
    cond = np.linalg.cond(mk.J)
    checks.append(
        (
            ~(cond < JACOBIAN_CONDITION_LIMIT),
            SingularityError,
            lambda k: (
                f"Jacobian J is near-singular: condition number {float(cond[k]):.3e} exceeds "
                f"{JACOBIAN_CONDITION_LIMIT:.0e}"
            ),
        )
    )
    return checks


def _wrist_checks(
    theta_c: np.ndarray, theta_a: np.ndarray, params: TriMuleParameters
) -> list[Check]:
    """The wrist's limits in the order they are reported: singularity, theta_A, theta_C."""
    return [
        (
            np.abs(np.sin(theta_a)) < WRIST_SINGULARITY_SIN,
            SingularityError,
            lambda k: (
                f"wrist singularity: theta_A = {math.degrees(float(theta_a[k])):.4f} deg puts "
                f"the tool axis on the C axis (|sin theta_A| < {WRIST_SINGULARITY_SIN})"
            ),
        ),
        (
            ~((theta_a >= params.theta_a_min) & (theta_a <= params.theta_a_max)),
            WorkspaceError,
            lambda k: (
                f"theta_A = {math.degrees(float(theta_a[k])):.3f} deg is outside "
                f"[{math.degrees(params.theta_a_min):.1f}, "
                f"{math.degrees(params.theta_a_max):.1f}] deg"
            ),
        ),
        (
            np.abs(theta_c) > params.theta_c_limit,
            WorkspaceError,
            lambda k: (
                f"theta_C = {math.degrees(float(theta_c[k])):.3f} deg is beyond "
                f"+/-{math.degrees(params.theta_c_limit):.1f} deg"
            ),
        ),
    ]


def _raise_first(checks: list[Check], where: str) -> None:
    pre = f"{where}: " if where else ""
    for bad, error, message in checks:
        if np.any(bad):
            k = tuple(int(i) for i in np.argwhere(bad)[0])
            raise error(pre + message(k))


def _ok(checks: list[Check]) -> np.ndarray:
    ok = np.ones(np.shape(checks[0][0]), dtype=bool)
    for bad, _, _ in checks:
        ok &= ~bad
    return ok


def check_module_pose(
    r_A: npt.ArrayLike, params: TriMuleParameters = TRIMULE, where: str = ""
) -> ModuleKinematics:
    """Raise WorkspaceError or SingularityError unless r_A (m) is a valid module pose.

    Checks the passive stroke, all eight Hooke angles, the three limb lengths, and the
    condition number of J against JACOBIAN_CONDITION_LIMIT. Returns the kinematics.
    """
    mk = module_kinematics(r_A, None, "exact", params)
    _raise_first(_module_checks(mk, params), where)
    return mk


def module_poses_ok(r_A: npt.ArrayLike, params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Batched form of :func:`check_module_pose`: True where every check passes, (N,)."""
    return _ok(_module_checks(module_kinematics(r_A, None, "exact", params), params))


def check_wrist(
    theta_c: npt.ArrayLike,
    theta_a: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
    where: str = "",
) -> None:
    """Raise WorkspaceError / SingularityError for wrist angles (rad) beyond limits or singular."""
    _raise_first(_wrist_checks(np.asarray(theta_c), np.asarray(theta_a), params), where)


def wrist_ok(
    theta_c: npt.ArrayLike, theta_a: npt.ArrayLike, params: TriMuleParameters = TRIMULE
) -> np.ndarray:
    """Batched form of :func:`check_wrist`: True where every check passes."""
    return _ok(_wrist_checks(np.asarray(theta_c), np.asarray(theta_a), params))


def limit_margins(theta_r: npt.ArrayLike, params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Smallest distance of joint commands to their limits, per joint (5,) (rad).

    Limits: motor angles theta_i in [limb_min, limb_max] * screw_ratio; theta_C within
    +/- theta_c_limit; theta_A in [theta_a_min, theta_a_max]. A negative margin means a limit
    is exceeded.

    Args:
        theta_r: joint commands (N, 5) in :data:`~trimule_mj.names.JOINT_NAMES` order (rad).
        params: the robot.
    """
    theta = np.atleast_2d(np.asarray(theta_r, dtype=float))
    lo = np.array(
        [params.limb_min * params.screw_ratio] * 3 + [-params.theta_c_limit, params.theta_a_min]
    )
    hi = np.array(
        [params.limb_max * params.screw_ratio] * 3 + [params.theta_c_limit, params.theta_a_max]
    )
    return np.minimum(theta - lo, hi - theta).min(axis=0)
