"""Study specs: the TOML format's validation and the expansion into points."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.names import DISTURBANCES, LAWS, PLANTS, VARIANTS, paper_name_hint
from trimule_mj.parameters import (
    PART_NAMES,
    TRIMULE,
    TriMuleParameters,
    check_com_offsets,
    perturb,
)
from trimule_mj.sim.metrics import METRICS, OVER_SUFFIXES
from trimule_mj.sim.spec import SETTLE_MAX, check_settle
from trimule_mj.tomlfile import INT64_MAX, Key, TomlReader, is_number, read_toml

FORMAT_VERSION = 1
"""Version of the study directory layout (``study.json``)."""
UNCERTAINTY_KINDS = (
    "mass_scale",
    "inertia_scale",
    "com_offset_m",
    "pitch_scale",
    "motor_damping",
)
"""The uncertainty dimensions, in the order samples are drawn and columns are written."""
PLANT_MODEL_KINDS = ("motor_damping",)
"""Kinds that change the plant's MuJoCo model, not its parameters: they stand alone."""
NO_COM_OFFSET = ("platform",)
"""Parts whose centre of mass cannot be offset (``parts = ["all"]`` skips them)."""
MAX_POINTS = 100_000
"""Largest study accepted (a guard against a grid that explodes combinatorially)."""
TIME_COLUMNS = tuple(c for m in METRICS if m.kind == "time" for c in m.columns)
"""Metric columns that measure wall time: they differ between two runs of the same point."""
MOTOR_SUFFIXES = OVER_SUFFIXES["motor"]
WRIST_SUFFIXES = OVER_SUFFIXES["wrist"]
METRIC_COLUMNS = tuple(c for m in METRICS if m.kind in ("measure", "time") for c in m.columns)
"""The numbers of metrics.json (:data:`trimule_mj.sim.metrics.METRICS`' measures and times)
flattened, in their declared order: a list gets its entries' suffixes (``.1``, ``.C``). Every
study table has these columns; a metric a run does not hold leaves its cells empty."""
METRIC_SKIP = (
    *(m.key for m in METRICS if m.kind == "label"),
    *(m.key for m in METRICS if m.kind == "table" and m.key != "mujoco_warnings"),
)
"""Keys of metrics.json that are not a study row's numbers: the labels that repeat the point's
own columns, the undefined metrics' reasons (a column of their own) and a part program's
per-block table (its rows do not fit one row). MuJoCo's warning counters, a flat table, become
one column each."""
POINT_KEYS = (
    "id",
    "controller",
    "disturbance",
    "seed",
    "sample",
    "variant",
    "plant",
    "drive",
    "gain_set",
    "duration_s",
    "settle_s",
)

# ----------------------------------------------------------------------------- the schema
# Every key of a spec, its type, bounds and meaning (docs/studies.md says the same); the
# checks of one key are derived from these tables (TomlReader.fields). What the code below
# adds is what one key cannot say alone: keys that depend on the mode, the plant each range
# makes, the law files and the gain files.

