"""Controllers of the three active motors (PID, SMC, MSMC) and the wrist PID, and their gains."""

from __future__ import annotations

from trimule_mj.control.base import ActiveController, ControlOutput
from trimule_mj.control.gains import GainSet, bundled_gains_path, load_gains
from trimule_mj.control.msmc import MSMC
from trimule_mj.control.pid import PID, WristPID
from trimule_mj.control.smc import SMC

__all__ = [
    "MSMC",
    "PID",
    "SMC",
    "ActiveController",
    "ControlOutput",
    "GainSet",
    "WristPID",
    "bundled_gains_path",
    "load_gains",
]
