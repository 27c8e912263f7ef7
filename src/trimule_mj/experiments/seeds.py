"""Statistics over seeds: mean and 95 % t interval, and the paired tests of the paper's claims."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from trimule_mj.sim.metrics import over_seeds

CONFIDENCE = 0.95
"""Level of the confidence intervals."""


def mean_ci(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean and two-sided :data:`CONFIDENCE` interval of the mean (Student t, n - 1 dof).

    .. math:: \\bar x \\pm t_{1 - \\alpha/2, n-1}\\, s / \\sqrt{n}

    With one value (or all equal) the interval is the mean itself.

    Returns:
        (mean, low, high) in the values' units.
    """
    from scipy import stats

    x = np.asarray(values, dtype=float)
    m = float(np.mean(x))
    if len(x) < 2:
        return m, m, m
    half = float(
        stats.t.ppf(0.5 + CONFIDENCE / 2, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x))
    )
    return m, m - half, m + half


def sign_test_p(positive: int, n: int) -> float:
    """One-sided sign test: the chance that at least ``positive`` of ``n`` independent paired
    differences are positive when each is positive with probability 1/2 (no assumption on
    their distribution).

    .. math:: p = 2^{-n} \\sum_{k = positive}^{n} \\binom{n}{k}

    All n positive gives 2^-n, the smallest p that n seeds allow.
    """
    return math.fsum(math.comb(n, k) for k in range(positive, n + 1)) / 2.0**n


def paired_greater(a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
    """One-sided paired tests of "a > b", pair i being the same seed (same disturbance draw).

    The seeds are independent draws, so the differences d_i = a_i - b_i are independent. The
    paired t-test on them is the primary test; it assumes the d_i normal, which nothing here
    shows (a run's ticks are correlated, so its tick count is no argument for it). Beside it:
    the Wilcoxon signed-rank test (a distribution symmetric about its median) and the sign
    test (:func:`sign_test_p`, no assumption but independence). With n seeds the smallest
    p-value either of those can reach is 2^-n (n = 8: 1/256 = 0.0039).

    Returns:
        n, mean difference (a's units), t-test p-value, Wilcoxon p-value, how many seeds had
        a > b (``positive_seeds``), the sign test's p-value (``p_sign``), and whether a > b
        held for every seed.
    """
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = x - y
    positive = int(np.sum(d > 0))
    out: dict[str, Any] = {
        "n": len(d),
        "mean_diff": float(np.mean(d)),
        "all_seeds": bool(np.all(d > 0)),
        "positive_seeds": positive,
        "p_sign": sign_test_p(positive, len(d)),
    }
    if len(d) < 2 or np.all(d == d[0]):
        out["p_t"] = None
        out["p_wilcoxon"] = None
        return out
    out["p_t"] = float(stats.ttest_rel(x, y, alternative="greater").pvalue)
    out["p_wilcoxon"] = float(stats.wilcoxon(x, y, alternative="greater").pvalue)
    return out


def scalar_metrics(m: Mapping[str, Any]) -> dict[str, float]:
    """The scalar metrics of a run that the report sets out over seeds, in table order: each
    metric :data:`trimule_mj.sim.metrics.METRICS` declares with ``seeds``, its list reduced as
    declared (docs/metrics.md: the worst motor's ``max_abs_err_rad``, the motors' mean
    ``chattering``, the screws' mean ``screw_ripple_N``). A metric the run leaves undefined
    (a run too short for it: ``m["undefined"]``) or does not have (no screws on the ideal
    drive) is absent."""
    return {d.key: d.scalar(m[d.key]) for d in over_seeds() if d.key in m}


def seed_statistics(
    seed_metrics: Mapping[str, Sequence[Mapping[str, Any]]],
) -> dict[str, dict[str, dict[str, Any]]]:
    """Per run and scalar metric (:func:`scalar_metrics`): n, mean and the 95 % t interval
    over the run's seeds (the list's order)."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for name, per_seed in seed_metrics.items():
        scalars = [scalar_metrics(m) for m in per_seed]
        out[name] = {}
        for key in scalars[0]:
            m, lo, hi = mean_ci([s[key] for s in scalars])
            out[name][key] = {"n": len(scalars), "mean": m, "ci95": [lo, hi]}
    return out


@dataclass(frozen=True)
class Ordering:
    """One of the paper's orderings under dis1, tested paired across seeds
    (:func:`paired_greater`): ``worse``'s ``metric`` above ``better``'s.

    Attributes:
        key: its key in summary.json's ``ordering_tests``.
        worse, better: the laws, the one the paper says is worse first.
        metric: the scalar metric compared (:func:`scalar_metrics`).
        claim: the claims table's row.
        source: where the paper says it, and in its words.
    """

    key: str
    worse: str
    better: str
    metric: str
    claim: str
    source: str


_SECTION_5 = (
    "Section 5: 'the control performance of the proposed MSMC and the SMC with fixed "
    "parameters is much better than that of PID control'"
)
_CONCLUSION_4 = (
    "fourth conclusion: 'Compared to the traditional PID control and SMC with fixed "
    "parameters, the proposed MSMC can decrease tracking errors of the system efficiently'"
)

ORDERINGS: tuple[Ordering, ...] = (
    Ordering(
        "rmse_pid_gt_smc", "pid", "smc", "rmse_rad_all", "PID worse than SMC in RMSE", _SECTION_5
    ),
    Ordering(
        "rmse_smc_gt_msmc",
        "smc",
        "msmc",
        "rmse_rad_all",
        "SMC worse than MSMC in RMSE",
        _CONCLUSION_4,
    ),
    Ordering(
        "rmse_pid_gt_msmc",
        "pid",
        "msmc",
        "rmse_rad_all",
        "PID worse than MSMC in RMSE",
        _CONCLUSION_4,
    ),
    Ordering(
        "chattering_smc_gt_msmc",
        "smc",
        "msmc",
        "chattering",
        "MSMC smoother than SMC in chattering",
        "fourth conclusion: 'control performance of the proposed MSMC is much smooth'",
    ),
)
"""The paper's orderings the claims test on every column of the report, in the claims
table's order: each is one row, one entry of ``ordering_tests`` and one test."""


def ordering_tests(
    seed_metrics: Mapping[str, Sequence[Mapping[str, Any]]], case: Any = None
) -> dict[str, dict[str, Any]]:
    """Each of :data:`ORDERINGS` under dis1 in one column of the report (a
    :class:`~trimule_mj.experiments.case_study.Case`: plant, start and drive; None: the
    nominal plant from rest on the ideal drive), tested paired across seeds
    (:func:`paired_greater`), by its key."""
    from trimule_mj.experiments.case_study import Case

    case = Case() if case is None else case

    def values(law: str, key: str) -> list[float]:
        return [scalar_metrics(m)[key] for m in seed_metrics[case.run(law, "dis1")]]

    return {
        o.key: paired_greater(values(o.worse, o.metric), values(o.better, o.metric))
        for o in ORDERINGS
    }
