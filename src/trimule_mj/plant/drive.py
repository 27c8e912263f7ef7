"""The drives between the controllers and the plant: ``ideal`` or a servo drive file.

The ideal drive is the plant of the paper's study: the motor torque acts on a rigid screw
within the tick that computed it, and the encoders return MuJoCo's exact joint angles and
rates. A servo drive (:class:`ServoDrive`, read from a TOML file such as the bundled
``drives/servo.toml``) adds what a real axis has and the laws never see:

- **screw compliance, semi-closed loop**: each motor rotor is a body of its own, coupled to
  its slide (or, on the wrist, to its hinge through the reducer) by a spring-damper, and the
  encoder reads the rotor (:func:`trimule_mj.plant.mjcf.build_mjcf`);
- **friction**: LuGre (Coulomb, Stribeck, viscous, continuous through zero velocity) on
  every motor shaft and wrist axis, as MuJoCo's own passive actuators;
- **the current loop**: a first-order lag of the torque command, the torque limits after it;
- **sampling as a drive does it**: the torque computed from tick k's encoder sample acts
  from tick k + 1, the encoder angles are counts, and the law's rates are the backward
  difference of the counts (:mod:`trimule_mj.sim.plant_side`).

Every magnitude, with its source, is in ``docs/specification.md`` (section 4.7).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

from trimule_mj.errors import InputError
from trimule_mj.tomlfile import Key, TomlReader, read_toml

DRIVES = ("ideal", "servo")
"""The drives by name: ``ideal`` (rigid, exact, no delay) and the bundled servo drive."""
CONTROL_PERIOD_S = 1.0e-3
"""The controllers' sampling period (s), which every physics timestep must divide."""
BITS_RANGE = (8, 32)
"""Encoder resolutions a drive file may give (bits per motor revolution; 0: exact)."""
STEPS_PER_PERIOD = 20
"""Fewest physics steps per period of the plant's fastest drive mode (the timestep check)."""


@dataclass(frozen=True)
class Friction:
    """LuGre friction of one kind of axis (motor side: N m, rad/s).

    The steady friction at a constant rate w is g(w) sgn(w) + viscous w, with
    g(w) = coulomb + (static - coulomb) exp(-(w / stribeck)^2); the bristles' stiffness
    sigma_0 = ``bristle`` makes it continuous through zero rate (a pre-sliding spring of
    deflection coulomb / sigma_0), and their damping sigma_1 is critical for the axis's
    inertia J: sigma_1 = 2 sqrt(sigma_0 J) (:meth:`bristle_damping`).
    """

    coulomb: float
    static: float
    stribeck: float
    viscous: float
    bristle: float

    def steady(self, rate: Any) -> Any:
        """The steady friction torque (N m) opposing a constant rate (rad/s), numpy-wise:
        -(g(w) sgn(w) + viscous w)."""
        import numpy as np

        w = np.asarray(rate, dtype=float)
        g = self.coulomb + (self.static - self.coulomb) * np.exp(-((w / self.stribeck) ** 2))
        return -(g * np.sign(w) + self.viscous * w)

    def bristle_damping(self, inertia: float) -> float:
        """sigma_1 (N m s/rad): critical damping of the bristle spring on ``inertia`` (kg m^2)."""
        return 2.0 * math.sqrt(self.bristle * inertia)


