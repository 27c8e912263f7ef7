"""The package's name lists, each defined once: laws, disturbance cases, model variants, joints."""

from __future__ import annotations

from trimule_mj.errors import InputError

CONTROLLERS = ("pid", "smc", "msmc")
"""The paper's three laws of the active motors, in the paper's order (worst first)."""

BASELINES = ("ctc", "bl_smc", "st_smc")
"""Baselines the paper does not compare against: computed-torque control, boundary-layer SMC
and super-twisting SMC."""

LAWS = CONTROLLERS + BASELINES
"""Every built-in law of the active motors, with a bundled gain file each."""

DISTURBANCES = ("dis0", "dis1", "dis2", "cut")
"""Disturbance cases: none, motor noise, noise + unmodelled damping (the paper's "dis 3"), and
noise + a slot-milling force at the tool tip (ours, for studies)."""

PAPER_DISTURBANCES = DISTURBANCES[:3]
"""The cases of the paper's Fig. 9."""

VARIANTS = ("exact", "paper")
"""Model variants: exact Hooke-joint kinematics, or the paper's printed eqs. (6) and (10)."""

JOINT_NAMES = ("theta_1", "theta_2", "theta_3", "theta_C", "theta_A")
"""The package's joint order: motor angles theta_1..3 (rad), then the wrist angles (rad)."""

MOTOR_NAMES = JOINT_NAMES[:3]
"""The three active motors the control laws drive."""

ACTUATED_JOINTS = ("q1", "q2", "q3", "theta_C", "theta_A")
"""The MJCF joints the five drives move, in :data:`JOINT_NAMES` order."""

PLANTS = ("nominal", "cad")
"""Simulated plants: the nominal one (every link axisymmetric, its centre of mass on its axis:
the analytic model's assumptions), or the cad one (motors beside the screws, products of
inertia, off-axis centres of mass; trimule_mj.plant.cad). The controllers' model is always
the nominal one."""

TORQUE_PLANTS = ("locked_wrist", "full")
"""Plants of the torque check: the wrist locked to the platform (the model's assumption 4),
or the full plant with the wrist moving."""


def _check(kind: str, name: object, allowed: tuple[str, ...]) -> str:
    if name not in allowed:
        raise InputError(f"unknown {kind} {name!r}; expected one of {list(allowed)}")
    return str(name)


def check_controller(name: object) -> str:
    """Return ``name`` if it is one of :data:`CONTROLLERS`, else raise InputError naming it."""
    return _check("controller", name, CONTROLLERS)


def check_law(name: object) -> str:
    """Return ``name`` if it is one of :data:`LAWS`, else raise InputError naming it."""
    return _check("law", name, LAWS)


def check_disturbance(name: object) -> str:
    """Return ``name`` if it is one of :data:`DISTURBANCES`, else raise InputError naming it."""
    return _check("disturbance", name, DISTURBANCES)


def check_plant(name: object) -> str:
    """Return ``name`` if it is one of :data:`PLANTS`, else raise InputError naming it."""
    return _check("plant", name, PLANTS)


def check_variant(name: object) -> str:
    """Return ``name`` if it is one of :data:`VARIANTS`, else raise InputError naming it."""
    return _check("model variant", name, VARIANTS)
