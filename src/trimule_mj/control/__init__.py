"""Control laws of the three active motors (the paper's and the baselines), the wrist PID,
the law interface a user's law implements, the registry of built-in laws, and the gain files.
The plant side of a tick (encoders, saturation, disturbances, traces) is not here: it is
:mod:`trimule_mj.sim.plant_side`.

The names load on first use (module ``__getattr__``), so that :mod:`.registry` can be read
without loading numba. The built-in laws' classes are not listed here: each is exported under
the class name its registry line gives (:data:`trimule_mj.names.REGISTRY`), so that a law
added to the registry is ``trimule_mj.control.<Class>`` with no other edit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trimule_mj.lazy import lazy_face, module_of
from trimule_mj.names import REGISTRY

if TYPE_CHECKING:
    # Static types of the names that are not laws. A law's class is not named here: that
    # would be a hand list of the laws beside the registry. The type checker sees it through
    # ``__getattr__`` below as a ``type[BuiltinLaw]`` (what every registered class is,
    # law_class checks it); its own module (trimule_mj.control.msmc:MSMC) gives its own type.
    # (``X as X``: a re-export, as ruff and mypy read it.)
    from trimule_mj.control.base import BuiltinLaw as BuiltinLaw
    from trimule_mj.control.base import CompiledLaw as CompiledLaw
    from trimule_mj.control.base import ControlOutput as ControlOutput
    from trimule_mj.control.base import Law as Law
    from trimule_mj.control.base import NumbaLaw as NumbaLaw
    from trimule_mj.control.gains import GainSet as GainSet
    from trimule_mj.control.gains import bundled_gains as bundled_gains
    from trimule_mj.control.gains import bundled_gains_path as bundled_gains_path
    from trimule_mj.control.gains import load_gains as load_gains
    from trimule_mj.control.observation import Observation as Observation
    from trimule_mj.control.pid import WristPID as WristPID

_SUPPORT = {
    "trimule_mj.control.base": ("BuiltinLaw", "CompiledLaw", "ControlOutput", "Law", "NumbaLaw"),
    "trimule_mj.control.gains": ("GainSet", "bundled_gains", "bundled_gains_path", "load_gains"),
    "trimule_mj.control.observation": ("Observation",),
    "trimule_mj.control.pid": ("WristPID",),
}
"""The public names that are not built-in laws, by module."""
_MODULE_OF = module_of(_SUPPORT) | {
    target.partition(":")[2]: target.partition(":")[0] for target in REGISTRY.values()
}
"""Every public name -> its module: the names above and each registered law's class."""
_getattr, __dir__ = lazy_face("trimule_mj.control", _MODULE_OF, globals())
if TYPE_CHECKING:

    def __getattr__(name: str) -> type[BuiltinLaw]:
        """For the type checker: a name not imported above is a registered law's class."""
        ...

else:
    __getattr__ = _getattr


__all__ = sorted(_MODULE_OF)