_PARTS = Key(
    "any",
    'the parts perturbed: names of trimule_mj.parameters.PART_NAMES, or ["all"]',
    required=True,
)
PART_DIMENSION = {
    "parts": _PARTS,
    "range": Key("range", "[low, high] of the perturbation", required=True),
}
"""A per-part uncertainty dimension: ``{ parts = [...], range = [low, high] }``."""
SCALE_MAX = 10.0
"""Largest mass or inertia factor a study may ask for: a part ten times heavier than built is
another robot (the drives' torque limits and the model's use stop meaning anything)."""
PITCH_SPREAD = 0.1
"""Largest relative error of the ball-screw pitch (+-10 %): beyond it the screw is another
screw, not a tolerance of this one."""
SCALE_DIMENSION = {
    "parts": _PARTS,
    "range": Key(
        "range",
        "[low, high] of the factor",
        required=True,
        positive=True,
        maximum=SCALE_MAX,
        expected=f"a mass or inertia factor lies in (0, {SCALE_MAX:g}]",
    ),
}
"""A per-part scale dimension: its factors in (0, SCALE_MAX]."""
UNCERTAINTY = {
    "mode": Key(
        "choice",
        "how plants are made: drawn at random, or every grid combination",
        required=True,
        choices=("random", "grid"),
    ),
    "samples": Key("integer", "random mode: number of plants drawn", minimum=1),
    "seed": Key("integer", "random mode: seed of numpy's default_rng drawing the plants"),
    "levels": Key("integer", "grid mode: values per dimension", minimum=1),
    "mass_scale": Key("table", "factor on each part's mass", fields=SCALE_DIMENSION),
    "inertia_scale": Key(
        "table", "factor on each part's three principal inertias", fields=SCALE_DIMENSION
    ),
    "com_offset_m": Key(
        "table",
        "shift of each part's centre of mass along its link",
        unit="m",
        fields=PART_DIMENSION,
    ),
    "pitch_scale": Key(
        "table",
        "factor on the ball-screw pitch",
        fields={
            "range": Key(
                "range",
                "[low, high] of the factor",
                required=True,
                minimum=1.0 - PITCH_SPREAD,
                maximum=1.0 + PITCH_SPREAD,
                expected=f"a pitch factor lies within 1 +- {PITCH_SPREAD:.0%}",
            )
        },
    ),
    "motor_damping": Key(
        "table",
        "viscous damping added to each active motor",
        unit="N m s/rad",
        fields={
            "range": Key(
                "range",
                "[low, high] of the damping",
                required=True,
                unit="N m s/rad",
                minimum=0.0,
                expected="a damping cannot be negative",
            ),
            "spacing": Key(
                "choice",
                "grid mode: levels on np.linspace or np.geomspace",
                default="linear",
                choices=("linear", "log"),
            ),
            "with_zero": Key("bool", "grid mode: also the undamped plant, first", default=False),
        },
    ),
}
"""The ``[uncertainty]`` table; the dimension keys are :data:`UNCERTAINTY_KINDS`."""
SEEDS_TABLE = {
    "count": Key("integer", "number of seeds", required=True, minimum=1),
    "start": Key("integer", "the first seed", default=0),
}
"""``seeds = { count = N, start = S }``: seeds S, S + 1, ..., S + N - 1."""
STUDY = {
    "name": Key(
        "string",
        "the study's name",
        required=True,
        pattern=r"[A-Za-z0-9_.-]+",
        expected="expected a non-empty string of letters, digits, '_', '.', '-'",
    ),
    "controllers": Key("names", "built-in laws", required=True, choices=LAWS),
    "law": Key("any", 'user laws: "FILE.py:NAME" or a list of them, FILE relative to the spec'),
    "disturbances": Key("names", "disturbances", required=True, choices=tuple(DISTURBANCES)),
    "seeds": Key("any", "run seeds: a list of integers, or a table (SEEDS_TABLE)", required=True),
    "duration_s": Key(
        "number",
        "simulated time of each run (default: the whole path)",
        unit="s",
        positive=True,
        expected="expected a positive number of seconds",
    ),
    "variant": Key(
        "choice", "the controllers' analytic model variant", default="exact", choices=VARIANTS
    ),
    "plant": Key("choice", "the simulated plant", default="nominal", choices=PLANTS),
    "drive": Key(
        "any",
        'the drives: "ideal" (default), "servo" or a drive file FILE.toml, relative to the '
        "spec; or a list of them, a dimension of the study (every point runs on each)",
        default="ideal",
    ),
    "gain_set": Key(
        "choice",
        'the bundled gains the built-in laws run with: "drive" (default: the set of each '
        'point\'s drive, docs/tuning.md), "ideal" or "servo" on every drive',
        default="drive",
        choices=("drive", "ideal", "servo"),
    ),
    "settle_s": Key(
        "number",
        "a settled start: the path's first pose held this long before the motion (default 0)",
        unit="s",
        default=0.0,
        minimum=0.0,
        maximum=SETTLE_MAX,
        expected=f"expected seconds in [0, {SETTLE_MAX:g}], a whole number of control ticks",
    ),
    "uncertainty": Key(
        "table", "the plants (without it: the nominal plant only)", fields=UNCERTAINTY
    ),
    "gains": Key(
        "table",
        "per built-in law, active-gain overrides",
        default={},
        fields={c: Key("table", f"active gains replacing {c}'s bundled ones") for c in LAWS},
    ),
}
"""The top level of a spec."""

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
        settle_s: the settled start of every run (s; 0: from rest, docs/design.md).
        drives: each "ideal", "servo", or the absolute path of a drive file
            (docs/specification.md section 4.7), checked when the spec is read; more than one
            is a dimension of the study.
        gain_set: "drive" (each point's drive's own bundled gains), "ideal" or "servo".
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
    settle_s: float = 0.0
    drives: tuple[str, ...] = ("ideal",)
    gain_set: str = "drive"

    @property
    def drive(self) -> str:
        """The drive of a one-drive study ("ideal", "servo" or a file's absolute path)."""
        return self.drives[0]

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
                "dimensions": [
                    [d.kind, d.part, d.low, d.high]
                    + ([d.spacing, d.with_zero] if d.kind in PLANT_MODEL_KINDS else [])
                    for d in self.dimensions
                ],
            },
            "gains": {c: dict(g) for c, g in sorted(self.gains.items())},
            # Only what differs from the defaults, so that older specs keep their hash.
            **({"laws": dict(self.laws)} if self.laws else {}),
            **({"plant": self.plant} if self.plant != "nominal" else {}),
            **({"settle_s": self.settle_s} if self.settle_s else {}),
            **(
                {"drive": self.drive}
                if len(self.drives) == 1 and self.drive != "ideal"
                else ({"drive": list(self.drives)} if len(self.drives) > 1 else {})
            ),
            **({"gain_set": self.gain_set} if self.gain_set != "drive" else {}),
        }

    def hash(self) -> str:
        """A short hash of :meth:`canonical` (what a study directory is bound to)."""
        return _digest(self.canonical(), 16)

    @property
    def n_points(self) -> int:
        per_drive = len(self.controllers) * len(self.disturbances) * len(self.seeds)
        return per_drive * self.samples * len(self.drives)


