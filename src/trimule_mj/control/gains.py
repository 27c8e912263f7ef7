"""Gain files: versioned TOML under ``controllers/``, validated before any run starts.

Format (units in the keys' comments of each bundled file)::

    version = 1                 # format version of this file
    controller = "msmc"         # pid | smc | msmc | ctc | bl_smc | st_smc
    [active]                    # the three active motors, motor-angle coordinates
    C = [c1, c2, c3]            # smc, msmc: sliding-surface slope (1/s)
    k = [k1, k2, k3]            # smc, msmc: exponential reaching gain (1/s)
    epsilon = [...]             # smc: fixed switching gain (rad/s^2)
    h = [...]                   # msmc: eq. (52) gain (rad/s^2)
    delta = [...]               # msmc: eq. (52) decay (s/rad)
    kp = [...]; ki = [...]; kd = [...]; integral_limit_Nm = 20.0    # pid
    kp = [...] (1/s^2); kd = [...] (1/s)                            # ctc
    C, k, epsilon as smc; phi = [...] (rad/s)                        # bl_smc
    C, k as smc; k1 = [...] (rad^0.5/s^1.5); k2 = [...] (rad/s^3)    # st_smc
    [wrist]                     # theta_C, theta_A: PID under every controller
    kp = [.., ..]; ki = [.., ..]; kd = [.., ..]; integral_limit_Nm = 50.0
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.control.base import CompiledLaw
from trimule_mj.control.bl_smc import BoundaryLayerSMC
from trimule_mj.control.ctc import ComputedTorque
from trimule_mj.control.msmc import MSMC
from trimule_mj.control.pid import PID, WristPID
from trimule_mj.control.smc import SMC
from trimule_mj.control.st_smc import SuperTwistingSMC
from trimule_mj.errors import InputError

FORMAT_VERSION = 1

# Per law: key -> (length, strictly positive?). Non-strict keys must be >= 0.
_ACTIVE_KEYS: dict[str, dict[str, tuple[int, bool]]] = {
    "pid": {"kp": (3, True), "ki": (3, False), "kd": (3, True), "integral_limit_Nm": (0, True)},
    "smc": {"C": (3, True), "k": (3, True), "epsilon": (3, True)},
    "msmc": {"C": (3, True), "k": (3, True), "h": (3, True), "delta": (3, True)},
    "ctc": {"kp": (3, True), "kd": (3, True)},
    "bl_smc": {"C": (3, True), "k": (3, True), "epsilon": (3, True), "phi": (3, True)},
    "st_smc": {"C": (3, True), "k": (3, True), "k1": (3, True), "k2": (3, True)},
}
_WRIST_KEYS = {"kp": (2, True), "ki": (2, False), "kd": (2, True), "integral_limit_Nm": (0, True)}


def repo_gains_dir() -> Path:
    """``controllers/`` of the source tree."""
    return Path(__file__).resolve().parents[3] / "controllers"


def bundled_gains_path(controller: str) -> Path:
    """The bundled gain file of a law (:data:`trimule_mj.names.LAWS`)."""
    if controller not in _ACTIVE_KEYS:
        raise InputError(f"unknown controller {controller!r}; expected one of {list(_ACTIVE_KEYS)}")
    from importlib import resources

    packaged = resources.files("trimule_mj") / "gains" / f"{controller}.toml"
    if packaged.is_file():
        return Path(str(packaged))
    return repo_gains_dir() / f"{controller}.toml"


@dataclass(frozen=True)
class GainSet:
    """Validated gains of one controller and of the wrist PID.

    Attributes:
        controller: one of :data:`trimule_mj.names.LAWS`.
        active: the active-motor gains by key (arrays or floats).
        wrist: the wrist PID gains by key.
        source: where they were read from.
        version: the file's format version.
    """

    controller: str
    active: dict[str, Any]
    wrist: dict[str, Any]
    source: str
    version: int = FORMAT_VERSION

    def build(self) -> tuple[CompiledLaw, WristPID]:
        """Fresh law objects (no state shared between runs)."""
        a, w = self.active, self.wrist
        laws = {
            "pid": lambda: PID(a["kp"], a["ki"], a["kd"], a["integral_limit_Nm"]),
            "smc": lambda: SMC(a["C"], a["k"], a["epsilon"]),
            "msmc": lambda: MSMC(a["C"], a["k"], a["h"], a["delta"]),
            "ctc": lambda: ComputedTorque(a["kp"], a["kd"]),
            "bl_smc": lambda: BoundaryLayerSMC(a["C"], a["k"], a["epsilon"], a["phi"]),
            "st_smc": lambda: SuperTwistingSMC(a["C"], a["k"], a["k1"], a["k2"]),
        }
        law: CompiledLaw = laws[self.controller]()
        return law, WristPID(w["kp"], w["ki"], w["kd"], w["integral_limit_Nm"])

    def with_active(self, **overrides: Any) -> GainSet:
        """A copy with some active gains replaced, validated again."""
        data = {
            "version": self.version,
            "controller": self.controller,
            "active": {**plain_table(self.active), **overrides},
            "wrist": plain_table(self.wrist),
        }
        return parse_gains(data, f"{self.source} with overrides {sorted(overrides)}")


def plain_table(d: dict[str, Any]) -> dict[str, Any]:
    """A gain table with arrays turned into lists (for TOML, JSON and reports)."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


