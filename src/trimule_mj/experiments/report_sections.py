"""Sections of report.md built from summary.json: the paper's claims per plant, the seed
table, the extended table and the damping sweep."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    ROBUST_SPREAD,
    RUNS,
    run_name,
)
from trimule_mj.experiments.seeds import CONFIDENCE, scalar_metrics
from trimule_mj.names import DISTURBANCES, LAWS

ALPHA = 1.0 - CONFIDENCE
"""Significance level of the ordering tests (one-sided)."""
SEED_COLUMNS = (
    ("rmse_rad_all", "RMSE all (rad)"),
    ("max_abs_err_rad", "max abs e (rad)"),
    ("chattering", "chattering (N m/s)"),
    ("tip_rmse_um", "tip RMSE (µm)"),
    ("contour_rmse_um", "contour RMSE (µm)"),
    ("contour_max_um", "contour max (µm)"),
    ("axis_rmse_urad", "axis RMSE (µrad)"),
)
TEST_WORDS = (
    "The orderings are tested paired across seeds: seed s draws the same noise for every "
    "law, so the per-seed difference removes the noise draw's share. The primary test is the "
    "one-sided paired t-test (scipy.stats.ttest_rel, alternative 'greater'): each RMSE "
    "averages 16 000 ticks, so its per-seed differences are close to normal; the Wilcoxon "
    "signed-rank test (scipy.stats.wilcoxon), free of that assumption, is printed beside it "
    "(with 8 seeds its smallest possible p-value is 1/256 = 0.0039). A claim 'holds' when the "
    f"seed-mean difference has the paper's sign and the t-test's p < {ALPHA:.2g}."
)


def _g(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def _cell(stat: Mapping[str, Any]) -> str:
    lo, hi = stat["ci95"]
    return f"{stat['mean']:.4g} [{lo:.4g}, {hi:.4g}]" if stat["n"] > 1 else f"{stat['mean']:.4g}"


def seed_table(summary: Mapping[str, Any]) -> list[str]:
    """The paper's cases on both plants: seed mean [95 % interval] of each scalar metric."""
    stats = summary["statistics"]
    head = "| run | plant | seeds | " + " | ".join(h for _, h in SEED_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(SEED_COLUMNS))]
    for plant in summary["plants"]:
        for c, d in RUNS:
            st = stats[run_name(c, d, plant)]
            lines.append(
                f"| {run_name(c, d)} | {plant} | {st['rmse_rad_all']['n']} | "
                + " | ".join(_cell(st[k]) if k in st else "-" for k, _ in SEED_COLUMNS)
                + " |"
            )
    return lines


def extended_table(runs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Every law under every disturbance, nominal plant, seed 0."""
    cols = [
        ("rmse_rad_all", "RMSE all (rad)"),
        ("max_abs_err_rad", "max abs e (rad)"),
        ("chattering", "chattering (N m/s)"),
        ("tip_rmse_um", "tip RMSE (µm)"),
        ("contour_rmse_um", "contour RMSE (µm)"),
        ("contour_max_um", "contour max (µm)"),
        ("axis_rmse_urad", "axis RMSE (µrad)"),
    ]
    lines = [
        "| law | disturbance | " + " | ".join(h for _, h in cols) + " |",
        "|" + "---|" * (2 + len(cols)),
    ]
    for c in LAWS:
        for d in DISTURBANCES:
            m = scalar_metrics(runs[run_name(c, d)])
            lines.append(
                f"| {c} | {d} | "
                + " | ".join(f"{m[k]:.4g}" if k in m else "-" for k, _ in cols)
                + " |"
            )
    return lines


def _holds(test: Mapping[str, Any]) -> bool:
    p = test["p_t"]
    return bool(test["mean_diff"] > 0 and p is not None and p < ALPHA)


def _test_cell(test: Mapping[str, Any]) -> str:
    word = "holds" if _holds(test) else "does not hold"
    return (
        f"{word} (mean diff {test['mean_diff']:.3g}; p_t {_g(test['p_t'])}, "
        f"p_W {_g(test['p_wilcoxon'])}; every seed: {'yes' if test['all_seeds'] else 'no'})"
    )


def claims_section(summary: Mapping[str, Any]) -> list[str]:
    """Whether each of the paper's claims holds on each plant, and how far the cad plant
    moves our numbers toward the paper's."""
    plants = summary["plants"]
    stats = summary["statistics"]
    tests = summary["ordering_tests"]
    facts = summary["reading"]

    def mean(name: str, key: str, plant: str) -> float:
        controller, disturbance = name.split("-")
        return float(stats[run_name(controller, disturbance, plant)][key]["mean"])

    rows: list[tuple[str, list[str]]] = [
        (
            "PID worse than SMC in RMSE (dis1)",
            [_test_cell(tests[p]["rmse_pid_gt_smc"]) for p in plants],
        ),
        (
            "SMC worse than MSMC in RMSE (dis1)",
            [_test_cell(tests[p]["rmse_smc_gt_msmc"]) for p in plants],
        ),
        (
            "MSMC smoother than SMC (chattering, dis1)",
            [_test_cell(tests[p]["chattering_smc_gt_msmc"]) for p in plants],
        ),
    ]
    cells = []
    for p in plants:
        hi = stats[run_name("msmc", "dis1", p)]["max_abs_err_rad"]["ci95"][1]
        cells.append(
            ("holds" if hi < PAPER_MSMC_MAX_ABS_ERR_RAD else "does not hold")
            + f" (mean {mean('msmc-dis1', 'max_abs_err_rad', p):.3g} rad, 95 % "
            f"upper end {hi:.3g} rad)"
        )
    rows.append((f"MSMC max abs e below {PAPER_MSMC_MAX_ABS_ERR_RAD} rad (dis1)", cells))
    paper_gain = PAPER_SMC_RMSE_RAD / PAPER_MSMC_RMSE_RAD
    cells = []
    for p in plants:
        gain = facts[p]["smc_over_msmc_rmse"]
        cells.append(
            ("holds" if gain >= paper_gain else "does not hold")
            + f" ({gain:.2f} times; SMC {mean('smc-dis1', 'rmse_rad_all', p):.3g}, "
            f"MSMC {mean('msmc-dis1', 'rmse_rad_all', p):.3g} rad)"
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
            [
                ("holds" if facts[p]["msmc_cases_within_spread"] else "does not hold")
                + f" (largest / smallest {facts[p]['msmc_rmse_spread_max_over_min']:.3g})"
                for p in plants
            ],
        )
    )
    L = [
        "## The paper's claims, plant by plant",
        "",
        "| claim (paper, Section 5) | " + " | ".join(f"{p} plant" for p in plants) + " |",
        "|" + "---|" * (1 + len(plants)),
    ]
    L += [f"| {claim} | " + " | ".join(c) + " |" for claim, c in rows]
    L += ["", TEST_WORDS, ""]
    if "cad" in plants and "nominal" in plants:
        L += [
            "### How far the cad plant moves our numbers toward the paper's",
            "",
            _toward_paper(summary, mean),
            "",
        ]
    return L


