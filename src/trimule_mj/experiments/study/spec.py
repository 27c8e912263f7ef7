"""Study specs: the TOML format's validation and the expansion into points."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.names import DISTURBANCES, LAWS, PLANTS, VARIANTS
from trimule_mj.tomlfile import INT64_MAX, TomlReader, is_number, read_toml

FORMAT_VERSION = 1
"""Version of the study directory layout (``study.json``)."""
UNCERTAINTY_KINDS = (
    "mass_scale", "inertia_scale", "com_offset_m", "pitch_scale", "motor_damping",
)  # fmt: skip
"""The uncertainty dimensions, in the order samples are drawn and columns are written."""
PER_PART_KINDS = ("mass_scale", "inertia_scale", "com_offset_m")
PLANT_MODEL_KINDS = ("motor_damping",)
"""Kinds that change the plant's MuJoCo model, not its parameters: they stand alone."""
NO_COM_OFFSET = ("platform",)
"""Parts whose centre of mass cannot be offset (``parts = ["all"]`` skips them)."""
MAX_POINTS = 100_000
"""Largest study accepted (a guard against a grid that explodes combinatorially)."""
TIME_COLUMNS = ("wall_time_s", "realtime_factor", "stepping_wall_s", "setup_wall_s",
                "startup_s")
"""Metric columns that measure wall time: they differ between two runs of the same point."""
MOTOR_SUFFIXES = ("1", "2", "3")
WRIST_SUFFIXES = ("C", "A")
_TOP_KEYS = ("name", "controllers", "law", "disturbances", "seeds", "duration_s", "variant",
             "plant", "uncertainty", "gains")  # fmt: skip
METRIC_COLUMNS = (
    "rmse_rad.1", "rmse_rad.2", "rmse_rad.3", "rmse_rad_all",
    "max_abs_err_rad.1", "max_abs_err_rad.2", "max_abs_err_rad.3",
    "wrist_rmse_rad.C", "wrist_rmse_rad.A",
    "chattering.1", "chattering.2", "chattering.3",
    "loop_closure_max_m", "sim_time_s", "wall_time_s", "realtime_factor", "stepping_wall_s",
    "setup_wall_s", "startup_s",
)  # fmt: skip
"""The metrics of metrics.json flattened (lists get a motor or wrist suffix)."""
METRIC_SKIP = ("controller", "disturbance", "seed", "variant", "plant")
"""Keys of metrics.json that repeat the point's own columns."""
POINT_KEYS = ("id", "controller", "disturbance", "seed", "sample", "variant", "plant", "duration_s")
_NAME_RE = re.compile(r"^[A-Za-z0-9_.-]+$")

# ----------------------------------------------------------------------------- the spec


@dataclass(frozen=True)
class Dimension:
    """One uncertainty dimension: a quantity of one part (or the screw pitch), and its range."""

    kind: str
    part: str | None
    low: float
    high: float

    @property
    def column(self) -> str:
        """Its table column, e.g. ``mass_scale.osc`` or ``pitch_scale``."""
        return self.kind if self.part is None else f"{self.kind}.{self.part}"

    spacing: str = "linear"
    """Grid mode: "linear" (np.linspace) or "log" (np.geomspace, low > 0)."""
    with_zero: bool = False
    """Grid mode: the axis also holds 0 first (the undisturbed plant, a reference level)."""

    def axis(self, levels: int) -> list[float]:
        """The grid values of this dimension for ``levels`` levels (its units)."""
        if levels == 1:
            values = [0.5 * (self.low + self.high)]
        elif self.spacing == "log":
            values = np.geomspace(self.low, self.high, levels).tolist()
        else:
            values = np.linspace(self.low, self.high, levels).tolist()
        return ([0.0] if self.with_zero else []) + [float(v) for v in values]


