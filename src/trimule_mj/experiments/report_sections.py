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
    Case,
    report_cases,
    run_name,
)
from trimule_mj.experiments.seeds import CONFIDENCE, scalar_metrics
from trimule_mj.names import DISTURBANCES, LAWS
from trimule_mj.sim.metrics import heading

ALPHA = 1.0 - CONFIDENCE
"""Significance level of the ordering tests (one-sided)."""
SEED_COLUMNS = (
    "rmse_rad_all",
    "max_abs_err_rad",
    "chattering",
    "tip_rmse_um",
    "contour_rmse_um",
    "contour_max_um",
    "axis_rmse_urad",
)
"""The seed table's metrics (headings and units from :data:`trimule_mj.sim.metrics.METRICS`)."""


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


def _g(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def _cell(stat: Mapping[str, Any]) -> str:
    lo, hi = stat["ci95"]
    return f"{stat['mean']:.4g} [{lo:.4g}, {hi:.4g}]" if stat["n"] > 1 else f"{stat['mean']:.4g}"


def seed_table(summary: Mapping[str, Any]) -> list[str]:
    """The paper's cases in every column of the claims (plants, starts, drives): seed mean
    [95 % interval] of each scalar metric over the whole run."""
    stats = summary["statistics"]
    head = "| run | case | seeds | " + " | ".join(heading(k) for k in SEED_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(SEED_COLUMNS))]
    for case in columns_of(summary):
        for c, d in RUNS:
            st = stats[case.run(c, d)]
            lines.append(
                f"| {run_name(c, d)} | {case.words} | "
                f"{st['rmse_rad_all']['n']} | "
                + " | ".join(_cell(st[k]) if k in st else "-" for k in SEED_COLUMNS)
                + " |"
            )
    return lines


STEADY_COLUMNS = (
    "rmse_rad_all",
    "max_abs_err_rad",
    "tip_rmse_um",
    "tip_max_um",
    "contour_rmse_um",
    "contour_max_um",
)
"""The whole-run metrics set beside their ``_steady`` twins."""


def steady_section(summary: Mapping[str, Any]) -> list[str]:
    """The whole run against its steady window, with how often the start decides the maxima."""
    stats = summary["statistics"]
    names = [run_name(c, d, p) for p in summary["plants"] for c, d in RUNS]
    have = [n for n in names if "contour_max_um_steady" in stats[n]]
    ratio = {
        n: stats[n]["contour_max_um"]["mean"] / stats[n]["contour_max_um_steady"]["mean"]
        for n in have
    }
    twice = [n for n in have if ratio[n] > 2.0]
    L = [
        "### Whole run and steady window",
        "",
        f"The same seed means over the whole run from rest and over its steady window (motion "
        f"time t >= {summary['steady_after_s']:g} s, the `_steady` metrics; docs/metrics.md "
        "says what dominates each).",
    ]
    if have:
        worst = max(have, key=ratio.__getitem__)
        L[-1] += (
            f" In {len(twice)} of these {len(have)} runs the whole run's contour max is more "
            f"than twice the steady window's, so the start transient decides it; the most in "
            f"{worst} ({stats[worst]['contour_max_um']['mean']:.3g} µm against "
            f"{stats[worst]['contour_max_um_steady']['mean']:.3g} µm steady)."
        )
    return L + [""] + steady_table(summary) + [""]


def steady_table(summary: Mapping[str, Any]) -> list[str]:
    """The paper's cases from rest: each statistic over the whole run beside the same
    statistic over the steady window (``_steady``, motion time t >= STEADY_AFTER), seed mean."""
    stats = summary["statistics"]
    names = " | ".join(f"{heading(k)}: whole / steady" for k in STEADY_COLUMNS)
    head = f"| run | plant | {names} |"
    lines = [head, "|" + "---|" * (2 + len(STEADY_COLUMNS))]
    for plant in summary["plants"]:
        for c, d in RUNS:
            st = stats[run_name(c, d, plant)]
            cells = [
                f"{_g(st[k]['mean'], 4)} / "
                + (_g(st[k + "_steady"]["mean"], 4) if k + "_steady" in st else "-")
                if k in st
                else "-"
                for k in STEADY_COLUMNS
            ]
            lines.append(f"| {run_name(c, d)} | {plant} | " + " | ".join(cells) + " |")
    return lines


