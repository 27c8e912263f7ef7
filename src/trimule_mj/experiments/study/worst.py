"""A study's worst.md: the per-controller summary, the worst points, the failures and the
plants they ran on."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from trimule_mj.experiments.study.schema import UNCERTAINTY
from trimule_mj.experiments.study.spec import StudySpec
from trimule_mj.experiments.study.uncertainty import Dimension
from trimule_mj.sim.metrics import METRIC

WORST_PER_CONTROLLER = 5
"""Rows of worst.md per controller."""


def max_abs_err(row: Mapping[str, Any]) -> float | None:
    """The largest max |e| over the three motors of a row (None if a motor's is missing),
    as the declaration reduces it (:meth:`trimule_mj.sim.metrics.Metric.row_value`)."""
    return METRIC["max_abs_err_rad"].row_value(row)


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
            errs = [e for r in sel if r["status"] == "ok" and (e := max_abs_err(r)) is not None]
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
            err = max_abs_err(r)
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
