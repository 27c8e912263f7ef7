"""Monte-Carlo robustness studies: model uncertainty, gain and disturbance sweeps on Dask.

A study is a TOML spec (``studies/*.toml``, format in ``docs/studies.md``) expanded into
points, each one closed-loop S-path run: controller x disturbance x seed x uncertainty
sample. The uncertainty acts on the plant only (:func:`trimule_mj.parameters.
perturb_parameters`); the controller keeps the nominal analytic model. Sample i is the same
plant for every controller, disturbance and seed (a paired comparison).

Points run on a Dask ``distributed`` cluster (a loopback ``LocalCluster`` unless a scheduler
address is given). Every result is written to ``<out>/points/<id>.json`` as it arrives, so an
interrupted study keeps what finished and a re-run only runs the missing points. At the end
the table (``results.parquet``, ``results.csv``, one row per point sorted by id), the figures
(``figures/*.png``), ``worst.md`` and ``summary.json`` are assembled from those files.

A point that diverges (SimulationError) or has an input the run rejects (InputError) is a
``failed`` row with its message; it never stops the study.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import re
import sys
import threading
import time
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.errors import InputError, TriMuleError
from trimule_mj.names import CONTROLLERS, DISTURBANCES, VARIANTS
from trimule_mj.outputs import json_text

FORMAT_VERSION = 1
"""Version of the study directory layout (``study.json``)."""
UNCERTAINTY_KINDS = ("mass_scale", "inertia_scale", "com_offset_m", "pitch_scale")
"""The uncertainty dimensions, in the order samples are drawn and columns are written."""
PER_PART_KINDS = ("mass_scale", "inertia_scale", "com_offset_m")
NO_COM_OFFSET = ("platform",)
"""Parts whose centre of mass cannot be offset (``parts = ["all"]`` skips them)."""
MAX_POINTS = 100_000
"""Largest study accepted (a guard against a grid that explodes combinatorially)."""
TIME_COLUMNS = ("wall_time_s", "realtime_factor", "stepping_wall_s")
"""Metric columns that measure wall time: they differ between two runs of the same point."""
WORST_PER_CONTROLLER = 5
CONNECT_TIMEOUT_S = 30
MOTOR_SUFFIXES = ("1", "2", "3")
WRIST_SUFFIXES = ("C", "A")
METRIC_COLUMNS = (
    "rmse_rad.1", "rmse_rad.2", "rmse_rad.3", "rmse_rad_all",
    "max_abs_err_rad.1", "max_abs_err_rad.2", "max_abs_err_rad.3",
    "wrist_rmse_rad.C", "wrist_rmse_rad.A",
    "chattering.1", "chattering.2", "chattering.3",
    "loop_closure_max_m", "sim_time_s", "wall_time_s", "realtime_factor", "stepping_wall_s",
)  # fmt: skip
"""The metrics of metrics.json flattened (lists get a motor or wrist suffix)."""
_METRIC_SKIP = ("controller", "disturbance", "seed", "variant")
"""Keys of metrics.json that repeat the point's own columns."""

_TOP_KEYS = ("name", "controllers", "disturbances", "seeds", "duration_s", "variant",
             "uncertainty", "gains")  # fmt: skip
_POINT_KEYS = ("id", "controller", "disturbance", "seed", "sample", "variant", "duration_s")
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