def _digest(obj: Any, length: int) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def parse_study(data: Mapping[str, Any], source: str = "<study>") -> StudySpec:
    """Validate a parsed study document (see ``docs/studies.md``) before any run. No user code
    runs: a user law's file must exist, and is loaded when the study starts
    (:func:`trimule_mj.experiments.study.execution.load_laws`).

    Raises:
        InputError: naming the key and the value of the first problem found.
    """
    from trimule_mj.path.motion import s_path
    from trimule_mj.sim.metrics import CONTROL_DT

    r = TomlReader(source)
    named = data.get("disturbances")
    for name in named if isinstance(named, list) else []:
        if name not in DISTURBANCES and paper_name_hint(name):
            raise r.fail(
                "disturbances",
                named,
                f"unknown name {name!r}; expected one of {list(DISTURBANCES)}"
                + paper_name_hint(name),
            )
    doc = r.fields(dict(data), "", STUDY)
    laws = _parse_laws(r, doc.get("law"), source)
    controllers = (*doc["controllers"], *laws)
    seeds = _parse_seeds(r, doc["seeds"])
    path_duration = float(s_path().duration)
    duration = doc.get("duration_s", path_duration)
    if duration < CONTROL_DT:
        raise r.fail("duration_s", duration, f"expected at least one control tick ({CONTROL_DT} s)")
    if duration > path_duration:
        raise r.fail("duration_s", duration, f"exceeds the S path's {path_duration} s")
    mode, samples, sample_seed, levels, dims = _parse_uncertainty(r, doc.get("uncertainty"))
    plant = doc["plant"]
    if plant != "nominal" and any(d.kind in PLANT_MODEL_KINDS for d in dims):
        raise r.fail(
            "plant",
            plant,
            'expected "nominal" with uncertainty.motor_damping '
            "(the damping is added to the nominal plant's model)",
        )
    settle = float(doc["settle_s"])
    try:
        check_settle(settle, "settle_s")
    except InputError as exc:
        raise r.fail("settle_s", doc["settle_s"], str(exc).split(": ", 1)[1]) from None
    given = doc["drive"] if isinstance(doc["drive"], list) else [doc["drive"]]
    if not given or not all(isinstance(x, str) for x in given) or len(set(given)) < len(given):
        raise r.fail("drive", doc["drive"], "expected a drive name or file, or a list of them")
    drives = tuple(_parse_drive(r, x, source) for x in given)
    if drives != ("ideal",) and any(d.kind in PLANT_MODEL_KINDS for d in dims):
        raise r.fail(
            "drive",
            doc["drive"],
            'expected "ideal" with uncertainty.motor_damping '
            "(the damping is added to the ideal drive's slides)",
        )
    gains = _parse_gains(r, doc["gains"], controllers)
    spec = StudySpec(
        doc["name"],
        controllers,
        doc["disturbances"],
        seeds,
        duration,
        doc["variant"],
        mode,
        samples,
        sample_seed,
        levels,
        dims,
        gains,
        source,
        laws,
        plant,
        settle,
        drives,
        doc["gain_set"],
    )
    if spec.n_points > MAX_POINTS:
        raise InputError(
            f"{source}: the study has {spec.n_points} points ({len(drives)} drives x "
            f"{len(controllers)} controllers x "
            f"{len(spec.disturbances)} disturbances x {len(seeds)} seeds x {samples} samples), "
            f"more than {MAX_POINTS}; lower uncertainty.levels or uncertainty.samples"
        )
    return spec


