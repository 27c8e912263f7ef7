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
from collections.abc import Sequence
from dataclasses import make_dataclass, replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from trimule_mj.errors import InputError
from trimule_mj.plant.drive_params import (
    BITS_RANGE,
    COMMAND_MODES,
    CONTROL_PERIOD_S,
    FRICTION_AXES,
    FRICTION_PARAMS,
    PARAMS,
    TABLES,
    DriveParam,
)
from trimule_mj.tomlfile import Key, TomlReader, read_toml

__all__ = [
    "BASE_DEPTH",
    "BITS_RANGE",
    "CONTROL_PERIOD_S",
    "DRIVES",
    "SCHEMA",
    "STEPS_PER_PERIOD",
    "Friction",
    "ServoDrive",
    "axial_modes",
    "check_command",
    "bundled_drive_path",
    "check_timestep",
    "drive_label",
    "load_drive",
    "parse_drive",
    "plant_side_values",
    "read_drive_doc",
    "torque_limits",
]

DRIVES = ("ideal", "servo")
"""The drives by name: ``ideal`` (rigid, exact, no delay) and the bundled servo drive."""
STEPS_PER_PERIOD = 20
"""Fewest physics steps per period of the plant's fastest drive mode (the timestep check)."""


def _attributes(params: tuple[DriveParam, ...]) -> str:
    return "\n".join(
        f"    {p.field}: {p.doc}" + (f" ({p.unit})" if p.unit else "") + "." for p in params
    )


class _FrictionMethods:
    """What a :class:`Friction` computes from its fields."""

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


_FRICTION_DOC = f"""LuGre friction of one kind of axis (motor side: N m, rad/s).

The steady friction at a constant rate w is g(w) sgn(w) + viscous w, with
g(w) = coulomb + (static - coulomb) exp(-(w / stribeck)^2); the bristles' stiffness
sigma_0 = ``bristle`` makes it continuous through zero rate (a pre-sliding spring of
deflection coulomb / sigma_0), and their damping sigma_1 is critical for the axis's
inertia J: sigma_1 = 2 sqrt(sigma_0 J) (:meth:`bristle_damping`). Its fields are
:data:`~trimule_mj.plant.drive_params.FRICTION_PARAMS`'s.

Attributes:
{_attributes(FRICTION_PARAMS)}
"""


class _DriveMethods:
    """What a :class:`ServoDrive` computes from its fields."""

    name: str
    source: str
    physics_dt: float
    bits: int
    wrist_gear: float
    bandwidth_hz: float
    velocity_filter_hz: float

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

    def motor_values(self, quantity: str) -> tuple[float, ...]:
        """The motors' ``quantity`` ("rated_torque", "peak_torque" or "max_speed") for the five
        drives (3 screw motors, C, A) where the actuators act: at a screw motor's shaft (N m,
        rad/s), at a wrist reducer's output (the motor's torque times the gear ratio, its
        speed divided by it)."""
        screw, wrist = getattr(self, f"screw_{quantity}"), getattr(self, f"wrist_{quantity}")
        g = self.wrist_gear if quantity == "max_speed" else 1.0 / self.wrist_gear
        return (float(screw),) * 3 + (float(wrist) / g,) * 2

    def with_changes(self, **changes: Any) -> ServoDrive:
        """A copy with some fields changed (an ablation's drive), checked like a file's."""
        drive = cast("ServoDrive", replace(self, **changes))  # type: ignore[type-var]
        _check_drive(drive)
        return drive


_DRIVE_DOC = f"""A servo drive of every axis (one drive file). Motor side for the screws (N m,
rad of motor angle), output side for the wrist (N m, rad of the hinge). Its fields are
:data:`~trimule_mj.plant.drive_params.PARAMS`'s, declared once there with their keys, bounds
and where they act.

Attributes:
    name: the file's stem, for run names (``servo``).
    source: the file it was read from.
{_attributes(PARAMS)}
    screw_friction, wrist_friction: the LuGre parameters (:class:`Friction`).
"""