@dataclass(frozen=True)
class ServoDrive:
    """A servo drive of every axis (one drive file). Motor side for the screws (N m, rad of
    motor angle), output side for the wrist (N m, rad of the hinge).

    Attributes:
        name: the file's stem, for run names (``servo``).
        source: the file it was read from.
        physics_dt: the plant's timestep (s); it divides the control period.
        delay_ticks: 1: the torque computed at tick k acts from tick k + 1; 0: within tick k.
        bandwidth_hz: the current loop's bandwidth (Hz); 0: no lag.
        bits: encoder counts per motor revolution, 2^bits; 0: exact angles.
        velocity: "difference" (backward difference of the counts) or "exact" (MuJoCo's qvel).
        velocity_filter_hz: cut-off of a first-order low-pass on the difference (Hz); 0: none.
        screw_stiffness, screw_damping: the screw's axial spring (N/m) and damper (N s/m).
        wrist_gear: the wrist reducers' ratio (the encoder sits on the motor).
        wrist_stiffness, wrist_damping: the reducers' torsional spring (N m/rad) and damper
            (N m s/rad), at the output.
        friction: whether the axes have friction.
        screw_friction, wrist_friction: the LuGre parameters (:class:`Friction`).
    """

    name: str
    source: str
    physics_dt: float
    delay_ticks: int
    bandwidth_hz: float
    bits: int
    velocity: str
    velocity_filter_hz: float
    screw_stiffness: float
    screw_damping: float
    wrist_gear: float
    wrist_stiffness: float
    wrist_damping: float
    friction: bool
    screw_friction: Friction
    wrist_friction: Friction

    @property
    def steps_per_tick(self) -> int:
        """Physics steps per control tick."""
        return round(CONTROL_PERIOD_S / self.physics_dt)

    @property
    def current_time_constant(self) -> float:
        """The current loop's time constant 1 / (2 pi f) (s); 0 without a lag."""
        return 1.0 / (2.0 * math.pi * self.bandwidth_hz) if self.bandwidth_hz > 0 else 0.0

    def counts_per_rad(self) -> tuple[float, ...]:
        """Encoder counts per radian of each joint's reading (3 motors, C, A; 0: exact):
        2^bits / 2 pi on a motor, times the gear ratio on a wrist axis."""
        if self.bits == 0:
            return (0.0,) * 5
        per_rad = 2.0**self.bits / (2.0 * math.pi)
        return (per_rad,) * 3 + (per_rad * self.wrist_gear,) * 2

    def velocity_alpha(self) -> float:
        """The rate filter's coefficient per tick, 1 - exp(-2 pi f T) (0: no filter)."""
        f = self.velocity_filter_hz
        return 1.0 - math.exp(-2.0 * math.pi * f * CONTROL_PERIOD_S) if f > 0 else 0.0

    def with_changes(self, **changes: Any) -> ServoDrive:
        """A copy with some fields changed (an ablation's drive), checked like a file's."""
        drive = replace(self, **changes)
        _check_drive(drive)
        return drive


def _friction_keys(what: str) -> dict[str, Key]:
    return {
        "coulomb_N_m": Key("number", f"{what}: Coulomb friction torque", unit="N m"),
        "static_N_m": Key("number", f"{what}: static (breakaway) torque", unit="N m"),
        "stribeck_rad_per_s": Key("number", f"{what}: Stribeck rate", unit="rad/s", positive=True),
        "viscous_N_m_s_per_rad": Key("number", f"{what}: viscous friction", unit="N m s/rad"),
        "bristle_N_m_per_rad": Key(
            "number", f"{what}: LuGre bristle stiffness", unit="N m/rad", positive=True
        ),
    }


SCHEMA: dict[str, Key] = {
    "version": Key("integer", "drive file format version (1)", required=True, minimum=1),
    "base": Key(
        "string",
        'the drive this file changes: a bundled name ("servo") or a drive file, relative to '
        "this one; the file's own keys replace the base's",
    ),
    "timing": Key(
        "table",
        "the plant's timestep and the computation delay",
        required=True,
        fields={
            "physics_dt_s": Key("number", "physics timestep", unit="s", positive=True),
            "delay_ticks": Key("integer", "ticks between a sample and its torque (0 or 1)"),
        },
    ),
    "current_loop": Key(
        "table",
        "the torque (current) loop",
        required=True,
        fields={"bandwidth_hz": Key("number", "bandwidth (0: no lag)", unit="Hz")},
    ),
    "encoder": Key(
        "table",
        "the encoders and the rate estimate",
        required=True,
        fields={
            "bits": Key("integer", "counts per motor revolution 2^bits (0: exact)"),
            "velocity": Key(
                "choice", "the law's rates", default="difference", choices=("difference", "exact")
            ),
            "velocity_filter_hz": Key(
                "number", "low-pass on the rate estimate (0: none)", unit="Hz", default=0.0
            ),
        },
    ),
    "screw": Key(
        "table",
        "the ball screws' axial stiffness",
        required=True,
        fields={
            "stiffness_N_per_m": Key("number", "axial stiffness", unit="N/m", positive=True),
            "damping_N_s_per_m": Key("number", "axial damping", unit="N s/m"),
        },
    ),
    "wrist": Key(
        "table",
        "the wrist reducers",
        required=True,
        fields={
            "gear_ratio": Key("number", "reduction ratio", positive=True),
            "stiffness_N_m_per_rad": Key(
                "number", "torsional stiffness", unit="N m/rad", positive=True
            ),
            "damping_N_m_s_per_rad": Key("number", "torsional damping", unit="N m s/rad"),
        },
    ),
    "friction": Key(
        "table",
        "friction of the axes",
        required=True,
        fields={
            "enabled": Key("bool", "whether the axes have friction", default=True),
            "screw": Key("table", "each screw motor's shaft", fields=_friction_keys("screw")),
            "wrist": Key("table", "each wrist axis", fields=_friction_keys("wrist")),
        },
    ),
}
"""Every key of a drive file (docs/specification.md, section 4.7, says the same)."""

