"""Control laws of the three active motors (the paper's and the baselines), the wrist PID,
the law interface a user's law implements, and the gain files."""

from __future__ import annotations

from trimule_mj.control.base import CompiledLaw, ControlOutput, Law, NumbaLaw
from trimule_mj.control.bl_smc import BoundaryLayerSMC
from trimule_mj.control.ctc import ComputedTorque
from trimule_mj.control.gains import GainSet, bundled_gains_path, load_gains
from trimule_mj.control.msmc import MSMC
from trimule_mj.control.observation import Observation
from trimule_mj.control.pid import PID, WristPID
from trimule_mj.control.smc import SMC
from trimule_mj.control.st_smc import SuperTwistingSMC

__all__ = [
    "MSMC",
    "PID",
    "SMC",
    "BoundaryLayerSMC",
    "CompiledLaw",
    "ComputedTorque",
    "ControlOutput",
    "GainSet",
    "Law",
    "NumbaLaw",
    "Observation",
    "SuperTwistingSMC",
    "WristPID",
    "bundled_gains_path",
    "load_gains",
]
