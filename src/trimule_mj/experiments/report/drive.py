"""The report's servo-drive sections: each law on both drives, where they disagree, and the drive
ablation."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    Case,
    is_commissioned,
    run_name,
)
from trimule_mj.experiments.report.claims import claim_verdicts
from trimule_mj.experiments.report.common import (
    MOVE_WORDS,
    from_paper,
    holds_word,
    no_study,
    number,
    paper_move,
    toward,
)
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.experiments.report.tracking import msmc_against_pid
from trimule_mj.experiments.seeds import ORDERINGS, scalar_metrics
from trimule_mj.names import DISTURBANCES, LAWS
from trimule_mj.sim.metrics import METRIC, heading

DRIVE_COLUMNS = (
    "rmse_rad_all",
    "max_abs_err_rad",
    "chattering",
    "tip_rmse_um",
    "contour_rmse_um",
    "tip_vibration_um",
    "screw_ripple_N",
    "torque_rms_ratio",
)
"""The drive table's metrics: each law under each disturbance on both drives (seed 0); its last
column is the servo run's verdict against the acceptance limits (:func:`verdict_cell`)."""


def verdict_cell(m: Mapping[str, Any]) -> str:
    """A servo run's verdict against the acceptance limits (trimule_mj.sim.acceptance) for the
    drive table: "yes", "no: " and the metrics it breaks, or "-" for a run without one."""
    if "accepted" not in m:
        return "-"
    if m["accepted"]:
        return "yes"
    broken = [part.split(" ", 1)[0] for part in str(m["acceptance_failures"]).split("; ")]
    return "no: " + ", ".join(METRIC[k].heading for k in broken)


def side_by_side(
    runs: Mapping[str, Any], first: str, second: str, columns: Sequence[str]
) -> list[str]:
    """The table of every law under every disturbance on two drives (seed 0, nominal plant,
    from rest): each cell ``first / second`` of a metric of ``columns``, the last column the
    second drive's run's verdict against the acceptance limits."""
    L = [
        "| law | disturbance | "
        + " | ".join(heading(k) for k in columns)
        + f" | accepted ({second}) |",
        "|" + "---|" * (3 + len(columns)),
    ]
    for law in LAWS:
        for d in DISTURBANCES:
            a = scalar_metrics(runs[run_name(law, d, drive=first)])
            b = scalar_metrics(runs[run_name(law, d, drive=second)])
            cells = [f"{number(a.get(k), 3)} / {number(b.get(k), 3)}" for k in columns]
            cells.append(verdict_cell(runs[run_name(law, d, drive=second)]))
            L.append(f"| {law} | {d} | " + " | ".join(cells) + " |")
    return L


def drive_section(summary: Mapping[str, Any]) -> list[str]:
    """The servo drive beside the ideal one: every law under every disturbance on both, the
    claims whose verdict the drive changes, how far it moves the numbers toward the paper's,
    and the ablation of a finished drives study. Empty without a second drive."""
    drives = [d for d in list(summary.get("drives", ["ideal"]))[1:] if not is_commissioned(d)]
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
            "the ideal drive's gains every law limit-cycles on it. Each law's switching "
            "parameters and bandwidth are then searched under the acceptance limits first and "
            "for RMSE second (docs/tuning.md section 5). Seed 0, nominal plant, "
            "from rest; each cell is ideal / "
            f"{drive}. Tip vibration is what the tool tip's error keeps above a few tens of Hz, "
            "screw ripple the same of the screw forces (mean of the three screws; "
            "docs/metrics.md); the ideal drive's rigid screws have no ripple, and the ideal "
            "drive has no motor table to rate its torque against. The last column is the "
            f"{drive} run's verdict against the acceptance limits (docs/tuning.md, 'Acceptance "
            "limits': under dis0 no self-excited vibration and torque within rating, under the "
            "other cases torque within rating).",
            "",
        ]
        L += side_by_side(runs, "ideal", drive, DRIVE_COLUMNS)
        L += ["", msmc_against_pid(runs, drive)]
        L += ["", f"### Where the ideal and the {drive} drive disagree", ""]
        L += [" ".join(drive_differences(summary, drive)), ""]
        L += [f"### How the {drive} drive moves our numbers against the paper's", ""]
        L += [toward(summary, (Case(), "ideal"), (Case(drive=drive), drive)), ""]
    return L + commissioned_section(summary) + ablation_section(summary)


COMMISSIONED_COLUMNS = ("rmse_rad_all", "max_abs_err_rad", "tip_rmse_um", "torque_rms_ratio")
"""The commissioned table's metrics: each law under each disturbance on the servo drive as it
is and commissioned (seed 0); its last column is the commissioned run's verdict."""


