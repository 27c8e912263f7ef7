"""A study spec: the validated :class:`StudySpec`, read from its TOML file (docs/studies.md).

The keys and their single checks are :mod:`.schema`'s; the plants are :mod:`.uncertainty`'s,
the laws, seeds, drives and gains :mod:`.sweep`'s. :func:`parse_study` checks how they go
together; :mod:`.points` expands a spec into its points.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from trimule_mj.errors import InputError
from trimule_mj.experiments.study.schema import MAX_POINTS, STUDY
from trimule_mj.experiments.study.sweep import parse_drives, parse_gains, parse_laws, parse_seeds
from trimule_mj.experiments.study.uncertainty import (
    PLANT_MODEL_KINDS,
    Dimension,
    parse_uncertainty,
)
from trimule_mj.names import DISTURBANCES, paper_name_hint
from trimule_mj.sim.spec import check_settle
from trimule_mj.tomlfile import TomlReader, read_toml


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
    model: str = ""
    friction_ff: bool = False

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
            **({"model": self.model} if self.model else {}),
            **({"friction_ff": True} if self.friction_ff else {}),
        }

    def hash(self) -> str:
        """A short hash of :meth:`canonical` (what a study directory is bound to)."""
        return digest(self.canonical(), 16)

    @property
    def n_points(self) -> int:
        per_drive = len(self.controllers) * len(self.disturbances) * len(self.seeds)
        return per_drive * self.samples * len(self.drives)


def digest(obj: Any, length: int) -> str:
    """The first ``length`` hex digits of the SHA-256 of ``obj``'s :func:`canonical_json`."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def canonical_json(obj: Any) -> str:
    """``obj`` as JSON with sorted keys and no spaces (NaN refused): what a hash is taken of."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def parse_study(data: Mapping[str, Any], source: str = "<study>") -> StudySpec:
    """Validate a parsed study document (see ``docs/studies.md``) before any run. No user code
    runs: a user law's file must exist, and is loaded when the study starts
    (:func:`trimule_mj.experiments.study.execution.load_laws`).

    Raises:
        InputError: naming the key and the value of the first problem found.
    """
    r = TomlReader(source)
    _refuse_paper_names(r, data.get("disturbances"))
    doc = r.fields(dict(data), "", STUDY)
    laws = parse_laws(r, doc.get("law"), source)
    controllers = (*doc["controllers"], *laws)
    seeds = parse_seeds(r, doc["seeds"])
    duration = _duration(r, doc)
    mode, samples, sample_seed, levels, dims = parse_uncertainty(r, doc.get("uncertainty"))
    damped = any(d.kind in PLANT_MODEL_KINDS for d in dims)
    plant = doc["plant"]
    if plant != "nominal" and damped:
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
    drives = parse_drives(r, doc["drive"], source)
    if drives != ("ideal",) and damped:
        raise r.fail(
            "drive",
            doc["drive"],
            'expected "ideal" with uncertainty.motor_damping '
            "(the damping is added to the ideal drive's slides)",
        )
    gains = parse_gains(r, doc["gains"], controllers)
    model, friction_ff = parse_model(r, doc["model"], doc["friction_ff"], source)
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
        model,
        friction_ff,
    )
    _check_size(spec)
    return spec


def parse_model(r: TomlReader, value: Any, friction_ff: Any, source: str) -> tuple[str, bool]:
    """``model`` (an identified model file, relative to the spec, checked now and kept as its
    absolute path; "": the nominal model) and ``friction_ff`` (a bool that needs a model)."""
    from trimule_mj.model.identified import load_identified

    if not isinstance(friction_ff, bool):
        raise r.fail("friction_ff", friction_ff, "expected true or false")
    if not isinstance(value, str):
        raise r.fail("model", value, "expected an identified model file, identified.toml")
    if not value:
        if friction_ff:
            raise r.fail("friction_ff", friction_ff, "expected false without a model")
        return "", False
    path = Path(value) if Path(value).is_absolute() else Path(source).parent / value
    try:
        load_identified(path)
    except InputError as exc:
        raise r.fail("model", value, f"the model file is refused: {exc}") from None
    return str(path.resolve()), friction_ff


def _refuse_paper_names(r: TomlReader, named: Any) -> None:
    """A disturbance named as the paper writes it gets the package's name in its message."""
    for name in named if isinstance(named, list) else []:
        if name not in DISTURBANCES and paper_name_hint(name):
            raise r.fail(
                "disturbances",
                named,
                f"unknown name {name!r}; expected one of {list(DISTURBANCES)}"
                + paper_name_hint(name),
            )


def _duration(r: TomlReader, doc: Mapping[str, Any]) -> float:
    """``duration_s`` as given (the whole S path without it): at least one control tick and at
    most the path."""
    from trimule_mj.path.motion import s_path
    from trimule_mj.sim.metrics import CONTROL_DT

    path_duration = float(s_path().duration)
    duration = doc.get("duration_s", path_duration)
    if duration < CONTROL_DT:
        raise r.fail("duration_s", duration, f"expected at least one control tick ({CONTROL_DT} s)")
    if duration > path_duration:
        raise r.fail("duration_s", duration, f"exceeds the S path's {path_duration} s")
    return duration


def _check_size(spec: StudySpec) -> None:
    """At most :data:`.schema.MAX_POINTS` points, all the dimensions multiplied."""
    if spec.n_points > MAX_POINTS:
        raise InputError(
            f"{spec.source}: the study has {spec.n_points} points ({len(spec.drives)} drives x "
            f"{len(spec.controllers)} controllers x "
            f"{len(spec.disturbances)} disturbances x {len(spec.seeds)} seeds x "
            f"{spec.samples} samples), more than {MAX_POINTS}; lower uncertainty.levels or "
            "uncertainty.samples"
        )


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
