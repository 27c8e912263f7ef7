"""The columns of a study's table: the point's, the row's outcome and the metrics (derived from
:data:`trimule_mj.sim.metrics.METRICS`), and the type each is written with."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from trimule_mj.experiments.study.spec import StudySpec
from trimule_mj.sim.metrics import METRICS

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
"""The point's columns before its uncertainty values (:func:`study_point_columns`)."""
TIME_COLUMNS = tuple(c for m in METRICS if m.kind == "time" for c in m.columns)
"""Metric columns that measure wall time: they differ between two runs of the same point."""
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
ROW_TEXT_COLUMNS = ("status", "error", "undefined")
"""A row's outcome: ``ok`` or ``failed``, the failure's message, the undefined metrics' reasons."""
STRING_COLUMNS = (
    "id",
    "controller",
    "disturbance",
    "variant",
    "plant",
    "drive",
    "gain_set",
    "gains",
    *ROW_TEXT_COLUMNS,
)
"""The columns written as strings (``gains`` as JSON)."""
INT_COLUMNS = ("seed", "sample")
"""The columns written as int64; every other column is float64."""


def study_point_columns(spec: StudySpec) -> list[str]:
    """The point columns of a study's table, in order."""
    return [*POINT_KEYS, *(d.column for d in spec.dimensions), "gains"]


def table_columns(rows: Sequence[Mapping[str, Any]], point_cols: Sequence[str]) -> list[str]:
    """Columns of the table: the point's, status, error and undefined (the metrics the run
    left undefined, with their reasons: their cells are empty), every metric
    (METRIC_COLUMNS, then any further metric a row holds, in order of appearance)."""
    fixed = {*point_cols, *ROW_TEXT_COLUMNS, *METRIC_COLUMNS}
    extra: dict[str, None] = {}
    for row in rows:
        for key in row:
            if key not in fixed:
                extra.setdefault(key, None)
    return [*point_cols, *ROW_TEXT_COLUMNS, *METRIC_COLUMNS, *extra]