_REQUIRED = {
    "timing": ("physics_dt_s", "delay_ticks"),
    "current_loop": ("bandwidth_hz",),
    "encoder": ("bits",),
    "screw": ("stiffness_N_per_m", "damping_N_s_per_m"),
    "wrist": ("gear_ratio", "stiffness_N_m_per_rad", "damping_N_m_s_per_rad"),
}


def bundled_drive_path(name: str = "servo") -> Path:
    """The bundled drive file ``drives/<name>.toml`` (in the wheel, or the source tree)."""
    packaged = resources.files("trimule_mj") / "drives" / f"{name}.toml"
    if packaged.is_file():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[3] / "drives" / f"{name}.toml"


def load_drive(drive: str | os.PathLike[str] | ServoDrive | None) -> ServoDrive | None:
    """The drive a run names: None or "ideal" (None: the ideal drive), "servo" (the bundled
    file), a path to a drive file, or a :class:`ServoDrive` (returned as it is).

    Raises:
        InputError: an unknown name, a missing or unreadable file, or a bad key: the message
            is ``FILE: key = value: expected ...``.
    """
    if drive is None or isinstance(drive, ServoDrive):
        return drive
    text = os.fspath(drive)
    if text == "ideal":
        return None
    if text in DRIVES:
        path = bundled_drive_path(text)
    elif text.endswith(".toml"):
        path = Path(text)
    else:
        raise InputError(
            f"drive = {text!r}: expected one of {list(DRIVES)} or a drive file (FILE.toml)"
        )
    return parse_drive(read_drive_doc(path), str(path), path.stem)


