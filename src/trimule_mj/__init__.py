"""trimule-mj: the TriMule 5-DOF hybrid robot in MuJoCo with sliding-mode control.

The public names load on first use (module ``__getattr__``): ``import trimule_mj`` stays
light, and numba, SciPy and MuJoCo load only with what needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from trimule_mj.errors import (
    ConvergenceError,
    InputError,
    SimulationError,
    SingularityError,
    TriMuleError,
    WorkspaceError,
)

if TYPE_CHECKING:
    from trimule_mj.control import (
        MSMC,
        PID,
        SMC,
        BoundaryLayerSMC,
        CompiledLaw,
        ComputedTorque,
        Law,
        NumbaLaw,
        Observation,
        SuperTwistingSMC,
    )
    from trimule_mj.control.user import load_user_law
    from trimule_mj.parameters import (
        RATE_LIMITS,
        S_PATH,
        TRIMULE,
        RateLimits,
        SPathParameters,
        TriMuleParameters,
    )
    from trimule_mj.path.files import load_path
    from trimule_mj.path.geometry import ToolPath
    from trimule_mj.path.motion import Trajectory, s_path
    from trimule_mj.path.program import ProgramTrajectory, WorkOffset, load_program
    from trimule_mj.plant.robot import Robot, load_robot
    from trimule_mj.sim.api import simulate
    from trimule_mj.sim.closed_loop import RunResult

__version__ = "0.1.0"

_LAZY = {
    "trimule_mj.control": (
        "MSMC",
        "PID",
        "SMC",
        "BoundaryLayerSMC",
        "CompiledLaw",
        "ComputedTorque",
        "Law",
        "NumbaLaw",
        "Observation",
        "SuperTwistingSMC",
    ),
    "trimule_mj.control.user": ("load_user_law",),
    "trimule_mj.parameters": (
        "RATE_LIMITS",
        "S_PATH",
        "TRIMULE",
        "RateLimits",
        "SPathParameters",
        "TriMuleParameters",
    ),
    "trimule_mj.path.files": ("load_path",),
    "trimule_mj.path.geometry": ("ToolPath",),
    "trimule_mj.path.motion": ("Trajectory", "s_path"),
    "trimule_mj.path.program": ("ProgramTrajectory", "WorkOffset", "load_program"),
    "trimule_mj.plant.robot": ("Robot", "load_robot"),
    "trimule_mj.sim.api": ("simulate",),
    "trimule_mj.sim.closed_loop": ("RunResult",),
}
_MODULE_OF = {name: module for module, names in _LAZY.items() for name in names}


def __getattr__(name: str) -> Any:
    """A public name's object, imported from its module on first use (then cached here)."""
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'trimule_mj' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_MODULE_OF))


__all__ = [
    "MSMC",
    "PID",
    "RATE_LIMITS",
    "SMC",
    "S_PATH",
    "TRIMULE",
    "BoundaryLayerSMC",
    "CompiledLaw",
    "ComputedTorque",
    "ConvergenceError",
    "InputError",
    "Law",
    "NumbaLaw",
    "Observation",
    "ProgramTrajectory",
    "RateLimits",
    "Robot",
    "RunResult",
    "SPathParameters",
    "SimulationError",
    "SingularityError",
    "SuperTwistingSMC",
    "TriMuleError",
    "Trajectory",
    "ToolPath",
    "TriMuleParameters",
    "WorkOffset",
    "WorkspaceError",
    "load_path",
    "load_program",
    "load_robot",
    "load_user_law",
    "s_path",
    "simulate",
]