@dataclass(frozen=True)
class StudySpec:
    """A validated study (see ``docs/studies.md``); build it with :func:`load_study`.

    Attributes:
        name: the study's name (letters, digits, ``_.-``).
        controllers, disturbances, seeds: the sweep (run seeds draw the disturbance noise);
            controllers are built-in law names, then the spec's user laws by their ``law``
            strings.
        duration_s: simulated time of each run (s); the whole path when the spec omits it.
        variant: analytic model variant of the controllers.
        mode: "none" (no [uncertainty]: the nominal plant), "random" or "grid".
        samples: random mode: number of plants drawn; grid mode: levels ** dimensions.
        sample_seed: random mode: seed of numpy's default_rng drawing the plants.
        levels: grid mode: values per dimension (np.linspace over its range).
        dimensions: the uncertainty dimensions, in drawing order.
        gains: per controller, active-gain overrides (key -> list of 3 or a number).
        source: where the spec was read from (for messages).
        laws: user laws: their ``law`` string (as in the spec) -> "ABSOLUTE/FILE.py:NAME".
        plant: the simulated plant's kind (:data:`trimule_mj.names.PLANTS`).
    """

    name: str
    controllers: tuple[str, ...]
    disturbances: tuple[str, ...]
    seeds: tuple[int, ...]
    duration_s: float
    variant: str
    mode: str
    samples: int
    sample_seed: int | None
    levels: int | None
    dimensions: tuple[Dimension, ...]
    gains: Mapping[str, Mapping[str, Any]]
    source: str = ""
    laws: Mapping[str, str] = field(default_factory=dict)
    plant: str = "nominal"

    def canonical(self) -> dict[str, Any]:
        """The normalised spec as plain data (every default filled in); hashed by :meth:`hash`."""
        return {
            "name": self.name,
            "controllers": list(self.controllers),
            "disturbances": list(self.disturbances),
            "seeds": list(self.seeds),
            "duration_s": self.duration_s,
            "variant": self.variant,
            "uncertainty": {
                "mode": self.mode,
                "samples": self.samples,
                "seed": self.sample_seed,
                "levels": self.levels,
                "dimensions": [[d.kind, d.part, d.low, d.high]
                               + ([d.spacing, d.with_zero] if d.kind in PLANT_MODEL_KINDS else [])
                               for d in self.dimensions],  # fmt: skip
            },
            "gains": {c: dict(g) for c, g in sorted(self.gains.items())},
            # Only what differs from the defaults, so that older specs keep their hash.
            **({"laws": dict(self.laws)} if self.laws else {}),
            **({"plant": self.plant} if self.plant != "nominal" else {}),
        }

    def hash(self) -> str:
        """A short hash of :meth:`canonical` (what a study directory is bound to)."""
        return _digest(self.canonical(), 16)

    @property
    def n_points(self) -> int:
        return len(self.controllers) * len(self.disturbances) * len(self.seeds) * self.samples


def _digest(obj: Any, length: int) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _part_names() -> tuple[str, ...]:
    from trimule_mj.parameters import PART_NAMES

    return tuple(PART_NAMES)