def commissioned_section(summary: Mapping[str, Any]) -> list[str]:
    """The servo drive commissioned beside the uncommissioned one: every law under every
    disturbance, the claims whose verdict commissioning changes, how it moves the numbers
    against the paper's, and what friction still costs after it. Empty without one."""
    L: list[str] = []
    for label, c in summary.get("commissioned", {}).items():
        drive, runs = c["drive"], summary["runs"]
        L += [
            "",
            f"## The {drive} drive commissioned beside the uncommissioned one",
            "",
            f"A lab that puts the laws on a real axis commissions it first. Here the {drive} "
            f"drive's machine was identified from its own closed-loop excitation run "
            f"(`{c['model']}`"
            + (", with its report.md and friction.png beside it" if c["identified_here"] else "")
            + "; docs/identification.md): commanded torques and encoder angles only, IDIM-LS "
            "processing, weighted least squares. Commissioned, every model-using law (MSMC, "
            "CTC, the cascade's model feedforward) takes its M_J, C_J, G_J from the identified "
            "model, and every law gets the identified Coulomb and viscous friction as "
            "feedforward from the reference rate, as CNC drives compute it from the commanded "
            "velocity. The gains are the servo set's, unchanged. Seed 0, nominal plant, from "
            f"rest; each cell is {drive} / {label}; the last column is the commissioned run's "
            "verdict against the acceptance limits.",
            "",
        ]
        L += side_by_side(runs, drive, label, COMMISSIONED_COLUMNS)
        L += ["", msmc_against_pid(runs, label)]
        L += ["", f"### Where commissioning changes the verdicts on the {drive} drive", ""]
        L += [" ".join(verdict_changes(summary, Case(drive=drive), Case(drive=label))), ""]
        L += ["### How commissioning moves our numbers against the paper's", ""]
        L += [toward(summary, (Case(drive=drive), drive), (Case(drive=label), label)), ""]
        L += friction_after_commissioning(summary, drive, label)
    return L


def verdict_changes(summary: Mapping[str, Any], before: Case, after: Case) -> list[str]:
    """In words: the paper's claims whose verdict differs between two cases, and every
    ordering that ``after`` reverses."""
    out = [
        f"'{claim}' {holds_word(v[before.key][0])} on the {before.drive} drive "
        f"({v[before.key][1]}) and {holds_word(v[after.key][0])} on the {after.drive} drive "
        f"({v[after.key][1]})."
        for claim, v in claim_verdicts(summary)
        if v[before.key][0] != v[after.key][0]
    ]
    out = out or [
        f"No claim's verdict changes between the {before.drive} and the {after.drive} drive."
    ]
    return out + reversals(summary, after)


def friction_after_commissioning(summary: Mapping[str, Any], drive: str, label: str) -> list[str]:
    """The ablation's question after commissioning: per law the RMSE on the drive, on it
    commissioned and on it without friction (the ablation's rows, seed 0), and the share of
    friction's cost that commissioning leaves, (commissioned - no friction) / (drive - no
    friction)."""
    study = summary.get("drive_study")
    table = None if study is None else study["table"]
    free = f"{drive}-no-friction"
    if table is None or label not in table["drives"] or free not in table["drives"]:
        return [
            "### What friction still costs after commissioning",
            "",
            f"The ablation read here has no {label} row (a finished drives study replaces the "
            "job's own ablation; run without --drive-study for it).",
            "",
        ]
    assert study is not None
    span = (
        "the whole path" if study["duration_s"] is None else f"the first {study['duration_s']:g} s"
    )
    L = [
        "### What friction still costs after commissioning",
        "",
        f"The ablation's rows ({span} of the S path, dis1, seed 0, the servo gains): each "
        f"law's RMSE on the {drive} drive, commissioned, and without friction; the share of "
        "friction's cost commissioning leaves is (commissioned - without friction) / "
        f"({drive} - without friction): 0 would be all of it removed, 1 none.",
        "",
        f"| law | {drive} (rad) | {label} (rad) | {free} (rad) | friction's cost left |",
        "|---|---|---|---|---|",
    ]
    for law, cells in table["laws"].items():
        x, y, z = (cells[d]["rmse_rad_all"] for d in (drive, label, free))
        left = "-" if not (x and y and z) or x == z else f"{(y - z) / (x - z):.2f}"
        L.append(f"| {law} | {number(x)} | {number(y)} | {number(z)} | {left} |")
    return L + [""]


def drive_differences(summary: Mapping[str, Any], drive: str) -> list[str]:
    """In words: the paper's claims whose verdict on the nominal plant from rest differs
    between the ideal drive and ``drive``, and every ordering of :data:`ORDERINGS` that
    ``drive`` reverses (its seed means the other way round from the paper's), with where the
    paper says it (:func:`verdict_changes`)."""
    return verdict_changes(summary, Case(), Case(drive=drive))


