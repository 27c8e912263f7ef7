"""A study's outputs: the table (Parquet + CSV), the figures and worst.md."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from trimule_mj.experiments.study.columns import (
    INT_COLUMNS,
    STRING_COLUMNS,
    study_point_columns,
    table_columns,
)
from trimule_mj.experiments.study.spec import StudySpec
from trimule_mj.experiments.study.worst import worst_cases_markdown
from trimule_mj.outputs import atomic_write_text
from trimule_mj.sim.metrics import METRIC

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# ----------------------------------------------------------------------------- outputs


def write_table(out: Path, rows: Sequence[Mapping[str, Any]], point_cols: Sequence[str]) -> Path:
    """``results.parquet`` (pyarrow) and ``results.csv`` (the csv module) of ``rows``.

    Columns: strings (id, controller, disturbance, variant, plant, drive, gain_set, gains as
    JSON, status, error, undefined), int64 (seed, sample), float64 (the rest); a metric of a
    failed point, or one its run left undefined (the ``undefined`` column says why), is null
    (empty in the CSV).
    Floats in the CSV are written with repr, so they read back bit for bit.
    """
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = table_columns(rows, point_cols)
    arrays = {}
    for c in cols:
        values = [row.get(c) for row in rows]
        if c in STRING_COLUMNS:
            typ = pa.string()
        elif c in INT_COLUMNS:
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
            writer.writerow(
                [
                    ""
                    if row.get(c) is None
                    else repr(float(row[c]))
                    if c not in STRING_COLUMNS + INT_COLUMNS
                    else row[c]
                    for c in cols
                ]
            )
    os.replace(tmp_csv, out / "results.csv")
    return parquet


def read_table(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a ``results.parquet`` as dicts (pyarrow only)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def write_outputs(out: Path, spec: StudySpec, rows: Sequence[Mapping[str, Any]]) -> Path:
    """The table, figures/, worst.md of a study's rows (sorted by id); returns the parquet."""
    table = write_table(out, rows, study_point_columns(spec))
    (out / "figures").mkdir(exist_ok=True)
    distribution_figure(
        spec,
        rows,
        "rmse_rad_all",
        "RMSE over the three motors (rad)",
        out / "figures" / "rmse_rad_all.png",
    )
    distribution_figure(
        spec,
        rows,
        "max_abs_err_rad",
        "max |e| over the three motors (rad)",
        out / "figures" / "max_abs_err_rad.png",
    )
    atomic_write_text(out / "worst.md", worst_cases_markdown(spec, rows))
    return table


def _metric(row: Mapping[str, Any], metric: str) -> float | None:
    return METRIC[metric].row_value(row)


def distribution_figure(
    spec: StudySpec,
    rows: Sequence[Mapping[str, Any]],
    metric: str,
    label: str,
    path: Path | None = None,
) -> Figure:
    """Box plot of ``metric`` per controller (in the metric's unit, named by ``label``), one
    panel per disturbance (ok points only), the study named in the figure's title; written
    to ``path`` (PNG, atomically) if given. Returns the matplotlib Figure, its layout fitted
    (:func:`trimule_mj.plotting.fit_layout`)."""
    from trimule_mj.plotting import fit_layout, new_figure, save_figure

    n = len(spec.disturbances)
    fig = new_figure((max(4.0, 1.6 * len(spec.controllers)) * n, 4.5), dpi=110)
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
        ax.set_title(dist)
        ax.grid(alpha=0.3, axis="y")
    if positive and any(r["status"] == "ok" for r in rows):
        axes[0].set_yscale("log")
    axes[0].set_ylabel(label)
    fig.suptitle(f"Study {spec.name}: {label} per controller and disturbance")
    fit_layout(fig)
    if path is not None:
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        save_figure(fig, tmp)
        os.replace(tmp, path)
    return fig