def parse_study(data: Mapping[str, Any], source: str = "<study>") -> StudySpec:
    """Validate a parsed study document (see ``docs/studies.md``) before any run.

    Raises:
        InputError: naming the key and the value of the first problem found.
    """
    from trimule_mj.path.motion import s_path
    from trimule_mj.sim.metrics import CONTROL_DT

    r = TomlReader(source)
    r.table(dict(data), "", _TOP_KEYS, ("name", "controllers", "disturbances", "seeds"))
    name = data["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise r.fail("name", name, "expected a non-empty string of letters, digits, '_', '.', '-'")
    controllers = r.names(data["controllers"], "controllers", LAWS)
    laws = _parse_laws(r, data.get("law"), source)
    controllers = (*controllers, *laws)
    plant = data.get("plant", "nominal")
    if plant not in PLANTS:
        raise r.fail("plant", plant, f"expected one of {list(PLANTS)}")
    disturbances = r.names(data["disturbances"], "disturbances", tuple(DISTURBANCES))
    seeds = _parse_seeds(r, data["seeds"])

    path_duration = float(s_path().duration)
    if "duration_s" in data:
        duration = data["duration_s"]
        if not is_number(duration) or duration <= 0:
            raise r.fail("duration_s", duration, "expected a positive number of seconds")
        if duration < CONTROL_DT:
            raise r.fail("duration_s", duration,
                         f"expected at least one control tick ({CONTROL_DT} s)")  # fmt: skip
        if duration > path_duration:
            raise r.fail("duration_s", duration, f"exceeds the S path's {path_duration} s")
        duration = float(duration)
    else:
        duration = path_duration
    variant = data.get("variant", "exact")
    if variant not in VARIANTS:
        raise r.fail("variant", variant, f"expected one of {list(VARIANTS)}")

    mode, samples, sample_seed, levels, dims = _parse_uncertainty(r, data.get("uncertainty"))
    if plant != "nominal" and any(d.kind in PLANT_MODEL_KINDS for d in dims):
        raise r.fail("plant", plant, "expected \"nominal\" with uncertainty.motor_damping "
                     "(the damping is added to the nominal plant's model)")  # fmt: skip
    gains = _parse_gains(r, data.get("gains", {}), controllers)
    spec = StudySpec(name, controllers, disturbances, seeds, duration, variant, mode, samples,
                     sample_seed, levels, dims, gains, source, laws, plant)  # fmt: skip
    if spec.n_points > MAX_POINTS:
        raise InputError(
            f"{source}: the study has {spec.n_points} points ({len(controllers)} controllers x "
            f"{len(disturbances)} disturbances x {len(seeds)} seeds x {samples} samples), more "
            f"than {MAX_POINTS}; lower uncertainty.levels or uncertainty.samples"
        )
    return spec


def _parse_laws(r: TomlReader, value: Any, source: str) -> dict[str, str]:
    """``law = "FILE.py:NAME"`` (or a list of them), FILE relative to the spec's folder: each
    is loaded here once, so that a missing file or name stops the study before any run."""
    from trimule_mj.control.user import load_user_law

    if value is None:
        return {}
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(x, str) for x in items):
        raise r.fail("law", value, 'expected "FILE.py:NAME" or a list of them')
    base = Path(source).parent if source and not source.startswith("<") else Path.cwd()
    laws: dict[str, str] = {}
    for item in items:
        file, sep, name = item.rpartition(":")
        if not sep or not file or not name:
            raise r.fail("law", item, 'expected "FILE.py:NAME"')
        resolved = f"{(base / file).resolve()}:{name}"
        try:
            load_user_law(resolved)
        except InputError as exc:
            raise r.fail("law", item, f"cannot be loaded: {exc}") from None
        if item in laws or item in LAWS:
            raise r.fail("law", item, "expected a name not already in the study")
        laws[item] = resolved
    return laws


def _parse_seeds(r: TomlReader, value: Any) -> tuple[int, ...]:
    if isinstance(value, dict):
        r.table(value, "seeds", ("count", "start"))
        if "count" not in value:
            raise r.fail("seeds", value, "a seeds table needs count (and optionally start)")
        count = r.integer(value["count"], "seeds.count", minimum=1)
        start = r.integer(value.get("start", 0), "seeds.start")
        if start + count - 1 > INT64_MAX:
            raise r.fail("seeds", value, f"the last seed, start + count - 1 = "
                         f"{start + count - 1}, exceeds {INT64_MAX}")  # fmt: skip
        if count > MAX_POINTS:
            raise r.fail("seeds.count", count, f"expected at most {MAX_POINTS} seeds")
        return tuple(range(start, start + count))
    if not isinstance(value, list) or not value:
        raise r.fail("seeds", value, "expected a non-empty list of integers or {count, start}")
    for s in value:
        r.integer(s, "seeds")
    if len(set(value)) != len(value):
        raise r.fail("seeds", value, "names a seed twice")
    return tuple(int(s) for s in value)


def _parse_uncertainty(
    r: TomlReader, table: Any
) -> tuple[str, int, int | None, int | None, tuple[Dimension, ...]]:
    if table is None:
        return "none", 1, None, None, ()
    r.table(table, "uncertainty", ("mode", "samples", "seed", "levels", *UNCERTAINTY_KINDS))
    mode = table.get("mode")
    if mode not in ("random", "grid"):
        raise r.fail("uncertainty.mode", mode, "expected 'random' or 'grid'")
    other = {"random": ("levels",), "grid": ("samples", "seed")}[mode]
    for key in other:
        if key in table:
            raise r.fail(f"uncertainty.{key}", table[key], f"does not apply to mode = {mode!r}")
    dims = _parse_dimensions(r, table)
    if not dims:
        raise InputError(f"{r.source}: [uncertainty] with mode = {mode!r} names no dimension; "
                         f"give at least one of {list(UNCERTAINTY_KINDS)} (or drop the table "
                         "for the nominal plant)")  # fmt: skip
    if mode == "random" and any(d.spacing != "linear" or d.with_zero for d in dims):
        raise r.fail("uncertainty.motor_damping", table.get("motor_damping"),
                     "spacing and with_zero apply to mode = 'grid' only")  # fmt: skip
    if mode == "random":
        for key in ("samples", "seed"):
            if key not in table:
                raise r.missing(f"uncertainty.{key}", "mode = 'random'")
        samples = r.integer(table["samples"], "uncertainty.samples", minimum=1)
        seed = r.integer(table["seed"], "uncertainty.seed")
        return mode, samples, seed, None, dims
    if "levels" not in table:
        raise r.missing("uncertainty.levels", "mode = 'grid'")
    levels = r.integer(table["levels"], "uncertainty.levels", minimum=1)
    count = int(np.prod([len(d.axis(levels)) for d in dims]))
    if count > MAX_POINTS:
        raise r.fail("uncertainty.levels", levels,
                     f"{levels} levels over {len(dims)} dimensions make {count} plants, more "
                     f"than {MAX_POINTS}")  # fmt: skip
    return mode, count, None, levels, dims


