"""trimule-mj: the TriMule 5-DOF hybrid robot in MuJoCo with sliding-mode control."""

from __future__ import annotations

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

__version__ = "0.1.0"

__all__ = [
    "S_PATH",
    "TRIMULE",
    "ConvergenceError",
    "InputError",
    "Robot",
    "SPathParameters",
    "SimulationError",
    "SingularityError",
    "TriMuleError",
    "Trajectory",
    "ToolPath",
    "TriMuleParameters",
    "WorkspaceError",
    "load_path",
    "load_robot",
    "s_path",
]
