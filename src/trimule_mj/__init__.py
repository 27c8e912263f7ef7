"""trimule-mj: the TriMule 5-DOF hybrid robot in MuJoCo with sliding-mode control.

The public names load on first use (module ``__getattr__``): ``import trimule_mj`` stays
light, and numba, SciPy and MuJoCo load only with what needs them. Importing any module of the
package runs this one first, so at import it reads only the lowest layer (the errors and the
law registry's names, :data:`trimule_mj.names.REGISTRY`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trimule_mj.errors import (
    ConvergenceError,
    InputError,
    SimulationError,
    SingularityError,
    TriMuleError,
    WorkspaceError,
)
from trimule_mj.lazy import lazy_face, module_of
from trimule_mj.names import REGISTRY

if TYPE_CHECKING:
    # Static types of the public names that are not laws (``X as X``: a re-export). A
    # built-in law's class (tm.MSMC, ...) is not named here: that would be a hand list of the
    # laws beside the registry. The type checker sees it through ``__getattr__`` below as a
    # ``type[BuiltinLaw]`` (what every registered class is, law_class checks it); import it
    # from its module (trimule_mj.control.msmc) for its own type.
    from trimule_mj.api import simulate as simulate
    from trimule_mj.control import BuiltinLaw
    from trimule_mj.control import CompiledLaw as CompiledLaw
    from trimule_mj.control import Law as Law
    from trimule_mj.control import NumbaLaw as NumbaLaw
    from trimule_mj.control import Observation as Observation
    from trimule_mj.control.user import load_user_law as load_user_law
    from trimule_mj.parameters import RATE_LIMITS as RATE_LIMITS
    from trimule_mj.parameters import S_PATH as S_PATH
    from trimule_mj.parameters import TRIMULE as TRIMULE
    from trimule_mj.parameters import RateLimits as RateLimits
    from trimule_mj.parameters import SPathParameters as SPathParameters
    from trimule_mj.parameters import TriMuleParameters as TriMuleParameters
    from trimule_mj.path.excitation import ExcitationTrajectory as ExcitationTrajectory
    from trimule_mj.path.excitation import load_excitation as load_excitation
    from trimule_mj.path.files import load_path as load_path
    from trimule_mj.path.geometry import ToolPath as ToolPath
    from trimule_mj.path.motion import Trajectory as Trajectory
    from trimule_mj.path.motion import s_path as s_path
    from trimule_mj.path.program import ProgramTrajectory as ProgramTrajectory
    from trimule_mj.path.programs import load_program as load_program
    from trimule_mj.path.work import WorkOffset as WorkOffset
    from trimule_mj.plant.robot import Robot as Robot
    from trimule_mj.plant.robot import load_robot as load_robot
    from trimule_mj.sim.closed_loop import RunResult as RunResult

__version__ = "0.1.0"

_LAZY = {
    "trimule_mj.control.user": ("load_user_law",),
    "trimule_mj.parameters": (
        "RATE_LIMITS",
        "S_PATH",
        "TRIMULE",
        "RateLimits",
        "SPathParameters",
        "TriMuleParameters",
    ),
    "trimule_mj.path.excitation": ("ExcitationTrajectory", "load_excitation"),
    "trimule_mj.path.files": ("load_path",),
    "trimule_mj.path.geometry": ("ToolPath",),
    "trimule_mj.path.motion": ("Trajectory", "s_path"),
    "trimule_mj.path.program": ("ProgramTrajectory",),
    "trimule_mj.path.programs": ("load_program",),
    "trimule_mj.path.work": ("WorkOffset",),
    "trimule_mj.plant.robot": ("Robot", "load_robot"),
    "trimule_mj.api": ("simulate",),
    "trimule_mj.sim.closed_loop": ("RunResult",),
    # Every built-in law's class, under the name its registry line gives (tm.MSMC, ...).
    "trimule_mj.control": (
        "CompiledLaw",
        "Law",
        "NumbaLaw",
        "Observation",
        *(target.partition(":")[2] for target in REGISTRY.values()),
    ),
}
# A public name's object is imported from its module on first use, then cached here.
_MODULE_OF = module_of(_LAZY)
_getattr, __dir__ = lazy_face("trimule_mj", _MODULE_OF, globals(), cache=True)

if TYPE_CHECKING:

    def __getattr__(name: str) -> type[BuiltinLaw]:
        """For the type checker: a name not imported above is a registered law's class."""
        ...

else:
    __getattr__ = _getattr


__all__ = [
    "ConvergenceError",
    "InputError",
    "SimulationError",
    "SingularityError",
    "TriMuleError",
    "WorkspaceError",
    *sorted(_MODULE_OF),
]