@dataclass(frozen=True)
class StudySpec:
    """A validated study (see ``docs/studies.md``); build it with :func:`load_study`.

    Attributes:
        name: the study's name (letters, digits, ``_.-``).
        controllers, disturbances, seeds: the sweep (run seeds draw the disturbance noise).
        duration_s: simulated time of each run (s); the whole path when the spec omits it.
        variant: analytic model variant of the controllers.
        mode: "none" (no [uncertainty]: the nominal plant), "random" or "grid".
        samples: random mode: number of plants drawn; grid mode: levels ** dimensions.
        sample_seed: random mode: seed of numpy's default_rng drawing the plants.
        levels: grid mode: values per dimension (np.linspace over its range).
        dimensions: the uncertainty dimensions, in drawing order.
        gains: per controller, active-gain overrides (key -> list of 3 or a number).
        source: where the spec was read from (for messages).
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
                "dimensions": [[d.kind, d.part, d.low, d.high] for d in self.dimensions],
            },
            "gains": {c: dict(g) for c, g in sorted(self.gains.items())},
        }

    def hash(self) -> str:
        """A short hash of :meth:`canonical` (what a study directory is bound to)."""
        return _digest(self.canonical(), 16)

    @property
    def n_points(self) -> int:
        return len(self.controllers) * len(self.disturbances) * len(self.seeds) * self.samples


def _digest(obj: Any, length: int) -> str:
    return hashlib.sha256(_canonical_json(obj).encode()).hexdigest()[:length]


def _canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _part_names() -> tuple[str, ...]:
    from trimule_mj.parameters import PART_NAMES

    return tuple(PART_NAMES)


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


class _Reader:
    """Checks on a parsed document; every message names the source, the key and the value."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, value: Any, why: str) -> InputError:
        return InputError(f"{self.source}: {key} = {value!r}: {why}")

    def keys(self, table: Any, key: str, allowed: Iterable[str]) -> dict[str, Any]:
        allowed = tuple(allowed)
        if not isinstance(table, dict):
            raise self.fail(key or "(top level)", table, "must be a table")
        for k in table:
            if k not in allowed:
                full = f"{key}.{k}" if key else k
                raise InputError(
                    f"{self.source}: unknown key {full} (= {table[k]!r}); expected one of "
                    f"{list(allowed)}"
                )
        return table

    def positive_int(self, value: Any, key: str) -> int:
        if not _is_int(value) or value <= 0:
            raise self.fail(key, value, "must be a positive integer")
        return int(value)

    def non_negative_int(self, value: Any, key: str) -> int:
        if not _is_int(value) or value < 0:
            raise self.fail(key, value, "must be a non-negative integer")
        return int(value)

    def names(self, value: Any, key: str, allowed: Sequence[str]) -> tuple[str, ...]:
        if not isinstance(value, list) or not value:
            raise self.fail(key, value, "must be a non-empty list of names")
        for x in value:
            if not isinstance(x, str):
                raise self.fail(key, value, f"must hold names (strings), got {x!r}")
            if x not in allowed:
                raise self.fail(key, value, f"unknown name {x!r}; expected one of {list(allowed)}")
        if len(set(value)) != len(value):
            raise self.fail(key, value, "names a value twice")
        return tuple(value)


