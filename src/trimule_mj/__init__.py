"""trimule-mj: the TriMule 5-DOF hybrid robot in MuJoCo with sliding-mode control."""

from __future__ import annotations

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
from trimule_mj.errors import (
    ConvergenceError,
    InputError,
    SimulationError,
    SingularityError,
    TriMuleError,
    WorkspaceError,
)
from trimule_mj.parameters import S_PATH, TRIMULE, SPathParameters, TriMuleParameters
from trimule_mj.path.files import load_path
from trimule_mj.path.geometry import ToolPath
from trimule_mj.path.motion import Trajectory, s_path
from trimule_mj.plant.robot import Robot, load_robot
from trimule_mj.sim.api import simulate
from trimule_mj.sim.closed_loop import RunResult

__version__ = "0.1.0"

__all__ = [
    "MSMC",
    "PID",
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
    "WorkspaceError",
    "load_path",
    "load_robot",
    "load_user_law",
    "s_path",
    "simulate",
]