def extended_table(runs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Every law under every disturbance, nominal plant, seed 0."""
    cols = (
        *SEED_COLUMNS,
        "tip_rmse_um_steady",
        "contour_rmse_um_steady",
        "contour_max_um_steady",
    )
    lines = [
        "| law | disturbance | " + " | ".join(heading(k) for k in cols) + " |",
        "|" + "---|" * (2 + len(cols)),
    ]
    for c in LAWS:
        for d in DISTURBANCES:
            m = scalar_metrics(runs[run_name(c, d)])
            lines.append(
                f"| {c} | {d} | "
                + " | ".join(f"{m[k]:.4g}" if k in m else "-" for k in cols)
                + " |"
            )
    return lines


def _holds(test: Mapping[str, Any]) -> bool:
    p = test["p_t"]
    return bool(test["mean_diff"] > 0 and p is not None and p < ALPHA)


def _test_detail(test: Mapping[str, Any]) -> str:
    return (
        f"mean diff {test['mean_diff']:.3g}; p_t {_g(test['p_t'])}, "
        f"p_W {_g(test['p_wilcoxon'])}; every seed: {'yes' if test['all_seeds'] else 'no'}"
    )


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
            k.key: (_holds(tests[k.key][test]), _test_detail(tests[k.key][test])) for k in columns
        }

    rows = [
        ("PID worse than SMC in RMSE (dis1)", ordering("rmse_pid_gt_smc")),
        ("SMC worse than MSMC in RMSE (dis1)", ordering("rmse_smc_gt_msmc")),
        ("MSMC smoother than SMC (chattering, dis1)", ordering("chattering_smc_gt_msmc")),
    ]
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


def _word(holds: bool) -> str:
    return "holds" if holds else "does not hold"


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
                    f"On the {p} plant, '{claim}' {_word(rest[0])} from rest ({rest[1]}) and "
                    f"{_word(settled[0])} after the settled start ({settled[1]})."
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
        "| claim (paper, Section 5) | " + " | ".join(k.words for k in columns) + " |",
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
            "for it (docs/tuning.md, 'The servo drive's gains').",
            "",
        ]
    L += [
        f"| {claim} | "
        + " | ".join(f"{_word(v[k.key][0])} ({v[k.key][1]})" for k in columns)
        + " |"
        for claim, v in rows
    ]
    L += ["", test_words(summary), "", "### Where the two starts disagree", ""]
    L += [" ".join(start_differences(summary)), ""]
    if "cad" in summary["plants"] and "nominal" in summary["plants"]:
        L += [
            "### How far the cad plant moves our numbers toward the paper's",
            "",
            _toward(summary, (Case(), "nominal"), (Case("cad"), "cad")),
            "",
        ]
    return L


def _no_study(name: str, lacks: str, option: str) -> list[str]:
    """What the report says in place of a bundled study it did not find."""
    return [
        f"No finished {name} study was found, so this report has no {lacks}. Run "
        f"`trimule study {name} --workers 2` (it writes `out/studies/{name}`, relative to the "
        "current folder; several minutes on two cores) and then this command again from the "
        f"same folder; `{option} DIR` names another folder.",
        "",
    ]


def damping_section(summary: Mapping[str, Any], figures: Mapping[str, str]) -> list[str]:
    """Fig. 9's discussion: where the "relatively small difference" holds against damping."""
    L = ["### Fig. 9, continued: where the damping claim holds", ""]
    study = summary.get("damping_study")
    if study is None:
        return L + _no_study("damping", "damping sweep", "--damping-study")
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


DRIVE_COLUMNS = (
    "rmse_rad_all",
    "max_abs_err_rad",
    "chattering",
    "tip_rmse_um",
    "contour_rmse_um",
    "tip_vibration_um",
    "screw_ripple_N",
)
"""The drive table's metrics: each law under each disturbance on both drives (seed 0)."""


def drive_section(summary: Mapping[str, Any], figures: Mapping[str, str]) -> list[str]:
    """The servo drive beside the ideal one: every law under every disturbance on both, the
    claims whose verdict the drive changes, how far it moves the numbers toward the paper's,
    and the ablation of a finished drives study. Empty without a second drive."""
    drives = list(summary.get("drives", ["ideal"]))[1:]
    if not drives:
        return []
    runs = summary["runs"]
    ideal_c = summary["gains"]["smc"]["active"]["C"][0]
    servo_c = summary["servo_gains"]["smc"]["active"]["C"][0]
    L: list[str] = []
    for drive in drives:
        L += [
            "",
            f"## The {drive} drive beside the ideal drive",
            "",
            f"The {drive} drive (`{summary['drive_files'].get(drive, '')}`; docs/specification.md, "
            "'Servo drives') gives every axis what a real one has and the laws never see: screw "
            "and reducer compliance with the encoder on the motor (semi-closed loop), LuGre "
            "friction, the current loop's lag, one tick of computation delay, encoder counts "
            "and rates by a filtered backward difference. Its gains are designed by the "
            f"ideal drive's rule at the largest bandwidth the drive allows ({servo_c:g} rad/s "
            f"against the ideal drive's {ideal_c:g} rad/s; docs/tuning.md, 'The servo drive's "
            "gains'): with "
            "the ideal drive's gains every law limit-cycles on it. Seed 0, nominal plant, "
            "from rest; each cell is ideal / "
            f"{drive}. Tip vibration is what the tool tip's error keeps above a few tens of Hz, "
            "screw ripple the same of the screw forces (mean of the three screws; "
            "docs/metrics.md); the ideal drive's rigid screws have no ripple.",
            "",
            "| law | disturbance | " + " | ".join(heading(k) for k in DRIVE_COLUMNS) + " |",
            "|" + "---|" * (2 + len(DRIVE_COLUMNS)),
        ]
        for c in LAWS:
            for d in DISTURBANCES:
                a = scalar_metrics(runs[run_name(c, d)])
                b = scalar_metrics(runs[run_name(c, d, drive=drive)])
                cells = [f"{_g(a.get(k), 3)} / {_g(b.get(k), 3)}" for k in DRIVE_COLUMNS]
                L.append(f"| {c} | {d} | " + " | ".join(cells) + " |")
        L += ["", f"### Where the ideal and the {drive} drive disagree", ""]
        L += [" ".join(drive_differences(summary, drive)), ""]
        L += [f"### How far the {drive} drive moves our numbers toward the paper's", ""]
        L += [_toward(summary, (Case(), "ideal"), (Case(drive=drive), drive)), ""]
    return L + ablation_section(summary)


def drive_differences(summary: Mapping[str, Any], drive: str) -> list[str]:
    """In words: the paper's claims whose verdict on the nominal plant from rest differs
    between the ideal drive and ``drive``."""
    ideal, servo = Case().key, Case(drive=drive).key
    out = [
        f"'{claim}' {_word(v[ideal][0])} on the ideal drive ({v[ideal][1]}) and "
        f"{_word(v[servo][0])} on the {drive} drive ({v[servo][1]})."
        for claim, v in claim_verdicts(summary)
        if v[ideal][0] != v[servo][0]
    ]
    return out or [f"No claim's verdict changes between the ideal and the {drive} drive."]


def _toward(summary: Mapping[str, Any], first: tuple[Case, str], second: tuple[Case, str]) -> str:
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


def ablation_section(summary: Mapping[str, Any]) -> list[str]:
    """The drive ablation of a finished ``trimule study drives``: one row per law and drive,
    and per law the non-ideality that moves its RMSE the most."""
    from trimule_mj.experiments.ablation import ALL, BASE, COLUMNS, LIMIT_CYCLE_RAD

    L = ["### The ablation: which non-ideality moves the numbers", ""]
    study = summary.get("drive_study")
    if study is None:
        return L + _no_study("drives", "ablation", "--drive-study")
    table = study["table"]
    L += [
        f"From the study in `{study['folder']}`: every law under dis1 on the ideal drive, on "
        f"the compliant plant alone (`{BASE}`: the {ALL} drive's screws and reducers, exact "
        "encoders and rates, no delay, no lag, no friction), on the compliant plant plus one "
        f"non-ideality (`{BASE}-...`), on the {ALL} drive less one (`{ALL}-no-...`; all in "
        f"drives/ablation/), and on the {ALL} drive whole; every "
        "run with the servo gain set, so that the rows differ by the drive alone. Seed means "
        "(seeds in the last column; a failed run, a divergence, is counted there and left "
        "out).",
        "",
        "| law | drive | " + " | ".join(heading(k) for k in COLUMNS) + " | seeds (failed) |",
        "|" + "---|" * (3 + len(COLUMNS)),
    ]
    for law, cells in table["laws"].items():
        for drive in table["drives"]:
            cell = cells[drive]
            L.append(
                f"| {law} | {drive} | "
                + " | ".join(_g(cell[k], 3) for k in COLUMNS)
                + f" | {cell['seeds']} ({cell['failed']}) |"
            )
    cycles = {law: d for law, d in table["limit_cycles"].items() if d}
    if cycles:
        L += [
            "",
            f"In a limit cycle (seed-mean RMSE above {LIMIT_CYCLE_RAD:g} rad, 1.6 mm of limb; "
            "the torque at its limits): "
            + "; ".join(f"{law} on {', '.join(d)}" for law, d in cycles.items())
            + ".",
        ]
    for key, words, ref in (
        ("added", "Added alone to the compliant plant", "the compliant plant's"),
        ("removed", f"Taken away alone from the {ALL} drive", f"the {ALL} drive's"),
    ):
        for pool, which in ((key, ""), (f"{key}_tracking", ", among the drives it tracks on")):
            answer = table[pool]
            if answer:
                L += [
                    "",
                    f"{words}, the non-ideality that moves each law's RMSE the most{which} "
                    "(largest |log ratio|): "
                    + "; ".join(
                        f"{law}: {v['what']} ({v['ratio']:.3g} times {ref} RMSE)"
                        for law, v in answer.items()
                    )
                    + ".",
                ]
    return L + [""] + _ablation_toward_paper(table) + [""]


def _ablation_toward_paper(table: Mapping[str, Any]) -> list[str]:
    """How far each drive of the ablation moves SMC's and MSMC's RMSE from the ideal drive's
    (servo gains) toward the paper's, in shares of the logarithmic gap."""
    laws = table["laws"]
    if "smc" not in laws or "msmc" not in laws or "ideal" not in table["drives"]:
        return []
    paper = {"smc": PAPER_SMC_RMSE_RAD, "msmc": PAPER_MSMC_RMSE_RAD}
    L = [
        "Toward the paper's dis1 RMSE (SMC "
        f"{PAPER_SMC_RMSE_RAD} rad, MSMC {PAPER_MSMC_RMSE_RAD} rad) from the ideal drive with "
        "the same gains: each drive's seed-mean RMSE and the share of the logarithmic gap it "
        "closes, log(drive / ideal) / log(paper / ideal) (100 % reaches the paper's number, "
        "more goes past it).",
        "",
        "| drive | SMC RMSE (rad) | SMC share | MSMC RMSE (rad) | MSMC share |",
        "|---|---|---|---|---|",
    ]
    for drive in table["drives"]:
        cells = []
        for law in ("smc", "msmc"):
            x, y = laws[law]["ideal"]["rmse_rad_all"], laws[law][drive]["rmse_rad_all"]
            share = (
                "-"
                if not (x and y) or x == paper[law]
                else f"{100 * math.log(y / x) / math.log(paper[law] / x):.0f} %"
            )
            cells += [_g(y), share]
        L.append(f"| {drive} | " + " | ".join(cells) + " |")
    return L
