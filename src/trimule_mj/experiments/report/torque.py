"""The report's Fig. 6 section: the analytic model's driving torque against the plant's."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.report.common import vector
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.sim.torque_check import PLANTS

WRIST_LABELS = {"locked_wrist": "wrist locked", "full": "wrist moving"}
"""How the torque check's two wrist modes read in a caption."""


def torque_table(summary: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """The torque-check numbers per plant and model variant (N m, relative)."""
    lines = [
        "| plant | model variant | rms diff (N m) | max abs diff (N m) | peak torque (N m) "
        "| rms diff / peak |",
        "|" + "---|" * 6,
    ]
    for plant in PLANTS:
        for variant, m in summary.get(plant, {}).items():
            lines.append(
                f"| {plant} | {variant} | {vector(m['rms_diff_Nm'])} | "
                f"{vector(m['max_abs_diff_Nm'])} | {vector(m['peak_torque_Nm'])} | "
                f"{vector(m['rel_rms'])} |"
            )
    return lines


def section(report: ReportInputs) -> list[str]:
    """Fig. 6: the torque check's tables per plant and its figures with their captions."""
    summary = report.summary
    checks = summary["torque_check"]
    L = [
        "## Fig. 6: the torque check",
        "",
        "The driving torque of the three motors from the analytic model (eq. 40) against the "
        "plant's closed-chain inverse dynamics along the commanded path, nominal plant left "
        "and cad plant right. `locked_wrist` holds the wrist still so the model's assumptions "
        "hold; `full` lets the wrist follow its commands, whose relative motion the model's "
        "lumped wrist does not see. The dotted lines are the path's tangent points (t = "
        + ", ".join(f"{t:.3g}" for t in summary.get("tangent_times_s", []))
        + " s) where "
        "the curvature jumps between the S path's arcs and lines: the centripetal "
        "acceleration, and with it the torque, steps there.",
        "",
    ]
    for plant in checks:
        L += [f"**{plant} plant**", ""] + torque_table(checks[plant]) + [""]
    for key, name in report.figures.items():
        if key.startswith("fig6"):
            _, wrist, variant = key.split()
            worst = {p: max(checks[p][wrist][variant]["max_abs_diff_Nm"]) for p in checks}
            L += [
                f"![{key}](figures/{name})",
                "",
                f"*Fig. 6, {WRIST_LABELS.get(wrist, wrist)}, {variant} model: the torque "
                "curves kink at the dotted tangent points, where the curvature jumps; the "
                "residual rows (plant minus analytic, own scale per motor) reach at most "
                + ", ".join(f"{w:.2g} N m ({p})" for p, w in worst.items())
                + ".*",
                "",
            ]
    return L


def torque_summary(checks: Mapping[str, Any]) -> dict[str, Any]:
    """summary.json's ``torque_check``: each plant's check summarised
    (:meth:`trimule_mj.sim.torque_check.TorqueCheck.summary`)."""
    return {p: c.summary() for p, c in checks.items()}
