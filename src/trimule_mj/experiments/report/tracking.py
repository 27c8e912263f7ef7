"""The report's tracking sections: the seed table of the paper's cases with its reading, the whole
run against its steady window, and the extended table of every law."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    RUNS,
    run_name,
)
from trimule_mj.experiments.report.common import columns_of, from_paper, interval, number
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.experiments.seeds import scalar_metrics
from trimule_mj.names import DISTURBANCES, LAWS
from trimule_mj.parameters import TRIMULE
from trimule_mj.sim.metrics import heading

TABLE_EXPLANATION = """\
Each row is one case on one plant; each cell is the mean over the case's seeds with its 95 %
confidence interval in brackets (Student t, n - 1 degrees of freedom). Errors are
e = theta - theta_r of the three active motors in motor-angle coordinates (rad;
theta_i = 2 pi q_i / p, so 1 rad of motor angle is {mm_per_rad:.3f} mm of limb length), over
every control tick of the motion (1 kHz, its start included; a settled start's hold is not).

- *motor RMSE*: the root-mean-square over the three motors together (rad),
  sqrt(mean(e1^2 + e2^2 + e3^2) / 3); this is the number set against the paper's single RMSE.
- *max abs e*: the largest |e| of any of the three motors at any tick (rad; the worst
  motor's max), against the paper's bound for MSMC (0.02 rad). Its seed mean is the one value
  the claims and the reading quote.
- *chattering*: total variation of each motor's torque per second after the first
  {skip:g} s, averaged over the three motors (N m/s); smaller is smoother.
- *tip RMSE*, *contour RMSE / max*, *axis RMSE*: the tool tip against the reference tip at
  the same instant, the tool tip's distance from the reference curve (what the workpiece
  shows) and the tool axis's tilt (µm, µm, µrad; docs/metrics.md).

dis0 is no disturbance; dis1 is white-noise torque N(0, 0.02), a variance of 0.02 N^2 m^2
(standard deviation 0.141 N m), on each active motor, drawn at the control rate from the seed;
dis2 (the paper's "dis 3") is dis1 plus viscous damping in the plant that the controllers'
model does not know (0.01 N m s/rad per motor, 0.5 N m s/rad per wrist hinge). The paper's
plant (Simscape) and its gains are not ours, so absolute values are expected to differ; the
orderings and ratios are what the reading below compares.
"""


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
                + " | ".join(interval(st[k]) if k in st else "-" for k in SEED_COLUMNS)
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
                f"{number(st[k]['mean'], 4)} / "
                + (number(st[k + "_steady"]["mean"], 4) if k + "_steady" in st else "-")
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


def section(report: ReportInputs) -> list[str]:
    """The seed table of the paper's cases, its reading per column, the whole run against the
    steady window, the RMSE bars and the extended table."""
    summary = report.summary
    L = ["## Tracking over seeds: the paper's cases", ""] + seed_table(summary)
    L += [
        "",
        TABLE_EXPLANATION.format(
            mm_per_rad=1e3 / TRIMULE.screw_ratio, skip=summary["chatter_skip_s"]
        ),
    ]
    for case in columns_of(summary):
        L += [
            f"### Reading the table: {case.words} (seed means)",
            "",
            " ".join(report.sentences[case.key]),
            "",
        ]
    L += steady_section(summary)
    L += [
        f"![RMSE per run](figures/{report.figures['rmse']})",
        "",
        f"*{bars_caption(summary)}*",
        "",
    ]
    L += ["## Extended table: every law, every disturbance (nominal plant, seed 0)", ""]
    L += [cut_words(), "", *extended_table(summary["runs"]), ""]
    return L + [msmc_against_pid(summary["runs"], "ideal")]


def bars_caption(summary: Mapping[str, Any]) -> str:
    """The RMSE bars' caption: where our dis1 seed means of SMC and MSMC sit against the
    paper's values, column by column of the figure (a factor above or below)."""
    from trimule_mj.experiments.figures import COLUMN_WORDS, FIGURE_COLUMNS, figure_columns

    stats = summary["statistics"]
    columns = figure_columns(stats)
    parts = []
    for law, paper in (("smc", PAPER_SMC_RMSE_RAD), ("msmc", PAPER_MSMC_RMSE_RAD)):
        ours = {
            c: stats[FIGURE_COLUMNS[c].run(law, "dis1")]["rmse_rad_all"]["mean"] for c in columns
        }
        where = [f"{from_paper(ours[c], paper)} it on the {COLUMN_WORDS[c]}" for c in columns]
        parts.append(f"{law.upper()}'s {paper:g} rad (ours: {', '.join(where)})")
    return (
        "RMSE bars: the seed mean per case and column with its 95 % interval; the dashed "
        "marks are the paper's dis1 values, " + " and ".join(parts) + "."
    )


def cut_words() -> str:
    """What the ``cut`` disturbance is, said where the report first names it."""
    from trimule_mj.plant.disturbance import MILLING

    return (
        "`cut` (ours, not the paper's) is dis1 plus a slot-milling force at the tool tip: "
        f"Al7075-T6 with a {MILLING.flutes}-flute end mill at {MILLING.spindle_rpm:g} rpm "
        f"({MILLING.tooth_passing_hz:g} Hz tooth passing) and {MILLING.axial_depth_mm:g} mm "
        "axial depth, the feed per tooth from the path's speed, Altintas's linear edge-force "
        "model (docs/specification.md, section 6)."
    )


def msmc_against_pid(runs: Mapping[str, Mapping[str, Any]], drive: str) -> str:
    """MSMC's RMSE against PID's under each disturbance, like with like (the same case,
    seed 0, nominal plant, from rest, on ``drive``)."""
    below: list[str] = []
    above: list[str] = []
    for d in DISTURBANCES:
        pid, msmc = (
            scalar_metrics(runs[run_name(c, d, drive=drive)])["rmse_rad_all"]
            for c in ("pid", "msmc")
        )
        (below if msmc < pid else above).append(f"{d} ({msmc:.3g} against {pid:.3g} rad)")
    said = [f"below PID's under {', '.join(below)}"] if below else []
    pids = "it" if below else "PID's"
    said += [f"not below {pids} under {', '.join(above)}"] if above else []
    return (
        f"Like with like (each disturbance against itself; seed 0, nominal plant, {drive} "
        f"drive), MSMC's motor RMSE is " + "; ".join(said) + "."
    )
