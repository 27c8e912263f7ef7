"""The package's name lists, each defined once: laws, disturbance cases, model variants, joints.

The lowest layer: it imports nothing of the package but its errors.
"""

from __future__ import annotations

from trimule_mj.errors import InputError

REGISTRY: dict[str, str] = {
    "pid": "trimule_mj.control.pid:PID",
    "smc": "trimule_mj.control.smc:SMC",
    "msmc": "trimule_mj.control.msmc:MSMC",
    "ctc": "trimule_mj.control.ctc:ComputedTorque",
    "bl_smc": "trimule_mj.control.bl_smc:BoundaryLayerSMC",
    "st_smc": "trimule_mj.control.st_smc:SuperTwistingSMC",
    "cascade": "trimule_mj.control.cascade:Cascade",
}
"""The registry of the built-in laws, one registration line each: law name -> ``module:Class``
of its declaration (a :class:`~trimule_mj.control.base.BuiltinLaw` in a file of its own under
``trimule_mj/control/``); the position is its dispatch number. Only the names are here, in the
package's lowest layer, so that every layer reads them without loading control;
:mod:`trimule_mj.control.registry` loads the classes."""

LAWS: tuple[str, ...] = tuple(REGISTRY)
"""Every built-in law of the active motors, in the registry's order. Which of them are the
paper's and which are baselines, each declares (``paper``):
:func:`trimule_mj.control.registry.paper_laws` and
:func:`~trimule_mj.control.registry.baseline_laws`."""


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


PAPER_NAMES = {"dis3": ("dis 3", "dis2")}
"""The paper's names of disturbance cases that ours name otherwise, by their spelling without
case, spaces, "_" or "-": (the paper's label, our name). Fig. 9's "dis 3" (its third case,
noise plus the system's damping) is our dis2; the paper has no "dis 2"."""


def paper_name_hint(name: object) -> str:
    """ "; the paper's "dis 3" is our dis2" for a name that spells one of :data:`PAPER_NAMES`
    (any case, with or without a space, "_" or "-"), else ""."""
    if not isinstance(name, str):
        return ""
    found = PAPER_NAMES.get("".join(ch for ch in name.lower() if ch not in " _-"))
    return f'; the paper\'s "{found[0]}" is our {found[1]}' if found else ""


def check_disturbance(name: object) -> str:
    """Return ``name`` if it is one of :data:`DISTURBANCES`, else raise InputError naming it
    (and, for the paper's "dis 3", saying that it is our dis2)."""
    if name not in DISTURBANCES:
        raise InputError(
            f"unknown disturbance {name!r}; expected one of {list(DISTURBANCES)}"
            + paper_name_hint(name)
        )
    return str(name)


def disturbance_argument(text: str) -> str:
    """An argparse type: a disturbance name (:func:`check_disturbance`'s message on a bad one)."""
    import argparse

    try:
        return check_disturbance(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def check_plant(name: object) -> str:
    """Return ``name`` if it is one of :data:`PLANTS`, else raise InputError naming it."""
    return _check("plant", name, PLANTS)


def check_variant(name: object) -> str:
    """Return ``name`` if it is one of :data:`VARIANTS`, else raise InputError naming it."""
    return _check("model variant", name, VARIANTS)
