"""Statistics over seeds: mean and 95 % t interval, and the paired tests of the paper's claims."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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


def paired_greater(a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
    """One-sided paired tests of "a > b", pair i being the same seed (same disturbance draw).

    The paired t-test on the differences a_i - b_i is the primary test (the differences of
    RMSE over seeds are close to normal: each RMSE averages 16 000 ticks); the Wilcoxon
    signed-rank test, free of that assumption, is given beside it. With n = 8 seeds the
    smallest Wilcoxon p-value possible is 1/256 = 0.0039.

    Returns:
        n, mean difference (a's units), t-test p-value, Wilcoxon p-value, and whether a > b
        held for every seed.
    """
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = x - y
    out: dict[str, Any] = {
        "n": len(d),
        "mean_diff": float(np.mean(d)),
        "all_seeds": bool(np.all(d > 0)),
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


def ordering_tests(
    seed_metrics: Mapping[str, Sequence[Mapping[str, Any]]], case: Any = None
) -> dict[str, dict[str, Any]]:
    """The paper's orderings under dis1 in one column of the report (a
    :class:`~trimule_mj.experiments.case_study.Case`: plant, start and drive; None: the
    nominal plant from rest on the ideal drive), tested paired across seeds
    (:func:`paired_greater`): PID > SMC and SMC > MSMC in RMSE, SMC > MSMC in chattering
    (MSMC smoother)."""
    from trimule_mj.experiments.case_study import Case

    case = Case() if case is None else case

    def values(law: str, key: str) -> list[float]:
        return [scalar_metrics(m)[key] for m in seed_metrics[case.run(law, "dis1")]]

    return {
        "rmse_pid_gt_smc": paired_greater(
            values("pid", "rmse_rad_all"), values("smc", "rmse_rad_all")
        ),
        "rmse_smc_gt_msmc": paired_greater(
            values("smc", "rmse_rad_all"), values("msmc", "rmse_rad_all")
        ),
        "chattering_smc_gt_msmc": paired_greater(
            values("smc", "chattering"), values("msmc", "chattering")
        ),
    }
