"""A study's outputs: the table (Parquet + CSV), the figures and worst.md."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from trimule_mj.experiments.study.columns import (
    INT_COLUMNS,
    MOTOR_SUFFIXES,
    STRING_COLUMNS,
    study_point_columns,
    table_columns,
)
from trimule_mj.experiments.study.schema import UNCERTAINTY
from trimule_mj.experiments.study.spec import StudySpec
from trimule_mj.experiments.study.uncertainty import Dimension
from trimule_mj.outputs import atomic_write_text

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# ----------------------------------------------------------------------------- outputs


WORST_PER_CONTROLLER = 5
"""Rows of worst.md per controller."""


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


def _max_err(row: Mapping[str, Any]) -> float | None:
    values = [row.get(f"max_abs_err_rad.{s}") for s in MOTOR_SUFFIXES]
    if any(v is None for v in values):
        return None
    return max(float(v) for v in values if v is not None)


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
    if metric == "max_abs_err_rad":
        return _max_err(row)
    v = row.get(metric)
    return None if v is None else float(v)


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


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def dimension_header(d: Dimension) -> str:
    """A worst.md header for an uncertainty dimension's column, with its unit when its name
    does not carry it (``motor_damping (N m s/rad)``; ``com_offset_m.osc``; factors bare)."""
    unit = UNCERTAINTY[d.kind].unit
    return f"{d.column} ({unit})" if unit and not d.kind.endswith(f"_{unit}") else d.column


def undefined_reasons(rows: Sequence[Mapping[str, Any]]) -> dict[str, tuple[int, str]]:
    """Per metric left undefined by some ok rows (their ``undefined`` column): how many rows,
    and the reason (the first row's)."""
    out: dict[str, tuple[int, str]] = {}
    for row in rows:
        if row.get("status") != "ok" or not row.get("undefined"):
            continue
        for item in str(row["undefined"]).split("; "):
            name, _, why = item.partition(": ")
            count, first = out.get(name, (0, why))
            out[name] = (count + 1, first)
    return out


def worst_cases_markdown(spec: StudySpec, rows: Sequence[Mapping[str, Any]]) -> str:
    """worst.md: per-controller summary, the largest rmse_rad_all per controller, failures,
    and the plants (uncertainty samples) they ran on; a metric some runs left undefined is
    named with its reason (its cells in results.csv are empty, never 0)."""
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    lines = [
        f"# Study {spec.name}: worst cases",
        "",
        f"{len(rows)} points ({len(spec.controllers)} controllers x {len(spec.disturbances)} "
        f"disturbances x {len(spec.seeds)} seeds x {spec.samples} plants, uncertainty mode "
        f"{spec.mode!r} on the {spec.plant} plant, {spec.duration_s:g} s each): {len(ok)} ok, "
        f"{len(failed)} failed. Errors are in motor-angle rad (docs/metrics.md); `sample` is "
        "the index of the uncertainty sample, the same plant for every controller, "
        "disturbance and seed.",
    ]
    for name, (count, why) in undefined_reasons(ok).items():
        lines += [
            "",
            f"{name}: undefined for {count} of the {len(ok)} ok points, so absent from "
            f"results.csv, never 0 (its `undefined` column says why): {why}.",
        ]
    lines += ["", *_summary_table(spec, rows)]
    samples_shown: set[int] = set()
    lines += _worst_sections(spec, ok, samples_shown)
    lines += _failed_section(failed, samples_shown)
    lines += _plants_section(spec, rows, samples_shown)
    return "\n".join(lines) + "\n"


def _summary_table(spec: StudySpec, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """worst.md's table of ok and failed points and their errors, per controller and
    disturbance."""
    lines = [
        "| controller | disturbance | ok | failed | median rmse_rad_all (rad) "
        "| max rmse_rad_all (rad) | largest max abs e (rad) |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in spec.controllers:
        for d in spec.disturbances:
            sel = [r for r in rows if r["controller"] == c and r["disturbance"] == d]
            vals = [r["rmse_rad_all"] for r in sel if r["status"] == "ok"]
            errs = [e for r in sel if r["status"] == "ok" and (e := _max_err(r)) is not None]
            nf = sum(r["status"] != "ok" for r in sel)
            stats = (
                f"{np.median(vals):.4g} | {max(vals):.4g} | {max(errs):.4g}"
                if vals and errs
                else "- | - | -"
            )
            lines.append(f"| {c} | {d} | {len(vals)} | {nf} | {stats} |")
    return lines


def _worst_sections(
    spec: StudySpec, ok: Sequence[Mapping[str, Any]], samples_shown: set[int]
) -> list[str]:
    """One section per controller: its :data:`WORST_PER_CONTROLLER` largest rmse_rad_all; adds
    their samples to ``samples_shown``."""
    lines: list[str] = []
    for c in spec.controllers:
        mine = [r for r in ok if r["controller"] == c]
        worst = sorted(mine, key=lambda r: (-r["rmse_rad_all"], r["id"]))[:WORST_PER_CONTROLLER]
        lines += ["", f"## {c}: largest rmse_rad_all", ""]
        if not worst:
            lines.append("No point of this controller finished.")
            continue
        lines += [
            "| id | disturbance | seed | sample | rmse_rad_all (rad) | max abs e (rad) |",
            "|---|---|---|---|---|---|",
        ]
        for r in worst:
            err = _max_err(r)
            lines.append(
                f"| {r['id']} | {r['disturbance']} | {r['seed']} | {r['sample']} "
                f"| {r['rmse_rad_all']:.5g} | {'-' if err is None else f'{err:.5g}'} |"
            )
            samples_shown.add(int(r["sample"]))
    return lines


def _failed_section(failed: Sequence[Mapping[str, Any]], samples_shown: set[int]) -> list[str]:
    """The failed points and their messages; adds their samples to ``samples_shown``."""
    lines = ["", "## Failed points", ""]
    if not failed:
        return [*lines, "None."]
    lines += [
        "| id | controller | disturbance | seed | sample | error |",
        "|---|---|---|---|---|---|",
    ]
    for r in sorted(failed, key=lambda r: (r["controller"], r["id"])):
        lines.append(
            f"| {r['id']} | {r['controller']} | {r['disturbance']} | {r['seed']} "
            f"| {r['sample']} | {_cell(r['error'])} |"
        )
        samples_shown.add(int(r["sample"]))
    return lines


def _plants_section(
    spec: StudySpec, rows: Sequence[Mapping[str, Any]], samples_shown: set[int]
) -> list[str]:
    """The uncertainty values of the samples shown above (none without dimensions)."""
    if not spec.dimensions or not samples_shown:
        return []
    lines = [
        "",
        "## The plants above",
        "",
        "| sample | " + " | ".join(dimension_header(d) for d in spec.dimensions) + " |",
        "|---|" + "---|" * len(spec.dimensions),
    ]
    by_sample = {int(r["sample"]): r for r in rows}
    for n in sorted(samples_shown):
        r = by_sample[n]
        lines.append(f"| {n} | " + " | ".join(f"{r[d.column]:.6g}" for d in spec.dimensions) + " |")
    return lines