def _parse_laws(r: TomlReader, value: Any, source: str) -> dict[str, str]:
    """``law = "FILE.py:NAME"`` (or a list of them), FILE relative to the spec's folder: the
    form and the file are checked here; the file runs only when the study starts."""
    if value is None:
        return {}
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(x, str) for x in items):
        raise r.fail("law", value, 'expected "FILE.py:NAME" or a list of them')
    base = Path(source).parent if source and not source.startswith("<") else Path.cwd()
    laws: dict[str, str] = {}
    for item in items:
        file, sep, name = item.rpartition(":")
        if not sep or not file or not name.isidentifier():
            raise r.fail("law", item, 'expected "FILE.py:NAME", NAME a Python name')
        path = (base / file).resolve()
        if not path.is_file():
            raise r.fail("law", item, f"cannot be loaded: law file not found: {path}")
        if item in laws or item in LAWS:
            raise r.fail("law", item, "expected a name not already in the study")
        laws[item] = f"{path}:{name}"
    return laws


def _parse_seeds(r: TomlReader, value: Any) -> tuple[int, ...]:
    if isinstance(value, dict):
        table = r.fields(value, "seeds", SEEDS_TABLE)
        count, start = table["count"], table["start"]
        if start + count - 1 > INT64_MAX:
            raise r.fail(
                "seeds",
                value,
                f"the last seed, start + count - 1 = {start + count - 1}, exceeds {INT64_MAX}",
            )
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
    r: TomlReader, table: Mapping[str, Any] | None
) -> tuple[str, int, int | None, int | None, tuple[Dimension, ...]]:
    """The checked ``[uncertainty]`` table (:data:`UNCERTAINTY`): what its mode needs."""
    if table is None:
        return "none", 1, None, None, ()
    mode = table["mode"]
    other = {"random": ("levels",), "grid": ("samples", "seed")}[mode]
    for key in other:
        if key in table:
            raise r.fail(f"uncertainty.{key}", table[key], f"does not apply to mode = {mode!r}")
    dims = _dimensions(r, table)
    if not dims:
        raise InputError(
            f"{r.source}: [uncertainty] with mode = {mode!r} names no dimension; "
            f"give at least one of {list(UNCERTAINTY_KINDS)} (or drop the table "
            "for the nominal plant)"
        )
    if mode == "random":
        if any(d.spacing != "linear" or d.with_zero for d in dims):
            raise r.fail(
                "uncertainty.motor_damping",
                table.get("motor_damping"),
                "spacing and with_zero apply to mode = 'grid' only",
            )
        for key in ("samples", "seed"):
            if key not in table:
                raise r.missing(f"uncertainty.{key}", "mode = 'random'")
        return mode, table["samples"], table["seed"], None, dims
    if "levels" not in table:
        raise r.missing("uncertainty.levels", "mode = 'grid'")
    levels = table["levels"]
    count = int(np.prod([len(d.axis(levels)) for d in dims]))
    if count > MAX_POINTS:
        raise r.fail(
            "uncertainty.levels",
            levels,
            f"{levels} levels over {len(dims)} dimensions make {count} plants, more "
            f"than {MAX_POINTS}",
        )
    return mode, count, None, levels, dims


def _dimensions(r: TomlReader, table: Mapping[str, Any]) -> tuple[Dimension, ...]:
    """The dimensions of the checked ``[uncertainty]`` table, in drawing order; every range
    end, alone and all together, must make a valid plant."""
    dims: list[Dimension] = []
    for kind in UNCERTAINTY_KINDS:
        if kind not in table:
            continue
        sub, key = table[kind], f"uncertainty.{kind}"
        low, high = sub["range"]
        if kind == "motor_damping":
            if sub["spacing"] == "log" and low <= 0:
                raise r.fail(f"{key}.range", [low, high], "a log spacing needs low > 0")
            dims.append(Dimension(kind, None, low, high, sub["spacing"], sub["with_zero"]))
        elif kind == "pitch_scale":
            dims.append(Dimension(kind, None, low, high))
        else:
            for part in _parts(r, sub["parts"], kind, f"{key}.parts"):
                if kind == "com_offset_m":
                    try:
                        check_com_offsets(TRIMULE, part, low, high)
                    except InputError as exc:
                        raise r.fail(f"{key}.range", [low, high], str(exc)) from None
                dims.append(Dimension(kind, part, low, high))
    if any(d.kind in PLANT_MODEL_KINDS for d in dims) and len(dims) > 1:
        raise InputError(
            f"{r.source}: uncertainty.motor_damping stands alone: it changes the "
            "plant model, the other kinds its parameters"
        )
    for d in dims:
        if d.kind not in PLANT_MODEL_KINDS:
            for end in (d.low, d.high):
                _check_plant(
                    r, TRIMULE, {d.column: end}, f"uncertainty.{d.kind}.range", [d.low, d.high]
                )
    if len(dims) > 1:
        for label, pick in (("lower", 0), ("upper", 1)):
            corner = {d.column: (d.low, d.high)[pick] for d in dims}
            _check_plant(r, TRIMULE, corner, "uncertainty", f"every range at its {label} end")
    return tuple(dims)