if TYPE_CHECKING:

    class Friction(_FrictionMethods):
        def __init__(self, **fields: Any) -> None: ...

    class ServoDrive(_DriveMethods):
        screw_friction: Friction
        wrist_friction: Friction

        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, field: str) -> Any: ...

else:
    # The dataclasses' fields are the declarations' (frozen: hashable, comparable, picklable
    # by name from this module).
    Friction = make_dataclass(
        "Friction",
        [(p.field, p.type) for p in FRICTION_PARAMS],
        bases=(_FrictionMethods,),
        frozen=True,
        namespace={"__doc__": _FRICTION_DOC, "__module__": __name__},
    )
    ServoDrive = make_dataclass(
        "ServoDrive",
        [
            ("name", str),
            ("source", str),
            *[(p.field, p.type) for p in PARAMS],
            *[(f"{axis}_friction", Friction) for axis in FRICTION_AXES],
        ],
        bases=(_DriveMethods,),
        frozen=True,
        namespace={"__doc__": _DRIVE_DOC, "__module__": __name__},
    )


def _key(p: DriveParam) -> Key:
    """A parameter's :class:`Key`: required unless it has a default; a positive bound is
    checked as the file is read (the rest by :func:`_check_drive`)."""
    low = p.bound.low
    minimum = 0 if p.bound.zero or not math.isfinite(low) else int(low)
    return Key(
        p.kind,
        p.doc,
        required=p.default is None,
        default=p.default,
        unit=p.unit,
        positive=p.bound.positive,
        minimum=minimum if p.kind == "integer" else None,
        choices=p.choices,
    )


def _schema() -> dict[str, Key]:
    tables: dict[str, dict[str, Key]] = {table: {} for table in TABLES}
    for p in PARAMS:
        tables[p.table][p.name] = _key(p)
    friction = {p.key: _key(p) for p in FRICTION_PARAMS}
    for axis, doc in FRICTION_AXES.items():
        # Required only while friction is enabled: parse_drive checks that, so a file that
        # turns friction off may keep a partial table.
        fields = {
            name: replace(key, doc=f"{axis}: {key.doc}", required=False)
            for name, key in friction.items()
        }
        tables["friction"][axis] = Key("table", doc, fields=fields)
    schema = {
        "version": Key("integer", "drive file format version (1)", required=True, minimum=1),
        "base": Key(
            "string",
            'the drive this file changes: a bundled name ("servo") or a drive file, relative '
            "to this one; the file's own keys replace the base's",
        ),
    }
    for table, doc in TABLES.items():
        required = any(p.default is None for p in PARAMS if p.table == table)
        schema[table] = Key("table", doc, required=required, fields=tables[table])
    return schema


SCHEMA: dict[str, Key] = _schema()
"""Every key of a drive file, derived from :data:`~trimule_mj.plant.drive_params.PARAMS`
(docs/specification.md, section 4.7, says the same)."""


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
    """A drive file's parsed TOML, every key checked (:data:`SCHEMA`, and each parameter's
    bound).

    Raises:
        InputError: ``SOURCE: key = value: expected ...`` for the first bad key, or the
            unknown or missing key named.
    """
    r = TomlReader(source)
    d = r.fields(doc, "", SCHEMA)
    if d["version"] != 1:
        raise r.fail("version", d["version"], "expected 1 (this package reads version 1)")
    values = {p.field: p.type(d.get(p.table, {}).get(p.name, p.default)) for p in PARAMS}
    f = d.get("friction", {})
    for axis in FRICTION_AXES:
        if values["friction"] and axis not in f:
            raise r.missing(f"friction.{axis}", "or friction.enabled = false")
        given = f.get(axis, {})
        for p in FRICTION_PARAMS:
            if values["friction"] and p.key not in given:
                raise r.missing(f"friction.{axis}.{p.key}")
        fields = {p.field: p.type(given.get(p.key, p.ideal)) for p in FRICTION_PARAMS}
        values[f"{axis}_friction"] = Friction(**fields)
    drive = ServoDrive(name=name, source=source, **values)
    _check_drive(drive, r)
    return drive