def _parse_range(r: TomlReader, value: Any, key: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2 or not all(is_number(x) for x in value):
        raise r.fail(key, value, "expected a list of two finite numbers [low, high]")
    low, high = float(value[0]), float(value[1])
    if low > high:
        raise r.fail(key, value, "low end above high end")
    return low, high


def _parse_dimensions(r: TomlReader, table: Mapping[str, Any]) -> tuple[Dimension, ...]:
    from trimule_mj.parameters import TRIMULE

    parts_all = _part_names()
    dims: list[Dimension] = []
    for kind in UNCERTAINTY_KINDS:
        if kind not in table:
            continue
        key = f"uncertainty.{kind}"
        sub = table[kind]
        if kind == "motor_damping":
            dims.append(_damping_dimension(r, sub, key))
            continue
        if kind == "pitch_scale":
            r.table(sub, key, ("range",))
            if "range" not in sub:
                raise r.missing(f"{key}.range")
            low, high = _parse_range(r, sub["range"], f"{key}.range")
            if low <= 0:
                raise r.fail(f"{key}.range", sub["range"], "the pitch must stay positive")
            dims.append(Dimension(kind, None, low, high))
            continue
        r.table(sub, key, ("parts", "range"))
        for need in ("parts", "range"):
            if need not in sub:
                raise r.missing(f"{key}.{need}")
        parts_value = sub["parts"]
        if parts_value == ["all"]:
            parts = tuple(
                p for p in parts_all if not (kind == "com_offset_m" and p in NO_COM_OFFSET)
            )
        elif isinstance(parts_value, list) and "all" in parts_value:
            raise r.fail(f"{key}.parts", parts_value, '"all" stands alone: parts = ["all"]')
        else:
            parts = r.names(parts_value, f"{key}.parts", parts_all)
            if kind == "com_offset_m":
                for p in parts:
                    if p in NO_COM_OFFSET:
                        raise r.fail(f"{key}.parts", parts_value,
                                     f"the centre of mass of {p!r} cannot be offset")  # fmt: skip
        low, high = _parse_range(r, sub["range"], f"{key}.range")
        for p in sorted(parts, key=parts_all.index):
            if kind == "com_offset_m":
                _check_com_range(r, TRIMULE, p, f"{key}.range", [low, high])
            dims.append(Dimension(kind, p, low, high))
    if any(d.kind in PLANT_MODEL_KINDS for d in dims) and len(dims) > 1:
        raise InputError(f"{r.source}: uncertainty.motor_damping stands alone: it changes the "
                         "plant model, the other kinds its parameters")  # fmt: skip
    # Every range end, alone and all together, must give a valid plant.
    for d in dims:
        if d.kind in PLANT_MODEL_KINDS:
            continue
        for end in (d.low, d.high):
            _check_plant(r, TRIMULE, {d.column: end},
                         f"uncertainty.{d.kind}.range", [d.low, d.high])  # fmt: skip
    for label, pick in (("lower", 0), ("upper", 1)):
        corner = {d.column: (d.low, d.high)[pick] for d in dims}
        if len(dims) > 1:
            _check_plant(r, TRIMULE, corner, "uncertainty",
                         f"every range at its {label} end")  # fmt: skip
    return tuple(dims)


def _damping_dimension(r: TomlReader, sub: Any, key: str) -> Dimension:
    """``motor_damping = { range = [low, high], spacing = "log", with_zero = true }``."""
    r.table(sub, key, ("range", "spacing", "with_zero"))
    if "range" not in sub:
        raise r.missing(f"{key}.range")
    low, high = _parse_range(r, sub["range"], f"{key}.range")
    if low < 0:
        raise r.fail(f"{key}.range", sub["range"], "a damping cannot be negative")
    spacing = sub.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise r.fail(f"{key}.spacing", spacing, "expected 'linear' or 'log'")
    if spacing == "log" and low <= 0:
        raise r.fail(f"{key}.range", sub["range"], "a log spacing needs low > 0")
    with_zero = sub.get("with_zero", False)
    if not isinstance(with_zero, bool):
        raise r.fail(f"{key}.with_zero", with_zero, "expected true or false")
    return Dimension("motor_damping", None, low, high, spacing, with_zero)


def link_extent(params: Any, part: str) -> tuple[str, float]:
    """The field locating ``part``'s centre of mass and the length of link it can lie on (m).

    The centre of mass stays between the link's two ends in every pose: an active limb's
    oscillating and stretchable links within its shortest length (``limb_min``), the passive
    link within ``q4_min``, the A-axis body from P to the tool tip (``l5 + l6``), the C-axis
    body from P to A (``l4``).
    """
    extents = {
        "osc": ("d_osc", params.limb_min),
        "rod": ("d_rod", params.limb_min),
        "passive": ("d4", params.q4_min),
        "a_axis": ("a_axis_com", params.l5 + params.l6),
        "c_axis": ("c_axis_com", params.l4),
    }
    return extents[part]


def _check_com_range(r: TomlReader, params: Any, part: str, key: str, shown: Any) -> None:
    field, length = link_extent(params, part)
    nominal = float(getattr(params, field))
    low, high = -nominal, length - nominal
    if not (low <= shown[0] and shown[1] <= high):
        raise r.fail(key, shown, f"moves the centre of mass of {part!r} off its link: offsets "
                     f"from the nominal {field} = {nominal} m must lie in [{low:.4g}, "
                     f"{high:.4g}] m (the link is {length:.4g} m long)")  # fmt: skip


def _check_plant(
    r: TomlReader, params: Any, values: Mapping[str, float], key: str, shown: Any
) -> None:
    try:
        perturb(params, values)
    except InputError as exc:
        raise r.fail(key, shown, f"makes an invalid plant: {exc}") from None


def perturb(params: Any, values: Mapping[str, float]) -> Any:
    """``params`` perturbed by flattened uncertainty values (``{"mass_scale.osc": 1.1, ...}``)."""
    from trimule_mj.parameters import perturb_parameters

    groups: dict[str, dict[str, float]] = {k: {} for k in PER_PART_KINDS}
    pitch = 1.0
    for column, value in values.items():
        kind, _, part = column.partition(".")
        if kind == "pitch_scale":
            pitch = float(value)
        elif kind in groups and part:
            groups[kind][part] = float(value)
        elif kind in PLANT_MODEL_KINDS:
            continue
        else:
            raise InputError(f"unknown uncertainty column {column!r}")
    return perturb_parameters(params, mass_scale=groups["mass_scale"],
                              inertia_scale=groups["inertia_scale"],
                              com_offset=groups["com_offset_m"], pitch_scale=pitch)  # fmt: skip


def _parse_gains(
    r: TomlReader, table: Any, controllers: Sequence[str]
) -> dict[str, dict[str, Any]]:
    from trimule_mj.control import bundled_gains_path, load_gains

    r.table(table, "gains", LAWS)
    out: dict[str, dict[str, Any]] = {}
    for c in LAWS:
        if c not in table:
            continue
        overrides = table[c]
        if c not in controllers:
            raise r.fail(
                f"gains.{c}", overrides, f"{c!r} is not in controllers = {list(controllers)}"
            )
        if not isinstance(overrides, dict) or not overrides:
            raise r.fail(f"gains.{c}", overrides, "expected a non-empty table of active gains")
        plain: dict[str, Any] = {}
        for key, value in overrides.items():
            if isinstance(value, list) and all(is_number(x) for x in value):
                plain[key] = [float(x) for x in value]
            elif is_number(value):
                plain[key] = float(value)
            else:
                raise r.fail(f"gains.{c}.{key}", value, "expected a number or a list of numbers")
        try:
            load_gains(bundled_gains_path(c), c).with_active(**plain)
        except InputError as exc:
            raise r.fail(f"gains.{c}", overrides, f"rejected: {exc}") from None
        out[c] = plain
    return out


def bundled_studies_dir() -> Path:
    """The bundled studies: the wheel's ``trimule_mj/studies`` or the source tree's ``studies/``."""
    packaged = resources.files("trimule_mj") / "studies"
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[4] / "studies"


def resolve_spec_path(spec: str | os.PathLike[str]) -> Path:
    """A spec file path; a bare name (``robustness``) not naming a file is a bundled study."""
    path = Path(spec)
    if path.is_file():
        return path
    if path.suffix == "" and path.name == str(spec):
        bundled = bundled_studies_dir() / f"{path.name}.toml"
        if bundled.is_file():
            return bundled
    raise InputError(f"study spec not found: {spec}")


def load_study(path: str | os.PathLike[str]) -> StudySpec:
    """Read and validate a study spec (a path, or the name of a bundled study).

    Raises:
        InputError: unreadable file, bad TOML, or any spec error (see :func:`parse_study`).
    """
    path = resolve_spec_path(path)
    return parse_study(read_toml(path, "study spec"), str(path))


# ----------------------------------------------------------------------------- points


def uncertainty_samples(spec: StudySpec) -> list[dict[str, float]]:
    """The plants of the study, each as flattened values (``{"mass_scale.osc": 1.03, ...}``).

    Random mode: ``default_rng(seed).uniform(low, high, size=(samples, n_dims))``, row i the
    i-th plant, columns in dimension order (so raising ``samples`` keeps the earlier plants).
    Grid mode: every combination of ``levels`` evenly spaced values per dimension (the range
    midpoint when ``levels = 1``), the last dimension varying fastest.
    """
    dims = spec.dimensions
    if spec.mode == "none" or not dims:
        return [{} for _ in range(spec.samples)]
    if spec.mode == "random":
        rng = np.random.default_rng(spec.sample_seed)
        low = np.array([d.low for d in dims])
        high = np.array([d.high for d in dims])
        draws = rng.uniform(low, high, size=(spec.samples, len(dims)))
        return [{d.column: float(v) for d, v in zip(dims, row, strict=True)} for row in draws]
    assert spec.levels is not None
    axes = [d.axis(spec.levels) for d in dims]
    return [
        {d.column: float(v) for d, v in zip(dims, combo, strict=True)}
        for combo in itertools.product(*axes)
    ]


def point_id(point: Mapping[str, Any]) -> str:
    """12 hex digits of the SHA-256 of the point's canonical JSON (its ``id`` left out)."""
    return _digest({k: v for k, v in point.items() if k != "id"}, 12)


def expand_points(spec: StudySpec) -> list[dict[str, Any]]:
    """Every point of the study: plain JSON-serialisable dicts with a stable ``id``.

    Keys: id, controller, disturbance, seed, sample (the uncertainty sample index: the same
    plant across controllers, disturbances and seeds), uncertainty (flattened values), gains
    (the controller's overrides, {} if none), variant, duration_s.
    """
    points = []
    for i, values in enumerate(uncertainty_samples(spec)):
        for c, d, s in itertools.product(spec.controllers, spec.disturbances, spec.seeds):
            point: dict[str, Any] = {
                "controller": c,
                "disturbance": d,
                "seed": s,
                "sample": i,
                "uncertainty": dict(values),
                "gains": dict(spec.gains.get(c, {})),
                "variant": spec.variant,
                "duration_s": spec.duration_s,
            }
            if c in spec.laws:
                point["law"] = spec.laws[c]
            if spec.plant != "nominal":
                point["plant"] = spec.plant
            point["id"] = point_id(point)
            points.append(point)
    ids = [p["id"] for p in points]
    if len(set(ids)) != len(ids):  # pragma: no cover - would need a hash collision
        raise InputError(f"{spec.source}: two points share an id")
    return points


def study_point_columns(spec: StudySpec) -> list[str]:
    """The point columns of a study's table, in order."""
    return [*POINT_KEYS, *(d.column for d in spec.dimensions), "gains"]
