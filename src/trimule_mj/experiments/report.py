"""The report of ``trimule reproduce``: the reading of the table, the tables and report.md."""

from __future__ import annotations

import platform
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.control import GainSet
from trimule_mj.experiments.case_study import (
    CONTROLLERS,
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    PAPER_WORST,
    QUICK_DURATION,
    QUICK_TORQUE_DT,
    ROBUST_SPREAD,
    SEED,
    VARIANT,
    run_name,
)
from trimule_mj.names import PAPER_DISTURBANCES
from trimule_mj.parameters import TRIMULE
from trimule_mj.sim.torque_check import PLANTS

TABLE_EXPLANATION = """\
Each row is one case on one plant; each cell is the mean over the case's seeds with its 95 %
confidence interval in brackets (Student t, n - 1 degrees of freedom). Errors are
e = theta - theta_r of the three active motors in motor-angle coordinates (rad;
theta_i = 2 pi q_i / p, so 1 rad of motor angle is {mm_per_rad:.3f} mm of limb length), over
every control tick of the motion (1 kHz, its start included; a settled start's hold is not).

- *RMSE all*: the root-mean-square over the three motors together (rad),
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


WRIST_LABELS = {"locked_wrist": "wrist locked", "full": "wrist moving"}
"""How the torque check's two wrist modes read in a caption."""


def versions() -> dict[str, str]:
    """Versions of what produced the numbers."""
    import matplotlib
    import mujoco
    import numba

    import trimule_mj

    return {
        "trimule_mj": trimule_mj.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
        "matplotlib": matplotlib.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


# ----------------------------------------------------------------------------- reading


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
    rel = {d: msmc_cases[d] / msmc_cases["dis1"] for d in ("dis0", "dis2")}
    s.append(
        "Across the disturbance cases MSMC's RMSE is "
        + ", ".join(f"{msmc_cases[d]:.3g} rad ({d})" for d in PAPER_DISTURBANCES)
        + f": dis0 is {rel['dis0']:.3g} times dis1's and dis2 {rel['dis2']:.3g} times, the "
        f"largest ({hi}) {spread:.3g} times the smallest ({lo}); MSMC under dis2 is "
        + ("above" if msmc_cases["dis2"] > rmse["pid"] else "below")
        + f" PID under dis1 ({rmse['pid']:.3g} rad). The paper shows this spread only as "
        "curves (Fig. 9) and calls the difference relatively small; taking that as the "
        f"three within a factor of {ROBUST_SPREAD:g}, it is "
        + ("reproduced here." if facts["msmc_cases_within_spread"] else "not reproduced here.")
    )
    return s, facts


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _vec(values: Sequence[float] | np.ndarray) -> str:
    return "[" + ", ".join(_fmt(v) for v in values) + "]"


def _gain_lines(gains: dict[str, GainSet]) -> list[str]:
    lines = []
    for c in gains:
        g = gains[c]
        lines.append(f"- **{c}**: `{g.source}` (format version {g.version})")
        for part, table in (("active", g.active), ("wrist", g.wrist)):
            values = ", ".join(
                f"{k} = {_vec(v) if isinstance(v, np.ndarray) else _fmt(v)}"
                for k, v in table.items()
            )
            lines.append(f"  - {part}: {values}")
    return lines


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
                f"| {plant} | {variant} | {_vec(m['rms_diff_Nm'])} | "
                f"{_vec(m['max_abs_diff_Nm'])} | {_vec(m['peak_torque_Nm'])} | "
                f"{_vec(m['rel_rms'])} |"
            )
    return lines


def _figure_row(
    figures: Mapping[str, str], fig: str, columns: list[str], words: Mapping[str, str]
) -> list[str]:
    """A markdown table row of one figure's columns (``fig8 nominal``, ``fig8 servo``, ...)."""
    return [
        "| " + " | ".join(words[c] for c in columns) + " |",
        "|" + "---|" * len(columns),
        "| " + " | ".join(f"![{fig} {c}](figures/{figures[f'{fig} {c}']})" for c in columns) + " |",
    ]


