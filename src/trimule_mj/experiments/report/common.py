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


def seeds(n: int) -> str:
    """``1 seed``, ``8 seeds``."""
    return f"{n} seed" + ("" if n == 1 else "s")


def test_words(summary: Mapping[str, Any]) -> str:
    """How the orderings are tested: the t-test's assumption, and what the sign test and the
    Wilcoxon test can reach with each seed count (2^-n at best, one-sided)."""
    counts = [summary["seeds"]] + (
        [summary["servo_seeds"]] if len(summary.get("drives", [])) > 1 else []
    )
    counts = list(dict.fromkeys(counts))
    floors = " and ".join(f"with {seeds(n)} 1/{2**n} = {1 / 2**n:.2g}" for n in counts)
    short = [n for n in counts if 1 / 2**n >= ALPHA]
    return (
        "The orderings are tested paired across seeds: seed s draws the same noise for every "
        "law, so the per-seed difference removes the noise draw's share, and the seeds are "
        "independent draws. The primary test is the one-sided paired t-test "
        "(scipy.stats.ttest_rel, alternative 'greater', p_t); it assumes the per-seed "
        "differences normal, which is assumed, not shown (the ticks within a run are "
        "correlated, so a run's tick count is no argument for it). Beside it stand the "
        "Wilcoxon signed-rank test (scipy.stats.wilcoxon, p_W; a symmetric distribution) and "
        "the sign test (p_s; nothing but independent seeds): 'k of n seeds' counts the seeds "
        "whose difference has the paper's sign, and p_s is the chance of at least k of n if "
        "each seed's sign were a fair coin's, so 'n of n' happens by chance with probability "
        f"2^-n. The smallest p_W and p_s possible are {floors}"
        + (
            "; with "
            + " or ".join(str(n) for n in short)
            + (" seed" if short == [1] else " seeds")
            + " neither can reach "
            + f"{ALPHA:.2g}, so a verdict there rests on the t-test's assumption"
            if short
            else ""
        )
        + f". A claim 'holds' when the seed-mean difference has the paper's sign and "
        f"p_t < {ALPHA:.2g}."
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
    """An ordering test's numbers: the mean difference, p_t and p_W, and how many seeds agree
    with the sign test's p beside it (its chance of happening by luck)."""
    return (
        f"mean diff {test['mean_diff']:.3g}; p_t {number(test['p_t'])}, "
        f"p_W {number(test['p_wilcoxon'])}; {test['positive_seeds']} of {seeds(test['n'])}, "
        f"p_s {number(test['p_sign'])}"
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


def from_paper(ours: float, paper: float) -> str:
    """Where ``ours`` sits against the paper's value, as the factor between them:
    ``2.4 times below``, ``7.5 times above``, ``at``."""
    r = ours / paper
    return "at" if r == 1.0 else f"{r:.3g} times above" if r > 1.0 else f"{1 / r:.3g} times below"


def paper_move(before: float, after: float, paper: float) -> str:
    """How a move from ``before`` to ``after`` stands to the paper's value, by the
    log-distance |log(ours / paper)|: ``closer`` or ``farther`` on the same side of it,
    ``overshot`` when it crosses it (with whether it ends closer or farther than it started),
    ``no closer`` when the distance stays; ``-`` for a value that is not positive."""
    if not (before > 0.0 and after > 0.0 and paper > 0.0):
        return "-"
    x, y = math.log(before / paper), math.log(after / paper)
    nearer = "closer" if abs(y) < abs(x) else "farther" if abs(y) > abs(x) else "no closer"
    if x * y < 0.0:
        return f"overshot (crossed the paper's value; ends {nearer} than it started)"
    return nearer


MOVE_WORDS = (
    "The distance to the paper's value is the log-distance |log(ours / paper)|, read as the "
    "factor between the two (2 times above and 2 times below are equally far): 'closer' and "
    "'farther' say whether a move shrinks or grows it on the same side of the paper's value; "
    "'overshot' says the move crossed the paper's value (from below it to above, or back), "
    "so that a move past it never counts as progress."
)
"""How the report defines its moves toward the paper (:func:`paper_move`)."""


def toward(summary: Mapping[str, Any], first: tuple[Case, str], second: tuple[Case, str]) -> str:
    """How the second (case, label) moves the first's dis1 seed means (from rest) against the
    paper's numbers: where each sits as a factor from the paper's, and whether the move is
    closer, farther or overshot (:func:`paper_move`)."""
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
    parts = [
        f"{what}: {name} {x:.3g} ({from_paper(x, paper)} the paper's {paper:.3g} {unit}), "
        f"{label} {y:.3g} ({from_paper(y, paper)}): {paper_move(x, y, paper)}"
        for what, x, y, paper, unit in values
    ]
    return "Seed means under dis1, from rest. " + "; ".join(parts) + ". " + MOVE_WORDS