def _toward_paper(summary: Mapping[str, Any], mean: Any) -> str:
    facts = summary["reading"]
    items = [
        (
            "SMC RMSE",
            mean("smc-dis1", "rmse_rad_all", "nominal"),
            mean("smc-dis1", "rmse_rad_all", "cad"),
            PAPER_SMC_RMSE_RAD,
            "rad",
        ),
        (
            "MSMC RMSE",
            mean("msmc-dis1", "rmse_rad_all", "nominal"),
            mean("msmc-dis1", "rmse_rad_all", "cad"),
            PAPER_MSMC_RMSE_RAD,
            "rad",
        ),
        (
            "MSMC max abs e",
            mean("msmc-dis1", "max_abs_err_rad", "nominal"),
            mean("msmc-dis1", "max_abs_err_rad", "cad"),
            PAPER_MSMC_MAX_ABS_ERR_RAD,
            "rad",
        ),
        (
            "SMC/MSMC RMSE gain",
            facts["nominal"]["smc_over_msmc_rmse"],
            facts["cad"]["smc_over_msmc_rmse"],
            PAPER_SMC_RMSE_RAD / PAPER_MSMC_RMSE_RAD,
            "times",
        ),
    ]
    parts = []
    for label, nom, cad, paper, unit in items:
        gap = math.log(paper / nom)
        closed = math.log(cad / nom) / gap if gap else 0.0
        parts.append(
            f"{label}: nominal {nom:.3g}, cad {cad:.3g}, paper {paper:.3g} {unit} "
            f"({100 * closed:.1f} % of the logarithmic gap closed)"
        )
    return (
        "Seed means under dis1. " + "; ".join(parts) + ". The share closed is "
        "log(cad / nominal) / log(paper / nominal): 0 % is no move, 100 % the paper's "
        "number, negative a move away from it."
    )


def damping_section(summary: Mapping[str, Any], figures: Mapping[str, str]) -> list[str]:
    """Fig. 9's discussion: where the "relatively small difference" holds against damping."""
    L = ["### Fig. 9, continued: where the damping claim holds", ""]
    study = summary.get("damping_study")
    if study is None:
        return L + [
            "No finished damping study was found, so this report has no damping "
            "sweep. Run `trimule study damping --workers 2` (it writes "
            "`out/studies/damping`, relative to the current folder; several minutes on "
            "two cores) and then this command again from the same folder; "
            "`--damping-study DIR` names another folder.",
            "",
        ]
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
            f"| {where} | {_g(r['crossing'])} |"
        )
    msmc = ratios.get("msmc")
    if msmc is not None:
        where = (
            "over the whole grid"
            if msmc["holds_over_grid"]
            else f"up to {_g(msmc['threshold'])} N m s/rad on the grid (the ratio crosses "
            f"{ROBUST_SPREAD:g} near {_g(msmc['crossing'])} N m s/rad)"
        )
        at = msmc["ratio"][msmc["damping"].index(max(msmc["damping"]))]
        whole = [law for law, r in ratios.items() if r["holds_over_grid"]]
        L += [
            "",
            f'So the paper\'s "relatively small difference" for MSMC holds {where}; '
            f"at the largest level, {max(msmc['damping']):.3g} N m s/rad (dis2's motor "
            f"damping), MSMC's RMSE is {at:.3g} times its dis1 RMSE. Over the whole grid the "
            f"ratio stays within {ROBUST_SPREAD:g} for: {', '.join(whole) or 'no law'}."
            + (
                " Both integrate the error (PID's integrator, the super-twisting term) and so "
                "can build up a torque against a slowly varying viscous load; that is a "
                "reading of the table, not a test."
                if whole == ["pid", "st_smc"]
                else ""
            ),
        ]
    return L + [""]