def _parts(r: TomlReader, value: Any, kind: str, key: str) -> tuple[str, ...]:
    """The parts a per-part dimension names, in :data:`PART_NAMES` order."""
    if value == ["all"]:
        return tuple(p for p in PART_NAMES if not (kind == "com_offset_m" and p in NO_COM_OFFSET))
    if isinstance(value, list) and "all" in value:
        raise r.fail(key, value, '"all" stands alone: parts = ["all"]')
    parts = r.names(value, key, PART_NAMES)
    for p in parts:
        if kind == "com_offset_m" and p in NO_COM_OFFSET:
            raise r.fail(key, value, f"the centre of mass of {p!r} cannot be offset")
    return tuple(sorted(parts, key=PART_NAMES.index))


def _check_plant(
    r: TomlReader, params: TriMuleParameters, values: Mapping[str, float], key: str, shown: Any
) -> None:
    try:
        perturb(params, values)
    except InputError as exc:
        raise r.fail(key, shown, f"makes an invalid plant: {exc}") from None


def _parse_gains(
    r: TomlReader, table: Mapping[str, Any], controllers: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """The checked ``[gains]`` table: each law's overrides, validated as its gain file's."""
    from trimule_mj.control import bundled_gains_path, load_gains

    out: dict[str, dict[str, Any]] = {}
    for c, overrides in table.items():
        if c not in controllers:
            raise r.fail(
                f"gains.{c}", overrides, f"{c!r} is not in controllers = {list(controllers)}"
            )
        if not overrides:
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


def _parse_drive(r: TomlReader, value: str, source: str) -> str:
    """The spec's drive: "ideal", "servo", or a drive file (relative to the spec) checked now
    and kept as its absolute path."""
    from trimule_mj.plant.drive import DRIVES, load_drive

    if value in DRIVES:
        return value
    if not value.endswith(".toml"):
        raise r.fail("drive", value, f"expected one of {list(DRIVES)} or a drive file FILE.toml")
    path = Path(value) if Path(value).is_absolute() else Path(source).parent / value
    try:
        load_drive(path)
    except InputError as exc:
        raise r.fail("drive", value, f"the drive file is refused: {exc}") from None
    return str(path.resolve())


def point_id(point: Mapping[str, Any]) -> str:
    """12 hex digits of the SHA-256 of the point's canonical JSON (its ``id`` left out)."""
    return _digest({k: v for k, v in point.items() if k != "id"}, 12)


def expand_points(spec: StudySpec) -> list[dict[str, Any]]:
    """Every point of the study: plain JSON-serialisable dicts with a stable ``id``.

    Keys: id, controller, disturbance, seed, sample (the uncertainty sample index: the same
    plant across controllers, disturbances and seeds), uncertainty (flattened values), gains
    (the controller's overrides, {} if none), variant, duration_s; plant and settle_s only
    when not the defaults (so that older studies keep their points' ids).
    """
    points = []
    for i, values in enumerate(uncertainty_samples(spec)):
        for drive, c, d, s in itertools.product(
            spec.drives, spec.controllers, spec.disturbances, spec.seeds
        ):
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
            if spec.settle_s:
                point["settle_s"] = spec.settle_s
            if drive != "ideal":
                point["drive"] = drive
            if spec.gain_set != "drive":
                point["gain_set"] = spec.gain_set
            point["id"] = point_id(point)
            points.append(point)
    ids = [p["id"] for p in points]
    if len(set(ids)) != len(ids):  # pragma: no cover - would need a hash collision
        raise InputError(f"{spec.source}: two points share an id")
    return points


def study_point_columns(spec: StudySpec) -> list[str]:
    """The point columns of a study's table, in order."""
    return [*POINT_KEYS, *(d.column for d in spec.dimensions), "gains"]