def reversals(summary: Mapping[str, Any], case: Case) -> list[str]:
    """In words: each ordering of :data:`ORDERINGS` whose seed-mean difference under dis1 in
    ``case`` has the sign opposite to the paper's, with the one-sided paired t-test of the
    reverse ordering (1 - p_t), the seeds that go the reverse way, and the paper's words it
    contradicts."""
    stats, tests = summary["statistics"], summary["ordering_tests"][case.key]
    out = []
    for o in ORDERINGS:
        test = tests[o.key]
        if not test["mean_diff"] < 0.0:
            continue
        worse, better = (stats[case.run(c, "dis1")][o.metric]["mean"] for c in (o.worse, o.better))
        unit = METRIC[o.metric].unit
        p_reverse = "-" if test["p_t"] is None else number(1.0 - test["p_t"])
        out.append(
            f"On the {case.drive} drive {o.worse.upper()} beats {o.better.upper()} in "
            f"{METRIC[o.metric].heading} under dis1: {worse:.3g} {unit} against "
            f"{better:.3g} {unit} (seed means; the reverse ordering's paired t-test p "
            f"{p_reverse}, {test['n'] - test['positive_seeds']} of {test['n']} seeds the "
            f"reverse way). That contradicts the paper's {o.source}."
        )
    return out


def ablation_section(summary: Mapping[str, Any]) -> list[str]:
    """The drive ablation of a finished ``trimule study drives``: one row per law and drive,
    and per law the non-ideality that moves its RMSE the most."""
    from trimule_mj.experiments.ablation import ALL, BASE, COLUMNS, LIMIT_CYCLE_RAD

    L = ["### The ablation: which non-ideality moves the numbers", ""]
    study = summary.get("drive_study")
    if study is None:
        return L + no_study("drives", "ablation", "--drive-study")
    table = study["table"]
    source = (
        f"From this job's own ablation runs (seed 0, the first {study['duration_s']:g} s of "
        "the S path; a finished `trimule study drives`, the whole path on 2 seeds, replaces "
        "them with `--drive-study DIR`)"
        if study["folder"] is None
        else f"From the study in `{study['folder']}`"
    )
    L += [
        f"{source}: every law under dis1 on the ideal drive, on "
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
                + " | ".join(number(cell[k], 3) for k in COLUMNS)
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
    """How each drive of the ablation moves SMC's and MSMC's RMSE from the ideal drive's
    (servo gains) against the paper's: where each sits as a factor from the paper's and
    whether the move is closer, farther or overshot (:func:`paper_move`)."""
    laws = table["laws"]
    if "smc" not in laws or "msmc" not in laws or "ideal" not in table["drives"]:
        return []
    paper = {"smc": PAPER_SMC_RMSE_RAD, "msmc": PAPER_MSMC_RMSE_RAD}
    L = [
        "Against the paper's dis1 RMSE (SMC "
        f"{PAPER_SMC_RMSE_RAD} rad, MSMC {PAPER_MSMC_RMSE_RAD} rad), from the ideal drive with "
        "the same gains: each drive's seed-mean RMSE, where it sits from the paper's, and the "
        f"move from the ideal drive's. {MOVE_WORDS}",
        "",
        "| drive | SMC RMSE (rad) | SMC against the paper | MSMC RMSE (rad) "
        "| MSMC against the paper |",
        "|---|---|---|---|---|",
    ]
    for drive in table["drives"]:
        cells = []
        for law in ("smc", "msmc"):
            x, y = laws[law]["ideal"]["rmse_rad_all"], laws[law][drive]["rmse_rad_all"]
            where = (
                "-"
                if not (x and y)
                else from_paper(y, paper[law])
                if drive == "ideal"
                else f"{from_paper(y, paper[law])}: {paper_move(x, y, paper[law])}"
            )
            cells += [number(y), where]
        L.append(f"| {drive} | " + " | ".join(cells) + " |")
    return L


def section(report: ReportInputs) -> list[str]:
    """Each law on both drives, where they disagree, and the drive ablation."""
    return drive_section(report.summary)


def ablation_summary(
    rows: Sequence[Mapping[str, Any]] | None,
    folder: str | os.PathLike[str] | None,
    out: Path,
    duration: float | None = None,
) -> dict[str, Any] | None:
    """summary.json's ``drive_study``: the ablation's table from a finished drives study's
    ``rows`` (None: no study), with its folder named relative to the report's ``out``; or,
    with ``folder`` None, from the main job's own ablation runs of ``duration`` s (seed 0)."""
    from trimule_mj.experiments.ablation import ablation_table
    from trimule_mj.outputs import relative_to

    if rows is None:
        return None
    return {
        "folder": None if folder is None else relative_to(Path(str(folder)).absolute(), out),
        "duration_s": duration if folder is None else None,
        "table": ablation_table(rows),
    }