def _fig9_ratio(summary: dict[str, Any], plant: str) -> str:
    from trimule_mj.experiments.figures import FIGURE_COLUMNS

    r = summary["reading"][FIGURE_COLUMNS[plant].key]["msmc_rmse_over_dis1"]
    return f"{r['dis0']:.2g} and {r['dis2']:.2g}"


def write_report(
    path: Path,
    summary: dict[str, Any],
    gains: dict[str, dict[str, GainSet]],
    figures: dict[str, str],
    sentences: dict[str, list[str]],
    out: Path,
    captions: Mapping[str, str],
) -> None:
    """report.md of a finished reproduction; ``out`` is the output folder as the user named it
    (the commands the report suggests are relative to the folder reproduce ran in);
    ``captions``: the computed sentences of Figs. 8 and 9 per plant
    (:func:`trimule_mj.experiments.figures.figure_captions`); ``gains``: {gain set: {law:
    gains}}."""
    from trimule_mj.experiments.figures import COLUMN_WORDS, figure_columns
    from trimule_mj.experiments.program_report import program_section
    from trimule_mj.experiments.report_sections import (
        claims_section,
        columns_of,
        damping_section,
        drive_section,
        extended_table,
        seed_table,
        steady_section,
    )

    quick = summary["quick"]
    v = summary["versions"]
    columns = figure_columns(summary["statistics"])
    horizon = f"{QUICK_DURATION:g} s (quick mode)" if quick else "the whole 16 s S path"
    n = summary["seeds"]
    cmd = "trimule reproduce" + (" --quick" if quick else "")
    L: list[str] = [
        "# Reproduction of the case study of Zhao et al. 2024 (Section 5, Figs. 6-9)",
        "",
        f"Generated by `{cmd}` in {summary['wall_time_s']:.1f} s of wall time with "
        f"{summary['workers']} worker processes: {summary['jobs']} jobs, "
        f"{summary['job_cpu_time_s_total']:.0f} s of CPU time in the jobs and "
        f"{summary['parent_cpu_time_s']:.0f} s in the parent process (outputs, recordings, "
        "figures); the wall time exceeds their share of the cores when the machine is shared.",
    ]
    if quick:
        L += [
            "",
            f"**Quick mode**: runs stop after {QUICK_DURATION:g} s, {n} seeds, and the "
            f"torque check samples the path every {QUICK_TORQUE_DT:g} s. The numbers check "
            "the pipeline; they are not the reproduction.",
        ]
    L += [
        "",
        "## What was run",
        "",
        f"Both plants, `nominal` (the axisymmetric plant the analytic model describes) and "
        f"`cad` (motors beside the screws, products of inertia, off-axis centres of mass), "
        f"along the paper's S path, controller model variant `{VARIANT}`, horizon {horizon}. "
        f"Each of the paper's noisy cases (dis1, dis2) runs seeds 0..{n - 1} on each plant, "
        f"once from rest and once after a settled start of {summary['settle_s']:g} s (the "
        "first pose held with the law running; docs/design.md); "
        "seed s draws the same noise for every law, so comparisons are paired by seed. dis0 "
        "draws no noise: its one run stands for every seed (a zero-width interval). The "
        f"extended table (every law under every disturbance, nominal plant) runs seed {SEED} "
        f"only, to keep the job within its time budget. "
        + (
            f"On the {', '.join(summary['drives'][1:])} drive (nominal plant, from rest, the "
            f"gains designed for it) the paper's noisy cases run seeds "
            f"0..{summary['servo_seeds'] - 1} and the extended table seed {SEED}: a servo run "
            f"steps the plant {summary['servo_steps_per_tick']} times per control tick. "
            if len(summary.get("drives", [])) > 1
            else ""
        )
        + f"The figures and `runs/<name>/` "
        f"(metrics.json, traces.npz, run.rrd) are seed {SEED}'s; the other seeds' metrics "
        "are in summary.json (`seed_metrics`, `statistics`).",
        "",
    ]
    view = out / "runs" / "msmc-dis1" / "run.rrd"
    L += [
        f"Open a run's recording with `trimule view {view}` (paths relative to the folder "
        "`trimule reproduce` ran in; any run name of the tables works in place of "
        "`msmc-dis1`).",
        "",
    ]
    same = summary["dis1_disturbance_identical"]
    L += [
        f"The dis1 runs of seed {SEED} share one disturbance sequence: "
        + ("identical" if same else "NOT identical (unexpected)")
        + "; Fig. 7 shows it.",
        "",
    ]
    L += claims_section(summary)
    L += ["## Tracking over seeds: the paper's cases", ""] + seed_table(summary)
    L += [
        "",
        TABLE_EXPLANATION.format(
            mm_per_rad=1e3 / TRIMULE.screw_ratio, skip=summary["chatter_skip_s"]
        ),
    ]
    for case in columns_of(summary):
        s = sentences[case.key]
        L += [
            f"### Reading the table: {case.words} (seed means)",
            "",
            " ".join(s),
            "",
        ]
    L += steady_section(summary)
    L += [
        f"![RMSE per run](figures/{figures['rmse']})",
        "",
        "*RMSE bars: the seed mean per case and plant with its 95 % interval; the dashed "
        "marks are the paper's SMC and MSMC values, an order of magnitude above ours.*",
        "",
    ]
    L += ["## Extended table: every law, every disturbance (nominal plant, seed 0)", ""]
    L += extended_table(summary["runs"])
    L += drive_section(summary, figures)
    L += program_section(summary)
    L += [
        "",
        "## Figures",
        "",
        "### Fig. 7: the imposed disturbance",
        "",
        f"![Fig. 7](figures/{figures['fig7']})",
        "",
        "*Fig. 7: the white-noise torque every dis1 run of seed 0 adds to each motor; its "
        "standard deviation is sqrt(0.02) = 0.141 N m.*",
        "",
        "### Fig. 8: PID, SMC and MSMC under dis1",
        "",
        *_figure_row(figures, "fig8", columns, COLUMN_WORDS),
        "",
        "*Fig. 8: one column per law after the start transient on a shared scale (the "
        "raw error faint, its running RMS bold), and each law's running RMS over the whole "
        "run on a log scale. "
        + " ".join(f"{COLUMN_WORDS[p].capitalize()}: {captions[f'fig8 {p}']}" for p in columns)
        + "*",
        "",
        "### Fig. 9: MSMC under dis0, dis1, dis2",
        "",
        *_figure_row(figures, "fig9", columns, COLUMN_WORDS),
        "",
        "*Fig. 9: one column per case, each panel on its own scale so every case is "
        "visible; MSMC's seed-mean RMSE under dis0 and dis2 is "
        + ", ".join(f"{_fig9_ratio(summary, p)} ({COLUMN_WORDS[p]})" for p in columns)
        + " times its dis1 RMSE. "
        + " ".join(f"{COLUMN_WORDS[p].capitalize()}: {captions[f'fig9 {p}']}" for p in columns)
        + "*",
        "",
    ]
    L += damping_section(summary, figures)
    L += [
        "## Fig. 6: the torque check",
        "",
        "The driving torque of the three motors from the analytic model (eq. 40) against the "
        "plant's closed-chain inverse dynamics along the commanded path, nominal plant left "
        "and cad plant right. `locked_wrist` holds the wrist still so the model's assumptions "
        "hold; `full` lets the wrist follow its commands, whose relative motion the model's "
        "lumped wrist does not see. The dotted lines are the path's tangent points (t = "
        + ", ".join(f"{t:.3g}" for t in summary.get("tangent_times_s", []))
        + " s) where "
        "the curvature jumps between the S path's arcs and lines: the centripetal "
        "acceleration, and with it the torque, steps there.",
        "",
    ]
    for plant in summary["torque_check"]:
        L += [f"**{plant} plant**", ""] + torque_table(summary["torque_check"][plant]) + [""]
    for key, name in figures.items():
        if key.startswith("fig6"):
            _, wrist, variant = key.split()
            worst = {
                p: max(summary["torque_check"][p][wrist][variant]["max_abs_diff_Nm"])
                for p in summary["torque_check"]
            }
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
    L += ["## Versions", "", "| package | version |", "|---|---|"]
    L += [f"| {k} | {val} |" for k, val in v.items()]
    for name, table in gains.items():
        title = "## Gain files" + ("" if name == "ideal" else f", {name} drive")
        L += ["", title, ""] + _gain_lines(table)
    path.write_text("\n".join(L) + "\n")