def parse_study(data: Mapping[str, Any], source: str = "<study>") -> StudySpec:
    """Validate a parsed study document (see ``docs/studies.md``) before any run.

    Raises:
        InputError: naming the key and the value of the first problem found.
    """
    from trimule_mj.path.motion import s_path

    r = _Reader(source)
    r.keys(dict(data), "", _TOP_KEYS)
    for key in ("name", "controllers", "disturbances", "seeds"):
        if key not in data:
            raise InputError(f"{source}: missing key {key}")
    name = data["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise r.fail("name", name, "must be a non-empty string of letters, digits, '_', '.', '-'")
    controllers = r.names(data["controllers"], "controllers", CONTROLLERS)
    disturbances = r.names(data["disturbances"], "disturbances", tuple(DISTURBANCES))
    seeds = _parse_seeds(r, data["seeds"])

    path_duration = float(s_path().duration)
    if "duration_s" in data:
        duration = data["duration_s"]
        if not _is_number(duration) or duration <= 0:
            raise r.fail("duration_s", duration, "must be a positive number of seconds")
        if duration > path_duration:
            raise r.fail("duration_s", duration, f"exceeds the S path's {path_duration} s")
        duration = float(duration)
    else:
        duration = path_duration
    variant = data.get("variant", "exact")
    if variant not in VARIANTS:
        raise r.fail("variant", variant, f"expected one of {list(VARIANTS)}")

    mode, samples, sample_seed, levels, dims = _parse_uncertainty(r, data.get("uncertainty"))
    gains = _parse_gains(r, data.get("gains", {}), controllers)
    spec = StudySpec(name, controllers, disturbances, seeds, duration, variant, mode, samples,
                     sample_seed, levels, dims, gains, source)  # fmt: skip
    if spec.n_points > MAX_POINTS:
        raise InputError(
            f"{source}: the study has {spec.n_points} points ({len(controllers)} controllers x "
            f"{len(disturbances)} disturbances x {len(seeds)} seeds x {samples} samples), more "
            f"than {MAX_POINTS}; lower uncertainty.levels or uncertainty.samples"
        )
    return spec


def _parse_seeds(r: _Reader, value: Any) -> tuple[int, ...]:
    if isinstance(value, dict):
        r.keys(value, "seeds", ("count", "start"))
        if "count" not in value:
            raise r.fail("seeds", value, "a seeds table needs count (and optionally start)")
        count = r.positive_int(value["count"], "seeds.count")
        start = r.non_negative_int(value.get("start", 0), "seeds.start")
        return tuple(range(start, start + count))
    if not isinstance(value, list) or not value:
        raise r.fail("seeds", value, "must be a non-empty list of integers or {count, start}")
    for s in value:
        r.non_negative_int(s, "seeds")
    if len(set(value)) != len(value):
        raise r.fail("seeds", value, "names a seed twice")
    return tuple(int(s) for s in value)


def _parse_uncertainty(
    r: _Reader, table: Any
) -> tuple[str, int, int | None, int | None, tuple[Dimension, ...]]:
    if table is None:
        return "none", 1, None, None, ()
    r.keys(table, "uncertainty", ("mode", "samples", "seed", "levels", *UNCERTAINTY_KINDS))
    mode = table.get("mode")
    if mode not in ("random", "grid"):
        raise r.fail("uncertainty.mode", mode, "must be 'random' or 'grid'")
    other = {"random": ("levels",), "grid": ("samples", "seed")}[mode]
    for key in other:
        if key in table:
            raise r.fail(f"uncertainty.{key}", table[key], f"does not apply to mode = {mode!r}")
    dims = _parse_dimensions(r, table)
    if not dims:
        raise InputError(f"{r.source}: [uncertainty] with mode = {mode!r} names no dimension; "
                         f"give at least one of {list(UNCERTAINTY_KINDS)} (or drop the table "
                         "for the nominal plant)")  # fmt: skip
    if mode == "random":
        for key in ("samples", "seed"):
            if key not in table:
                raise InputError(f"{r.source}: missing key uncertainty.{key} (mode = 'random')")
        samples = r.positive_int(table["samples"], "uncertainty.samples")
        seed = r.non_negative_int(table["seed"], "uncertainty.seed")
        return mode, samples, seed, None, dims
    if "levels" not in table:
        raise InputError(f"{r.source}: missing key uncertainty.levels (mode = 'grid')")
    levels = r.positive_int(table["levels"], "uncertainty.levels")
    count = levels ** len(dims)
    if count > MAX_POINTS:
        raise r.fail("uncertainty.levels", levels,
                     f"{levels} levels over {len(dims)} dimensions make {count} plants, more "
                     f"than {MAX_POINTS}")  # fmt: skip
    return mode, count, None, levels, dims


def _parse_range(r: _Reader, value: Any, key: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2 or not all(_is_number(x) for x in value):
        raise r.fail(key, value, "must be a list of two finite numbers [low, high]")
    low, high = float(value[0]), float(value[1])
    if low > high:
        raise r.fail(key, value, "low end above high end")
    return low, high


def _parse_dimensions(r: _Reader, table: Mapping[str, Any]) -> tuple[Dimension, ...]:
    from trimule_mj.parameters import TRIMULE

    parts_all = _part_names()
    dims: list[Dimension] = []
    for kind in UNCERTAINTY_KINDS:
        if kind not in table:
            continue
        key = f"uncertainty.{kind}"
        sub = table[kind]
        if kind == "pitch_scale":
            r.keys(sub, key, ("range",))
            if "range" not in sub:
                raise InputError(f"{r.source}: missing key {key}.range")
            low, high = _parse_range(r, sub["range"], f"{key}.range")
            if low <= 0:
                raise r.fail(f"{key}.range", sub["range"], "the pitch must stay positive")
            dims.append(Dimension(kind, None, low, high))
            continue
        r.keys(sub, key, ("parts", "range"))
        for need in ("parts", "range"):
            if need not in sub:
                raise InputError(f"{r.source}: missing key {key}.{need}")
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
            dims.append(Dimension(kind, p, low, high))
    # Every range end, alone and all together, must give a valid plant.
    for d in dims:
        for end in (d.low, d.high):
            _check_plant(r, TRIMULE, {d.column: end},
                         f"uncertainty.{d.kind}.range", [d.low, d.high])  # fmt: skip
    for label, pick in (("lower", 0), ("upper", 1)):
        corner = {d.column: (d.low, d.high)[pick] for d in dims}
        if len(dims) > 1:
            _check_plant(r, TRIMULE, corner, "uncertainty",
                         f"every range at its {label} end")  # fmt: skip
    return tuple(dims)


def _check_plant(r: _Reader, params: Any, values: Mapping[str, float], key: str, shown: Any):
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
        else:
            raise InputError(f"unknown uncertainty column {column!r}")
    return perturb_parameters(params, mass_scale=groups["mass_scale"],
                              inertia_scale=groups["inertia_scale"],
                              com_offset=groups["com_offset_m"], pitch_scale=pitch)  # fmt: skip


def _parse_gains(r: _Reader, table: Any, controllers: Sequence[str]) -> dict[str, dict[str, Any]]:
    from trimule_mj.control import bundled_gains_path, load_gains

    r.keys(table, "gains", CONTROLLERS)
    out: dict[str, dict[str, Any]] = {}
    for c in CONTROLLERS:
        if c not in table:
            continue
        overrides = table[c]
        if c not in controllers:
            raise r.fail(
                f"gains.{c}", overrides, f"{c!r} is not in controllers = {list(controllers)}"
            )
        if not isinstance(overrides, dict) or not overrides:
            raise r.fail(f"gains.{c}", overrides, "must be a non-empty table of active gains")
        plain: dict[str, Any] = {}
        for key, value in overrides.items():
            if isinstance(value, list) and all(_is_number(x) for x in value):
                plain[key] = [float(x) for x in value]
            elif _is_number(value):
                plain[key] = float(value)
            else:
                raise r.fail(f"gains.{c}.{key}", value, "must be a number or a list of numbers")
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
    return Path(__file__).resolve().parents[3] / "studies"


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
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read study spec {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    return parse_study(data, str(path))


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
    axes = [
        np.linspace(d.low, d.high, spec.levels) if spec.levels > 1 else [0.5 * (d.low + d.high)]
        for d in dims
    ]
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
            point["id"] = point_id(point)
            points.append(point)
    ids = [p["id"] for p in points]
    if len(set(ids)) != len(ids):  # pragma: no cover - would need a hash collision
        raise InputError(f"{spec.source}: two points share an id")
    return points


# ----------------------------------------------------------------------------- one point

_CONTEXT: dict[str, Any] = {}
"""Per worker process: the bundled robot, the S path and the bundled gains (loaded once)."""
_RUN_LOCK = threading.Lock()
"""MuJoCo's control callback is process-global: one run at a time per process."""


def _context() -> dict[str, Any]:
    if not _CONTEXT:
        from trimule_mj.path.motion import s_path
        from trimule_mj.plant.robot import load_robot

        _CONTEXT["robot"] = load_robot()
        _CONTEXT["trajectory"] = s_path()
        _CONTEXT["gains"] = {}
    return _CONTEXT


def _bundled_gains(controller: str) -> Any:
    from trimule_mj.control import bundled_gains_path, load_gains

    cache = _context()["gains"]
    if controller not in cache:
        cache[controller] = load_gains(bundled_gains_path(controller), controller)
    return cache[controller]


def point_columns(point: Mapping[str, Any]) -> dict[str, Any]:
    """The point's parameters as flat table columns."""
    row: dict[str, Any] = {
        "id": point["id"],
        "controller": point["controller"],
        "disturbance": point["disturbance"],
        "seed": point["seed"],
        "sample": point["sample"],
        "variant": point["variant"],
        "duration_s": point["duration_s"],
    }
    row.update(point["uncertainty"])
    row["gains"] = _canonical_json(point["gains"])
    return row


def study_point_columns(spec: StudySpec) -> list[str]:
    """The point columns of a study's table, in order."""
    return [*_POINT_KEYS, *(d.column for d in spec.dimensions), "gains"]


def flatten_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """metrics.json as flat columns: motor lists get .1 .2 .3, wrist lists .C .A."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if key in _METRIC_SKIP:
            continue
        if isinstance(value, list | tuple):
            if key == "wrist_rmse_rad" and len(value) == 2:
                suffixes: Sequence[str] = WRIST_SUFFIXES
            elif len(value) == 3:
                suffixes = MOTOR_SUFFIXES
            else:
                suffixes = [str(i) for i in range(len(value))]
            for suffix, v in zip(suffixes, value, strict=False):
                out[f"{key}.{suffix}"] = float(v)
        else:
            out[key] = value
    return out


def run_point(point: Mapping[str, Any]) -> dict[str, Any]:
    """Run one point (a pure function of it) and return its table row.

    The plant is built from the nominal parameters perturbed by the point's uncertainty; the
    controller keeps the nominal model. The row holds :func:`point_columns`, ``status``
    ("ok" or "failed"), ``error`` (the message, "" when ok) and, when ok, every metric of
    metrics.json (:func:`flatten_metrics`). A TriMuleError (a divergence, SimulationError; a
    rejected input, InputError) is caught and recorded; anything else propagates.
    """
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    row = point_columns(point)
    row["status"], row["error"] = "ok", ""
    with _RUN_LOCK:
        ctx = _context()
        robot = ctx["robot"]
        try:
            plant = perturb(robot.params, point["uncertainty"])
            gains = None
            if point["gains"]:
                gains = _bundled_gains(point["controller"]).with_active(**point["gains"])
            spec = RunSpec(point["controller"], point["disturbance"], int(point["seed"]),
                           point["variant"], float(point["duration_s"]), gains,
                           name=f"point {point['id']}")  # fmt: skip
            result = run_closed_loop(robot, ctx["trajectory"], spec, plant_params=plant)
        except TriMuleError as exc:
            row["status"], row["error"] = "failed", f"{type(exc).__name__}: {exc}"
            return row
    row.update(flatten_metrics(result.metrics))
    return row


# ----------------------------------------------------------------------------- the study


@dataclass
class StudyOutcome:
    """What :func:`execute_study` did."""

    table: Path
    points: int
    ok: int
    failed: int
    ran: int
    skipped: int
    unfinished: int
    """Points without a stored result (a worker error, not the run): re-run to retry them."""


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _prepare_out_dir(spec: StudySpec, out: Path, spec_text: str) -> None:
    """Bind ``out`` to the spec (study.json), or refuse a directory that holds another one."""
    meta_path = out / "study.json"
    if meta_path.is_file():
        try:
            meta = json.loads(meta_path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{meta_path}: unreadable study record: {exc}") from None
        if meta.get("spec_hash") != spec.hash():
            raise InputError(
                f"{out} holds study {meta.get('name')!r} with spec hash "
                f"{meta.get('spec_hash')!r}, not {spec.name!r} with spec hash {spec.hash()!r} "
                f"({spec.source}); choose another output directory or delete it"
            )
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError(f"{out} exists and is not a study directory (no study.json); "
                         f"choose another output directory")  # fmt: skip
    (out / "points").mkdir(parents=True, exist_ok=True)
    if not meta_path.is_file():
        meta = {"format": FORMAT_VERSION, "name": spec.name, "spec_hash": spec.hash(),
                "n_points": spec.n_points, "spec": spec.canonical()}  # fmt: skip
        _atomic_write_text(out / "spec.toml", spec_text)
        _atomic_write_text(meta_path, json_text(meta))


def _load_finished(out: Path, points: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Stored rows of this study's points (a missing or unreadable file is not finished)."""
    rows = {}
    for p in points:
        path = out / "points" / f"{p['id']}.json"
        try:
            stored = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(stored, dict) and stored.get("point") == p and "row" in stored:
            rows[p["id"]] = stored["row"]
    return rows


def _store(out: Path, point: Mapping[str, Any], row: Mapping[str, Any]) -> None:
    _atomic_write_text(out / "points" / f"{point['id']}.json",
                       json_text({"point": dict(point), "row": dict(row)}))  # fmt: skip


def _open_client(scheduler: str | None, workers: int | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise TriMuleError(f"trimule study needs Dask distributed ({exc}); "
                           "pip install 'dask[distributed]'") from None  # fmt: skip
    try:
        if scheduler:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None
        # No dashboard; the scheduler's HTTP server (health, metrics) still starts: on a
        # free loopback port rather than on 8787, which another cluster may hold.
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})  # fmt: skip
        try:
            return Client(cluster), cluster
        except BaseException:
            cluster.close()
            raise
    except (OSError, TimeoutError, ValueError) as exc:
        where = f"the scheduler at {scheduler}" if scheduler else "a local Dask cluster"
        raise TriMuleError(f"cannot start or reach {where}: {exc}") from None


def execute_study(
    spec_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> StudyOutcome:
    """Run the points of a study not yet finished in ``out_dir``, then assemble its outputs.

    Args:
        spec_path: the spec (a path, or the name of a bundled study).
        out_dir: the study directory (created; must be empty or hold this same spec).
        scheduler: address of a running Dask scheduler; None starts a loopback LocalCluster.
        workers: worker processes of the LocalCluster (default: one per CPU).
        progress: show a tqdm bar (done, failed) on stderr.

    Raises:
        InputError: a bad spec or option, or a directory holding another spec (nothing runs).
        TriMuleError: the cluster could not be started or reached.
    """
    spec = load_study(spec_path)
    if workers is not None and (not _is_int(workers) or workers <= 0):
        raise InputError(f"workers = {workers!r}: must be a positive integer")
    if workers is not None and scheduler:
        raise InputError(f"workers = {workers!r} sizes the local cluster only; it cannot be "
                         f"used with scheduler = {scheduler!r}")  # fmt: skip
    out = Path(out_dir)
    spec_text = resolve_spec_path(spec_path).read_text()
    points = expand_points(spec)
    _prepare_out_dir(spec, out, spec_text)
    finished = _load_finished(out, points)
    todo = [p for p in points if p["id"] not in finished]
    transient: dict[str, dict[str, Any]] = {}
    wall0 = time.perf_counter()
    failed_before = sum(r.get("status") != "ok" for r in finished.values())
    if todo:
        transient = _run_points(todo, out, spec, scheduler, workers, progress,
                                len(finished), failed_before)  # fmt: skip
    rows = {**_load_finished(out, points)}
    for pid, row in transient.items():
        rows.setdefault(pid, row)
    ordered = [rows[p["id"]] for p in sorted(points, key=lambda p: p["id"]) if p["id"] in rows]
    table = write_outputs(out, spec, ordered)
    n_failed = sum(r["status"] != "ok" for r in ordered)
    outcome = StudyOutcome(
        table=table, points=len(points), ok=len(ordered) - n_failed, failed=n_failed,
        ran=len(todo) - len(transient), skipped=len(finished), unfinished=len(transient),
    )  # fmt: skip
    summary = {
        "name": spec.name, "spec_hash": spec.hash(), "points": outcome.points, "ok": outcome.ok,
        "failed": outcome.failed, "ran": outcome.ran, "skipped": outcome.skipped,
        "unfinished": outcome.unfinished, "wall_time_s": time.perf_counter() - wall0,
        "table": table.name,
    }  # fmt: skip
    _atomic_write_text(out / "summary.json", json_text(summary))
    return outcome


def run_study(
    spec_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> Path:
    """Run a study (see :func:`execute_study`); returns the path of ``results.parquet``."""
    return execute_study(spec_path, out_dir, scheduler, workers, progress).table


def _run_points(
    todo: Sequence[dict[str, Any]], out: Path, spec: StudySpec, scheduler: str | None,
    workers: int | None, progress: bool, done_before: int, failed_before: int,
) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Submit ``todo``, store each row as it arrives; returns rows of points that had a worker
    error (not stored, so a re-run retries them)."""
    from distributed import as_completed
    from tqdm import tqdm

    client, cluster = _open_client(scheduler, workers)
    transient: dict[str, dict[str, Any]] = {}
    failed = failed_before
    bar = tqdm(total=spec.n_points, initial=done_before, desc=spec.name, unit="point",
               file=sys.stderr, disable=not progress, dynamic_ncols=True)  # fmt: skip
    bar.set_postfix(failed=failed)
    try:
        futures = client.map(run_point, todo, key=[f"trimule-point-{p['id']}" for p in todo],
                             pure=False)  # fmt: skip
        by_key = {f.key: p for f, p in zip(futures, todo, strict=True)}
        for future in as_completed(futures):
            point = by_key[future.key]
            try:
                row = future.result()
            except Exception as exc:  # a worker died or a bug: not the run's own failure
                row = point_columns(point)
                row["status"] = "failed"
                row["error"] = f"worker error, not stored (re-run to retry): " \
                               f"{type(exc).__name__}: {exc}"  # fmt: skip
                transient[point["id"]] = row
            else:
                _store(out, point, row)
            future.release()
            failed += row["status"] != "ok"
            bar.update(1)
            bar.set_postfix(failed=failed)
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return transient


# ----------------------------------------------------------------------------- outputs


def table_columns(rows: Sequence[Mapping[str, Any]], point_cols: Sequence[str]) -> list[str]:
    """Columns of the table: the point's, status and error, every metric (METRIC_COLUMNS,
    then any further metric a row holds, in order of appearance)."""
    fixed = {*point_cols, "status", "error", *METRIC_COLUMNS}
    extra: dict[str, None] = {}
    for row in rows:
        for key in row:
            if key not in fixed:
                extra.setdefault(key, None)
    return [*point_cols, "status", "error", *METRIC_COLUMNS, *extra]


_STRING_COLS = ("id", "controller", "disturbance", "variant", "gains", "status", "error")
_INT_COLS = ("seed", "sample")


def write_table(out: Path, rows: Sequence[Mapping[str, Any]], point_cols: Sequence[str]) -> Path:
    """``results.parquet`` (pyarrow) and ``results.csv`` (the csv module) of ``rows``.

    Columns: strings (id, controller, disturbance, variant, gains as JSON, status, error),
    int64 (seed, sample), float64 (the rest); a metric of a failed point is null (empty in
    the CSV). Floats in the CSV are written with repr, so they read back bit for bit.
    """
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = table_columns(rows, point_cols)
    arrays = {}
    for c in cols:
        values = [row.get(c) for row in rows]
        if c in _STRING_COLS:
            typ = pa.string()
        elif c in _INT_COLS:
            typ = pa.int64()
        else:
            typ = pa.float64()
            values = [None if v is None else float(v) for v in values]
        arrays[c] = pa.array(values, type=typ)
    table = pa.table(arrays) if cols else pa.table({})
    parquet = out / "results.parquet"
    tmp = out / f".results.parquet.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, parquet)

    tmp_csv = out / f".results.csv.{os.getpid()}.tmp"
    with tmp_csv.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(cols)
        for row in rows:
            writer.writerow(["" if row.get(c) is None else
                             repr(float(row[c])) if c not in _STRING_COLS + _INT_COLS
                             else row[c] for c in cols])  # fmt: skip
    os.replace(tmp_csv, out / "results.csv")
    return parquet


def read_table(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a ``results.parquet`` as dicts (pyarrow only)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def _max_err(row: Mapping[str, Any]) -> float | None:
    values = [row.get(f"max_abs_err_rad.{s}") for s in MOTOR_SUFFIXES]
    if any(v is None for v in values):
        return None
    return max(float(v) for v in values if v is not None)


def write_outputs(out: Path, spec: StudySpec, rows: Sequence[Mapping[str, Any]]) -> Path:
    """The table, figures/, worst.md of a study's rows (sorted by id); returns the parquet."""
    table = write_table(out, rows, study_point_columns(spec))
    (out / "figures").mkdir(exist_ok=True)
    distribution_figure(spec, rows, "rmse_rad_all", "RMSE over the three motors (rad)",
                        out / "figures" / "rmse_rad_all.png")  # fmt: skip
    distribution_figure(spec, rows, "max_abs_err_rad", "max |e| over the three motors (rad)",
                        out / "figures" / "max_abs_err_rad.png")  # fmt: skip
    _atomic_write_text(out / "worst.md", worst_cases_markdown(spec, rows))
    return table


def _metric(row: Mapping[str, Any], metric: str) -> float | None:
    if metric == "max_abs_err_rad":
        return _max_err(row)
    v = row.get(metric)
    return None if v is None else float(v)


def distribution_figure(
    spec: StudySpec, rows: Sequence[Mapping[str, Any]], metric: str, label: str, path: Path
) -> None:
    """Box plot of ``metric`` per controller, one panel per disturbance (ok points only)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = len(spec.disturbances)
    fig = Figure(figsize=(max(4.0, 1.6 * len(spec.controllers)) * n, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(1, n, sharey=True, squeeze=False)[0])
    positive = True
    for ax, dist in zip(axes, spec.disturbances, strict=True):
        data, names = [], []
        for i, c in enumerate(spec.controllers):
            sel = [r for r in rows if r["controller"] == c and r["disturbance"] == dist]
            values = [
                v for r in sel if r["status"] == "ok" and (v := _metric(r, metric)) is not None
            ]
            failed = sum(r["status"] != "ok" for r in sel)
            names.append(f"{c}\nn={len(values)}" + (f", {failed} failed" if failed else ""))
            data.append(values)
            positive &= all(v > 0 for v in values)
            if values:
                ax.boxplot([values], positions=[i], widths=0.5, showfliers=False)
                jitter = np.random.default_rng(i).uniform(-0.12, 0.12, len(values))
                ax.plot(i + jitter, values, ".", ms=3, alpha=0.5, color="tab:blue")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names)
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.set_title(f"{spec.name}: {dist}")
        ax.grid(alpha=0.3, axis="y")
    if positive and any(r["status"] == "ok" for r in rows):
        axes[0].set_yscale("log")
    axes[0].set_ylabel(label)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    os.replace(tmp, path)


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def worst_cases_markdown(spec: StudySpec, rows: Sequence[Mapping[str, Any]]) -> str:
    """worst.md: per-controller summary, the largest rmse_rad_all per controller, failures."""
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    lines = [f"# Study {spec.name}: worst cases", "",
             f"{len(rows)} points ({len(spec.controllers)} controllers x {len(spec.disturbances)} "
             f"disturbances x {len(spec.seeds)} seeds x {spec.samples} plants, uncertainty mode "
             f"{spec.mode!r}, {spec.duration_s:g} s each): {len(ok)} ok, {len(failed)} failed. "
             "Errors are in motor-angle rad (docs/metrics.md).", "",
             "| controller | disturbance | ok | failed | median rmse_rad_all | max rmse_rad_all "
             "| max max abs e |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for c in spec.controllers:
        for d in spec.disturbances:
            sel = [r for r in rows if r["controller"] == c and r["disturbance"] == d]
            vals = [r["rmse_rad_all"] for r in sel if r["status"] == "ok"]
            errs = [e for r in sel if r["status"] == "ok" and (e := _max_err(r)) is not None]
            nf = sum(r["status"] != "ok" for r in sel)
            stats = (f"{np.median(vals):.4g} | {max(vals):.4g} | {max(errs):.4g}" if vals and errs
                     else "- | - | -")  # fmt: skip
            lines.append(f"| {c} | {d} | {len(vals)} | {nf} | {stats} |")
    unc_cols = [d.column for d in spec.dimensions]
    samples_shown: set[int] = set()
    for c in spec.controllers:
        mine = [r for r in ok if r["controller"] == c]
        worst = sorted(mine, key=lambda r: (-r["rmse_rad_all"], r["id"]))[:WORST_PER_CONTROLLER]
        lines += ["", f"## {c}: largest rmse_rad_all", ""]
        if not worst:
            lines.append("No point of this controller finished.")
            continue
        lines += ["| id | disturbance | seed | plant | rmse_rad_all | max abs e |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for r in worst:
            lines.append(f"| {r['id']} | {r['disturbance']} | {r['seed']} | {r['sample']} "
                         f"| {r['rmse_rad_all']:.5g} | {_max_err(r):.5g} |")  # fmt: skip
            samples_shown.add(int(r["sample"]))
    lines += ["", "## Failed points", ""]
    if not failed:
        lines.append("None.")
    else:
        lines += ["| id | controller | disturbance | seed | plant | error |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for r in sorted(failed, key=lambda r: (r["controller"], r["id"])):
            lines.append(f"| {r['id']} | {r['controller']} | {r['disturbance']} | {r['seed']} "
                         f"| {r['sample']} | {_cell(r['error'])} |")  # fmt: skip
            samples_shown.add(int(r["sample"]))
    if unc_cols and samples_shown:
        lines += ["", "## The plants above", "",
                  "| plant | " + " | ".join(unc_cols) + " |",
                  "|---|" + "---|" * len(unc_cols)]  # fmt: skip
        by_sample = {int(r["sample"]): r for r in rows}
        for s in sorted(samples_shown):
            r = by_sample[s]
            lines.append(f"| {s} | " + " | ".join(f"{r[c]:.6g}" for c in unc_cols) + " |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``trimule study SPEC [--out DIR] [--scheduler ADDRESS] [--workers N]``."""
    from trimule_mj.argtypes import int_at_least

    parser.add_argument("spec", metavar="SPEC",
                        help="study spec (TOML), or the name of a bundled study: "
                             "robustness, small")  # fmt: skip
    parser.add_argument("--out", default=None,
                        help="study directory (default out/studies/<name>); re-running into "
                             "it runs only the points not yet finished")  # fmt: skip
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                             "(default: a local cluster on 127.0.0.1)")  # fmt: skip
    parser.add_argument(
        "--workers",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help="worker processes of the local cluster (default: one per CPU)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main_study(args: argparse.Namespace) -> int:
    """``trimule study``: 2 on bad input, 1 if the study could not run (or some points could
    not be run by a worker), 0 otherwise, even when some points failed."""
    try:
        spec = load_study(args.spec)
        out = Path(args.out) if args.out else Path("out") / "studies" / spec.name
        result = execute_study(args.spec, out, scheduler=args.scheduler, workers=args.workers,
                               progress=not getattr(args, "no_progress", False))  # fmt: skip
    except InputError as exc:
        print(f"trimule study: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("trimule study: interrupted; the finished points are kept, re-run the same "
              "command to run the others", file=sys.stderr)  # fmt: skip
        return 130
    except (TriMuleError, OSError) as exc:
        print(f"trimule study: failed: {exc}", file=sys.stderr)
        return 1
    print(f"study {spec.name}: {result.points} points, {result.ok} ok, {result.failed} failed "
          f"({result.ran} run now, {result.skipped} already finished)")  # fmt: skip
    if result.failed:
        print(f"{result.failed} points failed; see {out / 'worst.md'}")
    print(f"wrote {result.table} and {out / 'results.csv'}")
    if result.unfinished:
        print(f"trimule study: failed: {result.unfinished} points could not be run by a worker; "
              "re-run the same command to retry them", file=sys.stderr)  # fmt: skip
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m trimule_mj.experiments.study SPEC ...`` (the same as ``trimule study``)."""
    parser = argparse.ArgumentParser(prog="trimule study", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main_study(parser.parse_args(argv))


if __name__ == "__main__":
    # Run the imported module's main, so that workers unpickle
    # trimule_mj.experiments.study.run_point by reference instead of a copy of this __main__ module.
    from trimule_mj.experiments.study import main as _main

    sys.exit(_main())
