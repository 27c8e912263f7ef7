"""The report's damping section: where Fig. 9's claim holds, from a finished damping study."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from trimule_mj.experiments.case_study import (
    ROBUST_SPREAD,
)
from trimule_mj.experiments.report.common import no_study, number
from trimule_mj.experiments.report.inputs import ReportInputs


def damping_section(summary: Mapping[str, Any], figures: Mapping[str, str]) -> list[str]:
    """Fig. 9's discussion: where the "relatively small difference" holds against damping."""
    L = ["### Fig. 9, continued: where the damping claim holds", ""]
    study = summary.get("damping_study")
    if study is None:
        return L + no_study("damping", "damping sweep", "--damping-study")
    ratios = study["ratios"]
    L += [
        f"![damping sweep](figures/{figures['damping']})",
        "",
        "*Damping sweep: each law's RMSE with an unmodelled viscous damping on every motor "
        "divided by its plain-dis1 RMSE (seed mean, shaded 95 % interval) against the "
        f'damping; the paper\'s "relatively small difference" is read as a ratio up to '
        f"{ROBUST_SPREAD:g} (dashed), dis2's 0.01 N m s/rad is dotted.*",
        "",
        f"From the study in `{study['folder']}` (dis1 noise plus the damping on the three "
        "motors only; dis2 also damps the wrist):",
        "",
        "| law | seeds | ratio at the largest level | largest damping with ratio <= "
        f"{ROBUST_SPREAD:g} (N m s/rad) | crossing, interpolated (N m s/rad) |",
        "|---|---|---|---|---|",
    ]
    for law, r in ratios.items():
        if r["threshold"] is None:
            where = f"none: already {r['ratio'][0]:.3g} at {r['damping'][0]:.3g}"
        elif r["holds_over_grid"]:
            where = f">= {r['threshold']:.3g} (holds over the whole grid)"
        else:
            where = f"{r['threshold']:.3g}"
        L.append(
            f"| {law} | {r['seeds']} | {r['ratio'][-1]:.3g} at {r['damping'][-1]:.3g} "
            f"| {where} | {number(r['crossing'])} |"
        )
    msmc = ratios.get("msmc")
    if msmc is not None:
        where = (
            "over the whole grid"
            if msmc["holds_over_grid"]
            else f"up to {number(msmc['threshold'])} N m s/rad on the grid (the ratio crosses "
            f"{ROBUST_SPREAD:g} near {number(msmc['crossing'])} N m s/rad)"
        )
        at = msmc["ratio"][msmc["damping"].index(max(msmc["damping"]))]
        whole = [law for law, r in ratios.items() if r["holds_over_grid"]]
        L += [
            "",
            f'So the paper\'s "relatively small difference" for MSMC holds {where}; '
            f"at the largest level, {max(msmc['damping']):.3g} N m s/rad (dis2's motor "
            f"damping), MSMC's RMSE is {at:.3g} times its dis1 RMSE. Over the whole grid the "
            f"ratio stays within {ROBUST_SPREAD:g} for: {', '.join(whole) or 'no law'}."
            + _integrators(whole),
        ]
    return L + [""]


def _integrators(laws: list[str]) -> str:
    """The sentence saying that the laws whose ratio holds over the whole grid are exactly
    those that integrate the error (each law's declared ``integrator``); "" otherwise."""
    from trimule_mj.control.registry import integrating_laws

    integrating = integrating_laws()
    if not laws or set(laws) != set(integrating):
        return ""
    subject = (
        "It integrates"
        if len(laws) == 1
        else ("Both" if len(laws) == 2 else "All") + (" integrate")
    )
    return (
        f" {subject} the error ({', '.join(integrating[law] for law in laws)}) and so can "
        "build up a torque against a slowly varying viscous load; that is a reading of the "
        "table, not a test."
    )


def section(report: ReportInputs) -> list[str]:
    """Where Fig. 9's claim holds over the damping study's grid."""
    return damping_section(report.summary, report.figures)


def damping_summary(
    ratios: Mapping[str, Any] | None, folder: str | os.PathLike[str] | None, out: Path
) -> dict[str, Any] | None:
    """summary.json's ``damping_study``: the damping study's ratios (None: no study), with
    its folder named relative to the report's ``out``."""
    from trimule_mj.outputs import relative_to

    if ratios is None:
        return None
    return {"folder": relative_to(Path(str(folder)).absolute(), out), "ratios": ratios}