def drive_argument(text: str) -> ServoDrive | None:
    """An argparse type, ``--drive``: "ideal" (None), "servo" or a drive file, loaded and
    checked while the command line is read (a bad file is refused before any work, with
    :func:`load_drive`'s message)."""
    import argparse

    try:
        return load_drive(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def drive_source_argument(text: str) -> str:
    """``--drive`` of a command that passes the drive on by name: the text itself, after the
    drive it names is loaded and checked (:func:`drive_argument`)."""
    drive_argument(text)
    return text


BASE_DEPTH = 8
"""The longest chain of ``base`` files a drive file may stand on (a loop is refused)."""


def read_drive_doc(path: Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """A drive file's TOML with its ``base`` chain merged in: the base's tables, key by key
    replaced by the file's own (``base`` itself dropped).

    Raises:
        InputError: an unreadable file, an unknown base, or a chain that loops or is longer
            than :data:`BASE_DEPTH`.
    """
    doc = read_toml(path, "drive file")
    base = doc.pop("base", None)
    if base is None:
        return doc
    r = TomlReader(str(path))
    if isinstance(base, str) and base in DRIVES[1:]:
        base_path = bundled_drive_path(base)
    elif isinstance(base, str) and base.endswith(".toml"):
        base_path = (path.parent / base).resolve()
    else:
        raise r.fail("base", base, f"expected one of {list(DRIVES[1:])} or a drive file FILE.toml")
    if base_path in seen or len(seen) >= BASE_DEPTH:
        raise r.fail("base", base, f"expected a chain of at most {BASE_DEPTH} files, no loop")
    return _merged(read_drive_doc(base_path, (*seen, path.resolve())), doc)


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``over``'s keys replacing its own, table by table."""
    out = dict(base)
    for key, value in over.items():
        both = isinstance(value, dict) and isinstance(base.get(key), dict)
        out[key] = _merged(base[key], value) if both else value
    return out


def parse_drive(doc: dict[str, Any], source: str, name: str = "servo") -> ServoDrive:
    """A drive file's parsed TOML, every key checked (:data:`SCHEMA`).

    Raises:
        InputError: ``SOURCE: key = value: expected ...`` for the first bad key, or the
            unknown or missing key named.
    """
    r = TomlReader(source)
    d = r.fields(doc, "", SCHEMA)
    if d["version"] != 1:
        raise r.fail("version", d["version"], "expected 1 (this package reads version 1)")
    for table, keys in _REQUIRED.items():
        for key in keys:
            if key not in d[table]:
                raise r.missing(f"{table}.{key}")
    t, c, e, s, w, f = (
        d[k] for k in ("timing", "current_loop", "encoder", "screw", "wrist", "friction")
    )
    frictions = {}
    for axis in ("screw", "wrist"):
        if f["enabled"] and axis not in f:
            raise r.missing(f"friction.{axis}", "or friction.enabled = false")
        values = f.get(axis, {})
        for key in _friction_keys(axis):
            if f["enabled"] and key not in values:
                raise r.missing(f"friction.{axis}.{key}")
        frictions[axis] = Friction(
            float(values.get("coulomb_N_m", 0.0)),
            float(values.get("static_N_m", 0.0)),
            float(values.get("stribeck_rad_per_s", 1.0)),
            float(values.get("viscous_N_m_s_per_rad", 0.0)),
            float(values.get("bristle_N_m_per_rad", 1.0)),
        )
    drive = ServoDrive(
        name=name,
        source=source,
        physics_dt=float(t["physics_dt_s"]),
        delay_ticks=int(t["delay_ticks"]),
        bandwidth_hz=float(c["bandwidth_hz"]),
        bits=int(e["bits"]),
        velocity=str(e["velocity"]),
        velocity_filter_hz=float(e["velocity_filter_hz"]),
        screw_stiffness=float(s["stiffness_N_per_m"]),
        screw_damping=float(s["damping_N_s_per_m"]),
        wrist_gear=float(w["gear_ratio"]),
        wrist_stiffness=float(w["stiffness_N_m_per_rad"]),
        wrist_damping=float(w["damping_N_m_s_per_rad"]),
        friction=bool(f["enabled"]),
        screw_friction=frictions["screw"],
        wrist_friction=frictions["wrist"],
    )
    _check_drive(drive, r)
    return drive


def _check_drive(drive: ServoDrive, r: TomlReader | None = None) -> None:
    """Every bound of a drive's values (the file's keys named in the message)."""
    r = r or TomlReader(drive.source or f"drive {drive.name}")
    ticks = CONTROL_PERIOD_S / drive.physics_dt
    if not (drive.physics_dt > 0 and abs(ticks - round(ticks)) < 1e-9 * ticks and ticks >= 1):
        raise r.fail(
            "timing.physics_dt_s",
            drive.physics_dt,
            f"expected a positive timestep that divides the {CONTROL_PERIOD_S} s control period",
        )
    if drive.delay_ticks not in (0, 1):
        raise r.fail("timing.delay_ticks", drive.delay_ticks, "expected 0 or 1")
    if not (drive.bandwidth_hz == 0 or 10.0 <= drive.bandwidth_hz <= 1.0e5):
        raise r.fail(
            "current_loop.bandwidth_hz", drive.bandwidth_hz, "expected 0 (no lag) or 10..1e5 Hz"
        )
    lo, hi = BITS_RANGE
    if not (drive.bits == 0 or lo <= drive.bits <= hi):
        raise r.fail("encoder.bits", drive.bits, f"expected 0 (exact) or {lo}..{hi}")
    nyquist = 0.5 / CONTROL_PERIOD_S
    if not (0 <= drive.velocity_filter_hz < nyquist):
        raise r.fail(
            "encoder.velocity_filter_hz",
            drive.velocity_filter_hz,
            f"expected 0 (none) or a cut-off below the {nyquist:g} Hz Nyquist rate",
        )
    if not drive.screw_stiffness > 0:
        raise r.fail("screw.stiffness_N_per_m", drive.screw_stiffness, "expected > 0")
    if not drive.screw_damping >= 0:
        raise r.fail("screw.damping_N_s_per_m", drive.screw_damping, "expected >= 0")
    if not drive.wrist_gear >= 1:
        raise r.fail("wrist.gear_ratio", drive.wrist_gear, "expected >= 1")
    if not drive.wrist_stiffness > 0:
        raise r.fail("wrist.stiffness_N_m_per_rad", drive.wrist_stiffness, "expected > 0")
    if not drive.wrist_damping >= 0:
        raise r.fail("wrist.damping_N_m_s_per_rad", drive.wrist_damping, "expected >= 0")
    if drive.friction:
        for axis, fr in (("screw", drive.screw_friction), ("wrist", drive.wrist_friction)):
            key = f"friction.{axis}"
            if not fr.coulomb >= 0:
                raise r.fail(f"{key}.coulomb_N_m", fr.coulomb, "expected >= 0")
            if not fr.static >= fr.coulomb:
                raise r.fail(
                    f"{key}.static_N_m", fr.static, f"expected >= coulomb_N_m ({fr.coulomb})"
                )
            if not fr.stribeck > 0:
                raise r.fail(f"{key}.stribeck_rad_per_s", fr.stribeck, "expected > 0")
            if not fr.viscous >= 0:
                raise r.fail(f"{key}.viscous_N_m_s_per_rad", fr.viscous, "expected >= 0")
            if not fr.bristle > 0:
                raise r.fail(f"{key}.bristle_N_m_per_rad", fr.bristle, "expected > 0")


def axial_modes(drive: ServoDrive, params: Any, r_A: Any = None) -> Any:
    """The screws' axial modes (Hz, ascending) by the two-mass model at platform position
    ``r_A`` (m; default the workspace centre, the home wrist): the rotors' reflected mass
    m1 = (2 pi / p)^2 I_m against the slide-side mass matrix M_q = s^2 M_J - m1 I of the
    analytic model; the equal rotors split the six degrees of freedom into three two-mass
    systems along M_q's eigenvectors, f_j = sqrt(k (m1 + l_j) / (m1 l_j)) / 2 pi
    (docs/specification.md, section 4.7)."""
    import numpy as np

    from trimule_mj.model import dynamics as dyn

    r_A = params.workspace_centre if r_A is None else r_A
    theta_c, theta_a = params.home_wrist
    M_J = dyn.joint_space_terms_at(r_A, np.zeros(3), theta_c, theta_a, "exact", params).M_J
    m1 = params.reflected_rotor_mass
    lam = np.linalg.eigvalsh(M_J * params.screw_ratio**2 - m1 * np.eye(3))
    k = drive.screw_stiffness
    return np.sort(np.sqrt(k * (m1 + lam) / (m1 * lam)) / (2.0 * math.pi))


def check_timestep(drive: ServoDrive, params: Any) -> None:
    """The drive's timestep resolves its fastest axial mode (:func:`axial_modes`) with at
    least :data:`STEPS_PER_PERIOD` steps per period.

    Raises:
        InputError: ``FILE: timing.physics_dt_s = h: expected at most ...``, naming the mode.
    """
    fastest = float(axial_modes(drive, params)[-1])
    largest = 1.0 / (STEPS_PER_PERIOD * fastest)
    if drive.physics_dt > largest * (1 + 1e-12):
        raise TomlReader(drive.source or f"drive {drive.name}").fail(
            "timing.physics_dt_s",
            drive.physics_dt,
            f"expected at most {largest:.3g} s: {STEPS_PER_PERIOD} steps per period of the "
            f"screws' fastest axial mode, {fastest:.0f} Hz at the workspace centre",
        )


def drive_label(drive: str | os.PathLike[str]) -> str:
    """How run names, the report and a study's table name a drive given as
    :func:`load_drive` takes it: "ideal", a bundled drive's name, or a drive file's stem."""
    text = os.fspath(drive)
    return text if text in DRIVES else Path(text).stem
