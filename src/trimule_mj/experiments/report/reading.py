"""The plain-words reading of a plant's seed table: every statement computed from the numbers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.case_study import (
    CONTROLLERS,
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    PAPER_WORST,
    QUICK_DURATION,
    ROBUST_SPREAD,
    run_name,
)
from trimule_mj.names import PAPER_DISTURBANCES


def read_table(
    runs: Mapping[str, Mapping[str, float]], quick: bool
) -> tuple[list[str], dict[str, Any]]:
    """Plain-words reading of the metrics table, every statement computed from the numbers.

    Args:
        runs: {``pid-dis1``, ...: {statistic: seed mean}} for the paper's cases on one plant
            and start: the seed means of :func:`trimule_mj.experiments.seeds.seed_statistics`,
            so that every number the reading quotes is the seed table's (``rmse_rad_all`` and
            ``max_abs_err_rad`` in rad, ``chattering`` in N m/s).
        quick: the runs cover only the quick horizon (the reading says so).

    Returns:
        (sentences, facts): the paragraph's sentences and the computed facts behind them.
    """
    facts = table_facts(runs)
    return reading_sentences(facts, quick), facts


def table_facts(runs: Mapping[str, Mapping[str, float]]) -> dict[str, Any]:
    """The facts the reading states, computed from the seed means (:func:`read_table`'s
    ``runs``): dis1's RMSE, max |e| and chattering per law, the ordering, the ratios to the
    paper's numbers and MSMC's spread over the disturbances (rad, N m/s, ratios)."""
    rmse = {c: runs[run_name(c, "dis1")]["rmse_rad_all"] for c in CONTROLLERS}
    peak = {c: runs[run_name(c, "dis1")]["max_abs_err_rad"] for c in CONTROLLERS}
    chatter = {c: runs[run_name(c, "dis1")]["chattering"] for c in CONTROLLERS}
    order = sorted(CONTROLLERS, key=lambda c: -rmse[c])
    ordering_holds = rmse["pid"] > rmse["smc"] > rmse["msmc"]
    improvement = rmse["smc"] / rmse["msmc"]
    paper_improvement = PAPER_SMC_RMSE_RAD / PAPER_MSMC_RMSE_RAD
    msmc_cases = {d: runs[run_name("msmc", d)]["rmse_rad_all"] for d in PAPER_DISTURBANCES}
    hi = max(msmc_cases, key=msmc_cases.__getitem__)
    lo = min(msmc_cases, key=msmc_cases.__getitem__)
    spread = msmc_cases[hi] / msmc_cases[lo]
    facts: dict[str, Any] = {
        "rmse_rad_all_dis1": rmse,
        "order_by_rmse": order,
        "ordering_pid_smc_msmc_holds": ordering_holds,
        "pid_worst_rmse": order[0] == PAPER_WORST,
        "pid_worst_max_abs_err": max(peak, key=peak.__getitem__) == PAPER_WORST,
        "smc_over_msmc_rmse": improvement,
        "paper_smc_over_msmc_rmse": paper_improvement,
        "smc_rmse_over_paper": rmse["smc"] / PAPER_SMC_RMSE_RAD,
        "msmc_rmse_over_paper": rmse["msmc"] / PAPER_MSMC_RMSE_RAD,
        "max_abs_err_rad_dis1": peak,
        "msmc_max_abs_err_rad": peak["msmc"],
        "msmc_within_paper_bound": peak["msmc"] <= PAPER_MSMC_MAX_ABS_ERR_RAD,
        "chattering_mean_dis1": chatter,
        "msmc_over_smc_chattering": chatter["msmc"] / chatter["smc"],
        "msmc_rmse_by_disturbance": msmc_cases,
        "msmc_rmse_spread_max_over_min": spread,
        "msmc_rmse_over_dis1": {d: msmc_cases[d] / msmc_cases["dis1"] for d in msmc_cases},
        "msmc_cases_within_spread": spread <= ROBUST_SPREAD,
    }
    return facts


def reading_sentences(facts: Mapping[str, Any], quick: bool) -> list[str]:
    """The reading's sentences from :func:`table_facts`' facts (quick: say the runs are
    short)."""
    rmse, peak = facts["rmse_rad_all_dis1"], facts["max_abs_err_rad_dis1"]
    chatter, order = facts["chattering_mean_dis1"], facts["order_by_rmse"]
    ordering_holds = facts["ordering_pid_smc_msmc_holds"]
    improvement = facts["smc_over_msmc_rmse"]
    paper_improvement = facts["paper_smc_over_msmc_rmse"]
    names = {"pid": "PID", "smc": "SMC", "msmc": "MSMC"}
    s: list[str] = []
    if quick:
        s.append(
            f"Quick mode: every run covers only the first {QUICK_DURATION:g} s of the "
            "16 s path, so these numbers check the pipeline and are not comparable with "
            "the paper's."
        )
    s.append(
        "Under dis1 the RMSE over the three motors is "
        + ", ".join(f"{names[c]} {rmse[c]:.3g} rad" for c in CONTROLLERS)
        + ": the paper's ordering PID > SMC > MSMC "
        + ("holds" if ordering_holds else "does not hold")
        + f" (here {' > '.join(names[c] for c in order)})."
    )
    if order[0] == PAPER_WORST:
        s.append(
            "PID has the largest RMSE, as in the paper"
            + (
                " and also the largest max |e|."
                if facts["pid_worst_max_abs_err"]
                else ", though not the largest max |e|."
            )
        )
    else:
        s.append(f"PID is not the worst here: {names[order[0]]} has the largest RMSE.")
    if improvement >= 1.0:
        s.append(
            f"MSMC's RMSE is {improvement:.2f} times smaller than SMC's "
            f"(paper: {PAPER_SMC_RMSE_RAD} -> {PAPER_MSMC_RMSE_RAD} rad, "
            f"{paper_improvement:.2f} times)."
        )
    else:
        s.append(
            f"MSMC's RMSE is {1.0 / improvement:.2f} times larger than SMC's, against "
            f"the paper's {paper_improvement:.2f} times smaller."
        )
    s.append(
        f"In absolute terms SMC's RMSE is {facts['smc_rmse_over_paper']:.2g} times the "
        f"paper's {PAPER_SMC_RMSE_RAD} rad and MSMC's {facts['msmc_rmse_over_paper']:.2g} "
        f"times the paper's {PAPER_MSMC_RMSE_RAD} rad."
    )
    s.append(
        f"MSMC's max |e| (the worst motor's largest |e|, mean over the seeds) is "
        f"{peak['msmc']:.3g} rad, "
        + ("within" if facts["msmc_within_paper_bound"] else "beyond")
        + f" the paper's bound of {PAPER_MSMC_MAX_ABS_ERR_RAD} rad."
    )
    ratio = facts["msmc_over_smc_chattering"]
    s.append(
        f"MSMC's chattering index is {ratio:.2f} of SMC's ("
        + (
            'below it: a smoother drive torque; the paper\'s "much smoother" is said of '
            "its error curves"
            if ratio < 1.0
            else "not below it: not smoother by this measure of the drive torque"
        )
        + f"); PID's is {chatter['pid']:.3g} N m/s against SMC's {chatter['smc']:.3g} "
        f"and MSMC's {chatter['msmc']:.3g} N m/s."
    )
    s.append(_spread_sentence(facts))
    return s


def _spread_sentence(facts: Mapping[str, Any]) -> str:
    """MSMC's RMSE across the disturbance cases against the paper's "relatively small"."""
    msmc_cases = facts["msmc_rmse_by_disturbance"]
    spread = facts["msmc_rmse_spread_max_over_min"]
    hi = max(msmc_cases, key=msmc_cases.__getitem__)
    lo = min(msmc_cases, key=msmc_cases.__getitem__)
    rel = {d: msmc_cases[d] / msmc_cases["dis1"] for d in ("dis0", "dis2")}
    return (
        "Across the disturbance cases MSMC's RMSE is "
        + ", ".join(f"{msmc_cases[d]:.3g} rad ({d})" for d in PAPER_DISTURBANCES)
        + f": dis0 is {rel['dis0']:.3g} times dis1's and dis2 {rel['dis2']:.3g} times, the "
        f"largest ({hi}) {spread:.3g} times the smallest ({lo}). The paper shows this "
        "spread only as curves (Fig. 9) and calls the difference relatively small; taking "
        f"that as the three within a factor of {ROBUST_SPREAD:g}, it is "
        + ("reproduced here." if facts["msmc_cases_within_spread"] else "not reproduced here.")
    )
