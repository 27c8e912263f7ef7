"""Control laws of the three active motors (the paper's and the baselines), the wrist PID,
the law interface a user's law implements, the registry of built-in laws, and the gain files.
The plant side of a tick (encoders, saturation, disturbances, traces) is not here: it is
:mod:`trimule_mj.sim.plant_side`.

The names load on first use (module ``__getattr__``), so that :mod:`.registry` can be read
without loading numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from trimule_mj.control.base import BuiltinLaw, CompiledLaw, ControlOutput, Law, NumbaLaw
    from trimule_mj.control.bl_smc import BoundaryLayerSMC
    from trimule_mj.control.ctc import ComputedTorque
    from trimule_mj.control.gains import GainSet, bundled_gains, bundled_gains_path, load_gains
    from trimule_mj.control.msmc import MSMC
    from trimule_mj.control.observation import Observation
    from trimule_mj.control.pid import PID, WristPID
    from trimule_mj.control.smc import SMC
    from trimule_mj.control.st_smc import SuperTwistingSMC

_LAZY = {
    "base": ("BuiltinLaw", "CompiledLaw", "ControlOutput", "Law", "NumbaLaw"),
    "bl_smc": ("BoundaryLayerSMC",),
    "ctc": ("ComputedTorque",),
    "gains": ("GainSet", "bundled_gains", "bundled_gains_path", "load_gains"),
    "msmc": ("MSMC",),
    "observation": ("Observation",),
    "pid": ("PID", "WristPID"),
    "smc": ("SMC",),
    "st_smc": ("SuperTwistingSMC",),
}
_MODULE_OF = {name: module for module, names in _LAZY.items() for name in names}


def __getattr__(name: str) -> Any:
    """A public name's object, imported from its module on first use."""
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'trimule_mj.control' has no attribute {name!r}")
    return getattr(importlib.import_module(f"trimule_mj.control.{module}"), name)


__all__ = [
    "MSMC",
    "PID",
    "SMC",
    "BoundaryLayerSMC",
    "BuiltinLaw",
    "CompiledLaw",
    "ComputedTorque",
    "ControlOutput",
    "GainSet",
    "Law",
    "NumbaLaw",
    "Observation",
    "SuperTwistingSMC",
    "WristPID",
    "bundled_gains",
    "bundled_gains_path",
    "load_gains",
]
