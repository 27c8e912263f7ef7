"""A study's uncertainty dimensions: the ``[uncertainty]`` table read into :class:`Dimension`\\ s,
every range checked for the plants it makes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.experiments.study.schema import MAX_POINTS
from trimule_mj.parameters import (
    PART_NAMES,
    TRIMULE,
    TriMuleParameters,
    check_com_offsets,
    perturb,
)
from trimule_mj.tomlfile import TomlReader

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


def parse_uncertainty(
    r: TomlReader, table: Mapping[str, Any] | None
) -> tuple[str, int, int | None, int | None, tuple[Dimension, ...]]:
    """The checked ``[uncertainty]`` table (:data:`.schema.UNCERTAINTY`): what its mode needs,
    as (mode, samples, sample seed, levels, dimensions); ``("none", 1, None, None, ())``
    without the table (the nominal plant)."""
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
