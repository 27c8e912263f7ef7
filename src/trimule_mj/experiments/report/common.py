"""What the report's sections share: number formats, the cases a report has, the ordering tests'
words and the sentence a missing study leaves."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    Case,
    report_cases,
)
from trimule_mj.experiments.seeds import CONFIDENCE

ALPHA = 1.0 - CONFIDENCE
"""Significance level of the ordering tests (one-sided)."""


def test_words(summary: Mapping[str, Any]) -> str:
    """How the orderings are tested, with the smallest Wilcoxon p-value each seed count
    allows (1 / 2^n, one-sided)."""
    counts = [summary["seeds"]] + (
        [summary["servo_seeds"]] if len(summary.get("drives", [])) > 1 else []
    )
    floors = " and ".join(f"with {n} seeds 1/{2**n} = {1 / 2**n:.2g}" for n in counts)
    return (
        "The orderings are tested paired across seeds: seed s draws the same noise for every "
        "law, so the per-seed difference removes the noise draw's share. The primary test is "
        "the one-sided paired t-test (scipy.stats.ttest_rel, alternative 'greater'): each RMSE "
        "averages 16 000 ticks, so its per-seed differences are close to normal; the Wilcoxon "
        "signed-rank test (scipy.stats.wilcoxon), free of that assumption, is printed beside "
        f"it (its smallest possible p-value is {floors}). A claim 'holds' when the seed-mean "
        f"difference has the paper's sign and the t-test's p < {ALPHA:.2g}."
    )


def columns_of(summary: Mapping[str, Any]) -> list[Case]:
    """The report's columns for this summary: its plants and drives (older summaries have no
    ``drives``: the ideal drive alone)."""
    return report_cases(summary["plants"], summary.get("drives", ["ideal"]))


def number(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def interval(stat: Mapping[str, Any]) -> str:
    lo, hi = stat["ci95"]
    return f"{stat['mean']:.4g} [{lo:.4g}, {hi:.4g}]" if stat["n"] > 1 else f"{stat['mean']:.4g}"


def fmt4(x: float) -> str:
    return f"{x:.4g}"


def vector(values: Sequence[float] | np.ndarray) -> str:
    return "[" + ", ".join(fmt4(v) for v in values) + "]"


def test_holds(test: Mapping[str, Any]) -> bool:
    p = test["p_t"]
    return bool(test["mean_diff"] > 0 and p is not None and p < ALPHA)


def test_detail(test: Mapping[str, Any]) -> str:
    return (
        f"mean diff {test['mean_diff']:.3g}; p_t {number(test['p_t'])}, "
        f"p_W {number(test['p_wilcoxon'])}; every seed: {'yes' if test['all_seeds'] else 'no'}"
    )


def holds_word(holds: bool) -> str:
    return "holds" if holds else "does not hold"


def no_study(name: str, lacks: str, option: str) -> list[str]:
    """What the report says in place of a bundled study it did not find."""
    return [
        f"No finished {name} study was found, so this report has no {lacks}. Run "
        f"`trimule study {name} --workers 2` (it writes `out/studies/{name}`, relative to the "
        "current folder; several minutes on two cores) and then this command again from the "
        f"same folder; `{option} DIR` names another folder.",
        "",
    ]


def toward(summary: Mapping[str, Any], first: tuple[Case, str], second: tuple[Case, str]) -> str:
    """How far the second (case, label) moves the first's dis1 seed means (from rest) toward
    the paper's numbers, in shares of the logarithmic gap."""
    (a, name), (b, label) = first, second
    stats = summary["statistics"]

    def mean(case: Case, run: str, key: str) -> float:
        controller, disturbance = run.split("-")
        return float(stats[case.run(controller, disturbance)][key]["mean"])

    facts = summary["reading"]
    items = [
        ("SMC RMSE", "smc-dis1", "rmse_rad_all", PAPER_SMC_RMSE_RAD, "rad"),
        ("MSMC RMSE", "msmc-dis1", "rmse_rad_all", PAPER_MSMC_RMSE_RAD, "rad"),
        ("MSMC max abs e", "msmc-dis1", "max_abs_err_rad", PAPER_MSMC_MAX_ABS_ERR_RAD, "rad"),
    ]
    values = [(t, mean(a, r, k), mean(b, r, k), p, u) for t, r, k, p, u in items]
    values.append(
        (
            "SMC/MSMC RMSE gain",
            facts[a.key]["smc_over_msmc_rmse"],
            facts[b.key]["smc_over_msmc_rmse"],
            PAPER_SMC_RMSE_RAD / PAPER_MSMC_RMSE_RAD,
            "times",
        )
    )
    parts = []
    for what, x, y, paper, unit in values:
        gap = math.log(paper / x)
        closed = math.log(y / x) / gap if gap else 0.0
        parts.append(
            f"{what}: {name} {x:.3g}, {label} {y:.3g}, paper {paper:.3g} {unit} "
            f"({100 * closed:.1f} % of the logarithmic gap closed)"
        )
    return (
        "Seed means under dis1, from rest. "
        + "; ".join(parts)
        + f". The share closed is log({label} / {name}) / log(paper / {name}): 0 % is no "
        "move, 100 % the paper's number, above 100 % past it, negative a move away from it."
    )