def _check_table(
    table: Any, spec: dict[str, tuple[int, bool]], where: str, src: str
) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise InputError(f"{src}: [{where}] must be a table, got {table!r}")
    unknown = sorted(set(table) - set(spec))
    if unknown:
        raise InputError(f"{src}: unknown key {where}.{unknown[0]} (expected {sorted(spec)})")
    out: dict[str, Any] = {}
    for key, (length, strict) in spec.items():
        name = f"{where}.{key}"
        if key not in table:
            raise InputError(f"{src}: missing key {name}")
        value = table[key]
        values = value if length else [value]
        if length and (not isinstance(value, list) or len(value) != length):
            raise InputError(f"{src}: {name} must be a list of {length} numbers, got {value!r}")
        for x in values:
            if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                raise InputError(f"{src}: {name} must hold finite numbers, got {value!r}")
            if (strict and x <= 0) or x < 0:
                need = "positive" if strict else "non-negative"
                raise InputError(f"{src}: {name} must be {need}, got {value!r}")
        out[key] = np.array(value, dtype=float) if length else float(value)
    return out


def parse_gains(data: dict[str, Any], source: str) -> GainSet:
    """Validate a parsed gain document (see the module docstring).

    Raises:
        InputError: naming the key and the value of the first problem found.
    """
    unknown = sorted(set(data) - {"version", "controller", "active", "wrist"})
    if unknown:
        raise InputError(f"{source}: unknown key {unknown[0]}")
    for key in ("version", "controller", "active", "wrist"):
        if key not in data:
            raise InputError(f"{source}: missing key {key}")
    if data["version"] != FORMAT_VERSION:
        raise InputError(
            f"{source}: version = {data['version']!r} is not supported (expected {FORMAT_VERSION})"
        )
    controller = data["controller"]
    if controller not in _ACTIVE_KEYS:
        raise InputError(
            f"{source}: controller = {controller!r} is not one of {list(_ACTIVE_KEYS)}"
        )
    active = _check_table(data["active"], _ACTIVE_KEYS[controller], "active", source)
    wrist = _check_table(data["wrist"], _WRIST_KEYS, "wrist", source)
    return GainSet(controller, active, wrist, source, data["version"])


def load_gains(path: str | Path, controller: str | None = None) -> GainSet:
    """Read and validate a gain file; if ``controller`` is given the file must be for it.

    Raises:
        InputError: unreadable file, bad TOML, or a missing / non-positive / wrong-length gain.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"gain file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read gain file {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    gains = parse_gains(data, str(path))
    if controller is not None and gains.controller != controller:
        raise InputError(
            f"{path}: controller = {gains.controller!r} but {controller!r} was asked for"
        )
    return gains
