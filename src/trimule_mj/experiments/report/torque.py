"""The report's Fig. 6 section: the analytic model's driving torque against the plant's."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from trimule_mj.experiments.report.common import vector
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.sim.torque_check import PLANTS

WRIST_LABELS = {"locked_wrist": "wrist locked", "full": "wrist moving"}
"""How the torque check's two wrist modes read in a caption."""


COUNT_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")
"""Small counts as words; larger ones stay digits."""


def _count(n: int, noun: str) -> str:
    word = COUNT_WORDS[n] if n < len(COUNT_WORDS) else str(n)
    return f"{word} {noun}" + ("" if n == 1 else "s")


def curvature(segment: Any) -> float:
    """A segment's signed curvature in the path plane (1/m): 1 / R with the sign of an arc's
    sweep (> 0 turning from +x' towards +z'), 0 on a line."""
    return math.copysign(1.0 / segment.radius, segment.sweep) if segment.kind == "arc" else 0.0


def path_words(name: str, segments: Sequence[Any], key_times: Sequence[float]) -> str:
    """What a path is made of, from its segments (:mod:`trimule_mj.path.geometry`): ``the S
    path's four arcs (radii 65.1, 89.8, 89.8 and 65.1 mm; ...)``, with the signed curvature
    (1/m) before and after each join at its time (s; ``key_times``: the path's start, the
    end of every segment)."""
    kinds = [seg.kind for seg in segments]
    parts = [_count(kinds.count(k), k) for k in dict.fromkeys(kinds)]
    radii = [f"{1e3 * seg.radius:.3g}" for seg in segments if seg.kind == "arc"]
    what = " and ".join(parts)
    if radii:
        listed = ", ".join(radii[:-1]) + " and " + radii[-1] if len(radii) > 1 else radii[0]
        what += f" ({'radii' if len(radii) > 1 else 'radius'} {listed} mm" + (
            "" if kinds.count("arc") == len(kinds) else ", in order"
        )
    k = [curvature(seg) for seg in segments]
    joins = [
        f"{k[i]:.3g} -> {k[i + 1]:.3g} 1/m at t = {key_times[i + 1]:.3g} s"
        for i in range(len(segments) - 1)
        if k[i] != k[i + 1]
    ]
    if radii:
        what += ("; signed curvature " + ", ".join(joins) if joins else "") + ")"
    elif joins:
        what += " (signed curvature " + ", ".join(joins) + ")"
    return f"the {name}'s {what}"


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
    from trimule_mj.experiments.runner import process_s_path

    summary = report.summary
    checks = summary["torque_check"]
    trajectory = process_s_path()
    L = [
        "## Fig. 6: the torque check",
        "",
        "The driving torque of the three motors from the analytic model (eq. 40) against the "
        "plant's closed-chain inverse dynamics along the commanded path, nominal plant left "
        "and cad plant right. `locked_wrist` holds the wrist still so the model's assumptions "
        "hold; `full` lets the wrist follow its commands, whose relative motion the model's "
        "lumped wrist does not see. The dotted lines are the path's tangent points (t = "
        + ", ".join(f"{t:.3g}" for t in summary.get("tangent_times_s", []))
        + " s) where the curvature jumps between "
        + path_words(trajectory.name, trajectory.path.segments, trajectory.key_times.tolist())
        + ": the centripetal acceleration, and with it the torque, steps there.",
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
