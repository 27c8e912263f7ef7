"""The report's section on the paper's claims: each claim's verdict per plant and start, from the
runs and the paired tests."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    ROBUST_SPREAD,
    RUNS,
    Case,
)
from trimule_mj.experiments.report.common import (
    columns_of,
    holds_word,
    test_detail,
    test_holds,
    test_words,
    toward,
)
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.experiments.seeds import ORDERINGS

Verdict = tuple[bool, str]
"""Whether a claim holds on one plant and start, and the numbers behind it."""


def claim_verdicts(summary: Mapping[str, Any]) -> list[tuple[str, dict[str, Verdict]]]:
    """Each of the paper's claims and its verdict for every plant and start
    (:attr:`~trimule_mj.experiments.case_study.Case.key`), every verdict computed from
    summary.json's statistics, ordering tests and readings."""
    columns = columns_of(summary)
    stats = summary["statistics"]
    tests = summary["ordering_tests"]
    facts = summary["reading"]

    def mean(run: str, key: str, case: Case) -> float:
        controller, disturbance = run.split("-")
        return float(stats[case.run(controller, disturbance)][key]["mean"])

    def ordering(test: str) -> dict[str, Verdict]:
        return {
            k.key: (test_holds(tests[k.key][test]), test_detail(tests[k.key][test]))
            for k in columns
        }

    rows = [(f"{o.claim} (dis1)", ordering(o.key)) for o in ORDERINGS]
    cells = {}
    for k in columns:
        hi = stats[k.run("msmc", "dis1")]["max_abs_err_rad"]["ci95"][1]
        cells[k.key] = (
            bool(hi < PAPER_MSMC_MAX_ABS_ERR_RAD),
            f"mean {mean('msmc-dis1', 'max_abs_err_rad', k):.3g} rad, 95 % upper end {hi:.3g} rad",
        )
    rows.append((f"MSMC max abs e below {PAPER_MSMC_MAX_ABS_ERR_RAD} rad (dis1)", cells))
    paper_gain = PAPER_SMC_RMSE_RAD / PAPER_MSMC_RMSE_RAD
    cells = {}
    for k in columns:
        gain = facts[k.key]["smc_over_msmc_rmse"]
        cells[k.key] = (
            bool(gain >= paper_gain),
            f"{gain:.2f} times; SMC {mean('smc-dis1', 'rmse_rad_all', k):.3g}, "
            f"MSMC {mean('msmc-dis1', 'rmse_rad_all', k):.3g} rad",
        )
    rows.append(
        (
            f"SMC -> MSMC RMSE {PAPER_SMC_RMSE_RAD} -> {PAPER_MSMC_RMSE_RAD} rad "
            f"({paper_gain:.2f} times smaller)",
            cells,
        )
    )
    rows.append(
        (
            f"MSMC under dis0, dis1, dis2 differ little (within {ROBUST_SPREAD:g} times)",
            {
                k.key: (
                    bool(facts[k.key]["msmc_cases_within_spread"]),
                    f"largest / smallest {facts[k.key]['msmc_rmse_spread_max_over_min']:.3g}",
                )
                for k in columns
            },
        )
    )
    return rows


def start_differences(summary: Mapping[str, Any]) -> list[str]:
    """In words: where a claim's verdict from rest differs from its verdict after a settled
    start, and why (how much of each law's from-rest error the settled start removes)."""
    stats = summary["statistics"]
    out = []
    for claim, verdicts in claim_verdicts(summary):
        for p in summary["plants"]:
            rest, settled = verdicts[Case(p).key], verdicts[Case(p, True).key]
            if rest[0] != settled[0]:
                out.append(
                    f"On the {p} plant, '{claim}' {holds_word(rest[0])} from rest ({rest[1]}) and "
                    f"{holds_word(settled[0])} after the settled start ({settled[1]})."
                )
    if not out:
        out.append("No claim's verdict changes between the start from rest and the settled start.")
    for p in summary["plants"]:
        parts, share = [], {}
        for c, _ in RUNS[:3]:
            a, b = stats[Case(p).run(c, "dis1")], stats[Case(p, True).run(c, "dis1")]
            r0, r1 = a["rmse_rad_all"]["mean"], b["rmse_rad_all"]["mean"]
            share[c] = 1.0 - (r1 / r0) ** 2
            parts.append(
                f"{c.upper()} {r0:.4g} -> {r1:.4g} rad ({int(round(100 * share[c]))} % of its "
                f"mean-square error; max |e| {a['max_abs_err_rad']['mean']:.3g} -> "
                f"{b['max_abs_err_rad']['mean']:.3g} rad)"
            )
        most = max(share, key=share.__getitem__)
        out.append(
            f"Why, {p} plant: the settled start removes each law's start transient from its "
            "dis1 numbers (seed means, from rest -> settled): "
            + "; ".join(parts)
            + f". {most.upper()} loses the largest share"
            + (
                ": it has no gravity model and starts without its holding torque, which its "
                "integrator must build up while the motion begins"
                if most == "pid"
                else ""
            )
            + ". A verdict that changes with the start rests on the start transient, not on "
            "the tracking."
        )
    return out


def claims_section(summary: Mapping[str, Any]) -> list[str]:
    """Whether each of the paper's claims holds on each plant, from rest and after a settled
    start, where the two starts' verdicts differ, and how far the cad plant moves our numbers
    toward the paper's."""
    columns = columns_of(summary)
    rows = claim_verdicts(summary)
    drives = [k.drive for k in columns if k.drive != "ideal"]
    L = [
        "## The paper's claims, plant by plant, from rest and settled, drive by drive",
        "",
        f"Each plant's paper cases run twice on the same seeds: from rest (the plant starts "
        f"at the path's first pose without its holding torque, as the paper's figures are "
        f"drawn) and after a settled start (the first pose held {summary['settle_s']:g} s "
        "with the law running, so that it holds gravity when the motion starts; the hold is "
        "not in the metrics).",
        "",
        "| claim (paper, Section 5 and its conclusions) | "
        + " | ".join(k.words for k in columns)
        + " |",
        "|" + "---|" * (1 + len(columns)),
    ]
    if drives:
        L[4:4] = [
            "The last column"
            + ("s run" if len(drives) > 1 else " runs")
            + " the paper's cases on the "
            + ", ".join(drives)
            + " drive (screw compliance, friction, current loop, one tick of delay, encoder "
            "counts; docs/specification.md, 'Servo drives') from rest, with the gains designed "
            "for it (docs/tuning.md, 'The servo drive's gains')"
            + (
                ": there 'from rest' is the servo-on held start, the axes held in static "
                "equilibrium by their drives when the motion starts, as a real axis is "
                "(docs/design.md, 'The held start')."
                if summary.get("servo_held_start")
                else "."
            ),
            "",
        ]
    L += [
        f"| {claim} | "
        + " | ".join(f"{holds_word(v[k.key][0])} ({v[k.key][1]})" for k in columns)
        + " |"
        for claim, v in rows
    ]
    L += ["", test_words(summary), "", "### Where the two starts disagree", ""]
    L += [" ".join(start_differences(summary)), ""]
    if "cad" in summary["plants"] and "nominal" in summary["plants"]:
        L += [
            "### How the cad plant moves our numbers against the paper's",
            "",
            toward(summary, (Case(), "nominal"), (Case("cad"), "cad")),
            "",
        ]
    return L


def section(report: ReportInputs) -> list[str]:
    """The paper's claims, each beside our verdicts."""
    return claims_section(report.summary)