def _check_drive(drive: ServoDrive, r: TomlReader | None = None) -> None:
    """Every bound of a drive's values, as its parameters declare them (the file's keys named
    in the message)."""
    r = r or TomlReader(drive.source or f"drive {drive.name}")
    _check_record(r, PARAMS, drive)
    if drive.friction:
        for axis in FRICTION_AXES:
            _check_record(
                r, FRICTION_PARAMS, getattr(drive, f"{axis}_friction"), f"friction.{axis}."
            )


def _check_record(
    r: TomlReader, params: Sequence[DriveParam], record: Any, prefix: str = ""
) -> None:
    """Every bound of ``params`` on ``record``'s fields (a drive or one axis's friction); the
    message names the file's key, ``prefix`` + the parameter's."""
    values = {p.field: getattr(record, p.field) for p in params}
    for p in params:
        problem = p.problem(values[p.field], values)
        if problem:
            raise r.fail(prefix + p.key, values[p.field], problem)


_IDEAL = ServoDrive(
    name="ideal",
    source="",
    **{p.field: p.ideal for p in PARAMS},
    **{
        f"{axis}_friction": Friction(**{p.field: p.ideal for p in FRICTION_PARAMS})
        for axis in FRICTION_AXES
    },
)
"""Every parameter at its ideal value: what the ideal drive (None) packs into the plant side."""


def plant_side_values(drive: ServoDrive | None, layout: str) -> dict[str, Any]:
    """What ``drive`` packs into the plant side's buffer ``layout`` (``"icfg"`` or
    ``"consts"``): each parameter's declared slot (:class:`~.drive_params.Acts`) by name. The
    ideal drive (None) packs every parameter's ideal value, at which the plant kernels'
    arithmetic is the ideal drive's."""
    d = _IDEAL if drive is None else drive
    return {
        p.acts.slot.name: getattr(d, p.field) if p.acts.value is None else p.acts.value(d)
        for p in PARAMS
        if p.acts is not None and p.acts.layout == layout
    }


def torque_limits(drive: ServoDrive | None, params: Any) -> tuple[float, ...]:
    """The five drives' torque limits (N m; 3 screw motors, then C and A at the wrist's output):
    a servo drive's motors' peak torque (:meth:`ServoDrive.motor_values`), the ideal drive's
    ``params.motor_torque_limit`` and ``params.wrist_torque_limit`` (the paper's drive has no
    motor table; docs/specification.md, section 4.7)."""
    if drive is None:
        return (params.motor_torque_limit,) * 3 + (params.wrist_torque_limit,) * 2
    return drive.motor_values("peak_torque")


def check_command(drive: ServoDrive | None, command: object, law: str) -> bool:
    """Whether ``law``, which commands ``command`` (``"torque"`` or ``"velocity"``,
    :data:`~trimule_mj.plant.drive_params.COMMAND_MODES`), drives through the velocity loop of
    ``drive``: True for a velocity law on a drive whose ``velocity_loop.mode`` is
    ``"velocity"``; False for a torque law, and for a velocity law on the ideal drive (which
    takes torque only: the law closes its velocity loop itself, at the tick).

    Raises:
        InputError: an unknown command, or a velocity law on a servo drive that takes torque
            only (``velocity_loop.mode = "torque"``).
    """
    if command not in COMMAND_MODES:
        raise InputError(
            f"law {law!r}: command = {command!r}: expected one of {list(COMMAND_MODES)}"
        )
    if command == "torque" or drive is None:
        return False
    if drive.command_mode != "velocity":
        raise TomlReader(drive.source or f"drive {drive.name}").fail(
            "velocity_loop.mode",
            drive.command_mode,
            f"expected 'velocity': law {law!r} commands velocity, and this drive takes torque only",
        )
    return True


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
