"""``trimule reproduce``: the paper's case study (Section 5, Figs. 6-9) regenerated as a report.

One command runs every job of the case study on the bundled model and gains, in parallel
worker processes (or on a Dask scheduler given by ``--scheduler``, through
:mod:`trimule_mj.experiments.runner`; the jobs are :mod:`trimule_mj.experiments.jobs`): the
torque check and the paper's five runs on both plants (nominal and cad), each noisy run over
``--seeds`` seeds, and every law under every disturbance on the nominal plant (seed 0). It
writes into the output directory (all or nothing):

- ``report.md``: what was run and with what, whether each of the paper's claims holds on each
  plant (orderings tested paired across seeds), the seed table (mean and 95 % interval of
  every metric, tool-tip metrics included), the extended table, the damping sweep of a
  finished ``trimule study damping`` if there is one, captioned figures, the torque check;
- ``figures/*.png``: Fig. 6 per wrist mode and model variant (both plants side by side, with
  residuals), Fig. 7, Fig. 8 and Fig. 9 per plant, RMSE bars, the damping sweep;
- ``summary.json``: seed-0 metrics by run, every seed's metrics, the statistics and tests,
  the torque-check summaries, versions, wall and CPU times;
- ``runs/<name>/``: ``metrics.json``, ``traces.npz`` and ``run.rrd`` of each run's seed 0.

A failed or diverged run stops the command (exit 1, the message names the run and the
reason) and nothing is written: a missing output directory stays missing, and an output
directory that already holds an earlier report keeps it untouched.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.argtypes import int_at_least, out_dir
from trimule_mj.control import GainSet, bundled_gains, bundled_gains_path, load_gains
from trimule_mj.control.gains import plain_table
from trimule_mj.errors import InputError, TriMuleError
from trimule_mj.experiments.ablation import DRIVE_STUDY_DIR, ablation_table, read_drive_study
from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    PAPER_WORST,
    PROGRAM,
    QUICK_DURATION,
    QUICK_SEEDS,
    QUICK_SERVO_SEEDS,
    QUICK_TORQUE_DT,
    ROBUST_SPREAD,
    RUNS,
    SEED,
    SEEDS,
    SERVO_SEEDS,
    SETTLE_S,
    VARIANT,
    report_cases,
    run_name,
    torque_job,
)
from trimule_mj.experiments.damping import DAMPING_STUDY_DIR, damping_ratios, read_damping_study
from trimule_mj.experiments.figures import figure_captions, write_figures
from trimule_mj.experiments.jobs import Job, drive_label, job_list, run_jobs
from trimule_mj.experiments.report import read_table, versions, write_report
from trimule_mj.experiments.report_sections import columns_of
from trimule_mj.experiments.seeds import ordering_tests, seed_statistics
from trimule_mj.names import LAWS, PLANTS
from trimule_mj.plant.drive import drive_source_argument

DEFAULT_OUT = "out/reproduce"
QUICK_OUT = "out/reproduce-quick"
# ----------------------------------------------------------------------------- inputs


def gain_files(
    gains_dir: str | os.PathLike[str] | None, gain_set: str = "ideal"
) -> dict[str, Path]:
    """The gain file of each law (:data:`trimule_mj.names.LAWS`) in ``gain_set``: the bundled
    one unless ``gains_dir`` holds ``<law>.toml`` (``<gain_set>/<law>.toml`` for a set other
    than the ideal drive's).

    Raises:
        InputError: ``gains_dir`` is not a directory or holds none of the laws' files.
    """
    paths = {c: bundled_gains_path(c, gain_set) for c in LAWS}
    if gains_dir is None:
        return paths
    folder = Path(gains_dir)
    if not folder.is_dir():
        raise InputError(f"--gains-dir {folder}: not a directory")
    folder = folder if gain_set == "ideal" else folder / gain_set
    found = {c: folder / f"{c}.toml" for c in LAWS if (folder / f"{c}.toml").is_file()}
    if not found and gain_set == "ideal":
        raise InputError(
            f"--gains-dir {folder}: holds none of " + ", ".join(f"{c}.toml" for c in LAWS)
        )
    paths.update(found)
    return paths


def validate_inputs(
    gain_paths: Mapping[str, Mapping[str, Path]], jobs: Sequence[Job]
) -> dict[str, dict[str, GainSet]]:
    """Load every gain file of every gain set and drive file, and check every run's spec,
    before any work starts. Returns {gain set: {law: gains}}."""
    from trimule_mj.control.gains import gain_set_of
    from trimule_mj.path.motion import s_path
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, validate_spec

    gains = {
        name: {
            c: load_gains(p, c) if p.is_file() else bundled_gains(c, name) for c, p in paths.items()
        }
        for name, paths in gain_paths.items()
    }
    drives = {j.drive: load_drive(j.drive) for j in jobs if j.kind == "run"}
    trajectory = s_path()
    for job in jobs:
        if job.kind == "run":
            drive = drives[job.drive]
            validate_spec(
                RunSpec(
                    job.controller,
                    job.disturbance,
                    job.seed,
                    VARIANT,
                    job.duration,
                    gains[gain_set_of(drive)][job.controller],
                    plant=job.plant,
                    settle=job.settle,
                    drive=drive,
                ),
                trajectory,
            )
    return gains


# ----------------------------------------------------------------------------- outputs


def reproduce(
    out_dir: str | os.PathLike[str],
    quick: bool = False,
    jobs: int | None = None,
    gains_dir: str | os.PathLike[str] | None = None,
    scheduler: str | None = None,
    seeds: int | None = None,
    damping_study: str | os.PathLike[str] | None = DAMPING_STUDY_DIR,
    drive: str = "servo",
    servo_seeds: int | None = None,
    drive_study: str | os.PathLike[str] | None = DRIVE_STUDY_DIR,
) -> dict[str, Any]:
    """Run the case study and write its report into ``out_dir`` (all or nothing).

    Args:
        out_dir: output directory: missing, empty, or an earlier report, which is replaced
            whole on success (:func:`trimule_mj.outputs.staged_output`).
        quick: short horizon (QUICK_DURATION runs, torque check every QUICK_TORQUE_DT s,
            QUICK_SEEDS seeds).
        jobs: worker processes (default: all cores).
        gains_dir: a directory whose ``<law>.toml`` override the bundled gain files.
        scheduler: address of a running Dask scheduler to run the jobs on (``jobs`` is then
            the scheduler's business); None runs them in local worker processes.
        seeds: seeds of each noisy case of the paper (default SEEDS, QUICK_SEEDS in quick
            mode); the extended table runs seed 0.
        damping_study: folder of a finished ``trimule study damping`` (read if it holds a
            table; relative paths are relative to the working directory); None: none.
        drive: the drive the report sets beside the ideal one: "servo" (the bundled servo
            drive), a drive file's path, or "ideal" (none: the ideal drive alone).
        servo_seeds: seeds of each noisy paper case on that drive (default SERVO_SEEDS,
            QUICK_SERVO_SEEDS in quick mode).
        drive_study: folder of a finished ``trimule study drives`` (the ablation), read if it
            holds a table; None: none.

    Returns:
        The contents of summary.json.

    Raises:
        InputError: bad gain files, seeds or output path, before any run starts.
        SimulationError: a run failed or diverged (named); nothing is written and an earlier
            report in ``out_dir`` is left untouched.
    """
    from trimule_mj.experiments.program_report import program_summary
    from trimule_mj.experiments.runner import process_program, process_s_path
    from trimule_mj.outputs import check_out_dir, staged_output, write_json
    from trimule_mj.sim.closed_loop import CHATTER_SKIP
    from trimule_mj.sim.metrics import STEADY_AFTER

    wall0, cpu0 = time.perf_counter(), time.process_time()
    out = check_out_dir(out_dir, "reproduce")
    workers = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if workers < 1:
        raise InputError(f"--jobs must be at least 1, got {workers}")
    n_seeds = (QUICK_SEEDS if quick else SEEDS) if seeds is None else int(seeds)
    if n_seeds < 1:
        raise InputError(f"--seeds must be at least 1, got {n_seeds}")
    n_servo = (QUICK_SERVO_SEEDS if quick else SERVO_SEEDS) if servo_seeds is None else servo_seeds
    if n_servo < 1:
        raise InputError(f"--servo-seeds must be at least 1, got {n_servo}")
    from trimule_mj.plant.drive import load_drive

    servo = load_drive(drive)  # a bad drive file stops here, before any run
    drives = ("ideal",) if servo is None else ("ideal", drive)
    labels = [drive_label(d) for d in drives]
    gain_paths = {name: gain_files(gains_dir, name) for name in ("ideal", "servo")}
    job_defs = job_list(gain_paths, quick, n_seeds, n_servo, drives)
    gains_by_set = validate_inputs(gain_paths, job_defs)
    gains = gains_by_set["ideal"]
    damping_rows = None if damping_study is None else read_damping_study(damping_study)
    drive_rows = None if drive_study is None else read_drive_study(drive_study)
    with staged_output(out, "reproduce") as tmp:
        workers = min(workers, len(job_defs))
        outcomes = run_jobs(job_defs, workers, tmp / "runs", scheduler)
        run_jobs_ = [j for j in job_defs if j.kind == "run" and not j.program]
        program = program_summary(
            {j.controller: outcomes[(j.name, j.seed)].metrics for j in job_defs if j.program},
            process_program(PROGRAM),
        )
        names = list(dict.fromkeys(j.name for j in run_jobs_))
        runs = {n: outcomes[(n, SEED)].metrics for n in names}
        seed_metrics = {
            n: [outcomes[(j.name, j.seed)].metrics for j in run_jobs_ if j.name == n] for n in names
        }
        checks = {p: outcomes[(torque_job(p), SEED)].check for p in PLANTS}
        # The motion's rows: a settled run draws its hold's noise after the motion's.
        dis1 = [
            outcomes[(n, SEED)].traces["disturbance"][outcomes[(n, SEED)].traces["t"] >= 0.0]
            for n in names
            if "-dis1" in n
        ]
        statistics = seed_statistics(seed_metrics)
        columns = report_cases(PLANTS, labels)
        tests = {k.key: ordering_tests(seed_metrics, k) for k in columns}
        readings = {
            k.key: read_table(
                {run_name(c, d): _means(statistics[k.run(c, d)]) for c, d in RUNS}, quick
            )
            for k in columns
        }
        damping = None if damping_rows is None else damping_ratios(damping_rows)
        captions = figure_captions(
            {n: outcomes[(n, SEED)].traces for n in names},
            process_s_path().key_times[1:-1].tolist(),
        )
        figures = write_figures(
            checks,
            {n: outcomes[(n, SEED)].traces for n in names},
            runs,
            statistics,
            process_s_path().key_times[1:-1].tolist(),
            tmp / "figures",
            damping,
        )
        for p, check in checks.items():
            suffix = "" if p == "nominal" else f"_{p}"
            arrays = {f"plant_{w}": v for w, v in check.plant.items()}
            arrays.update({f"analytic_{w}_{v}": a for (w, v), a in check.analytic.items()})
            np.savez(tmp / f"torque_check{suffix}.npz", t=check.t, **arrays)
        cpu = sum(o.cpu_time_s for o in outcomes.values())
        summary: dict[str, Any] = {
            "quick": quick,
            "seed": SEED,
            "seeds": n_seeds,
            "servo_seeds": n_servo,
            "variant": VARIANT,
            "plants": list(PLANTS),
            "drives": labels,
            "drive_files": {} if servo is None else {drive_label(drive): servo.source},
            "servo_steps_per_tick": 1 if servo is None else servo.steps_per_tick,
            "horizon_s": QUICK_DURATION if quick else None,
            "torque_check_dt_s": job_defs[0].torque_dt,
            "chatter_skip_s": CHATTER_SKIP,
            "steady_after_s": STEADY_AFTER,
            "settle_s": SETTLE_S,
            "tangent_times_s": process_s_path().key_times[1:-1].tolist(),
            "program": program,
            "runs": runs,
            "seed_metrics": seed_metrics,
            "statistics": statistics,
            "ordering_tests": tests,
            "torque_check": {p: c.summary() for p, c in checks.items()},
            "reading": {p: r[1] for p, r in readings.items()},
            "drive_study": None
            if drive_rows is None
            else {"folder": str(drive_study), "table": ablation_table(drive_rows)},
            "damping_study": None
            if damping is None
            else {"folder": str(damping_study), "ratios": damping},
            "paper": {
                "smc_rmse_rad": PAPER_SMC_RMSE_RAD,
                "msmc_rmse_rad": PAPER_MSMC_RMSE_RAD,
                "msmc_max_abs_err_rad_below": PAPER_MSMC_MAX_ABS_ERR_RAD,
                "worst": PAPER_WORST,
                "robust_spread": ROBUST_SPREAD,
            },
            "gains": {
                c: {
                    "path": str(p),
                    "active": plain_table(gains[c].active),
                    "wrist": plain_table(gains[c].wrist),
                }
                for c, p in gain_paths["ideal"].items()
            },
            "servo_gains": {
                c: {
                    "path": str(p),
                    "active": plain_table(gains_by_set["servo"][c].active),
                    "wrist": plain_table(gains_by_set["servo"][c].wrist),
                }
                for c, p in gain_paths["servo"].items()
            },
            "dis1_disturbance_identical": all(np.array_equal(dis1[0], d) for d in dis1[1:]),
            "versions": versions(),
            "workers": workers if scheduler is None else None,
            "scheduler": scheduler,
            "jobs": len(job_defs),
            "job_wall_time_s": {f"{n}@seed{s}": o.wall_time_s for (n, s), o in outcomes.items()},
            "job_cpu_time_s_total": cpu,
        }
        summary["parent_cpu_time_s"] = time.process_time() - cpu0
        summary["wall_time_s"] = time.perf_counter() - wall0
        write_json(tmp / "summary.json", summary)
        write_report(
            tmp / "report.md",
            summary,
            gains_by_set,
            figures,
            {p: r[0] for p, r in readings.items()},
            Path(out_dir),
            captions,
        )
    return summary


def _means(statistics: dict[str, dict[str, Any]]) -> dict[str, float]:
    """The seed means of a run's scalar statistics (:func:`seed_statistics`): the one value of
    each statistic that the seed table, the claims and the reading all quote."""
    return {k: float(v["mean"]) for k, v in statistics.items()}


# ----------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``trimule reproduce``."""
    parser.add_argument(
        "--out",
        default=None,
        type=out_dir("reproduce"),
        help=f"output directory (default {DEFAULT_OUT}, with --quick {QUICK_OUT})",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"short horizon for CI: {QUICK_DURATION:g} s runs, torque check "
        f"every {QUICK_TORQUE_DT:g} s, {QUICK_SEEDS} seeds (numbers not "
        "comparable with the paper)",
    )
    parser.add_argument(
        "--seeds",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help=f"seeds of each noisy case of the paper (default {SEEDS}, {QUICK_SEEDS} with --quick)",
    )
    parser.add_argument(
        "--jobs",
        type=int_at_least(1),
        default=os.cpu_count() or 1,
        help="local worker processes (default: all cores)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of a running Dask scheduler to run the jobs on, e.g. "
        "tcp://127.0.0.1:8786 (default: local worker processes)",
    )
    parser.add_argument(
        "--damping-study",
        default=str(DAMPING_STUDY_DIR),
        metavar="DIR",
        help="folder of a finished `trimule study damping`, read for Fig. 9's "
        f"damping sweep if present (default {DAMPING_STUDY_DIR})",
    )
    parser.add_argument(
        "--drive",
        default="servo",
        type=drive_source_argument,
        metavar="NAME|FILE.toml",
        help="the drive the report sets beside the ideal one: servo (default, the bundled "
        "drives/servo.toml), a drive file, or ideal (none)",
    )
    parser.add_argument(
        "--servo-seeds",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help=f"seeds of each noisy paper case on that drive (default {SERVO_SEEDS}, "
        f"{QUICK_SERVO_SEEDS} with --quick)",
    )
    parser.add_argument(
        "--drive-study",
        default=str(DRIVE_STUDY_DIR),
        metavar="DIR",
        help="folder of a finished `trimule study drives`, read for the drive ablation if "
        f"present (default {DRIVE_STUDY_DIR})",
    )
    # Testing only: a directory whose <law>.toml override the bundled gain files.
    parser.add_argument("--gains-dir", default=None, help=argparse.SUPPRESS)


def main_reproduce(args: argparse.Namespace) -> int:
    """Run ``trimule reproduce``: 0 on success, 2 on bad input, 1 on a failed run."""
    out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    try:
        summary = reproduce(
            out,
            args.quick,
            args.jobs,
            args.gains_dir,
            args.scheduler,
            args.seeds,
            args.damping_study,
            args.drive,
            args.servo_seeds,
            args.drive_study,
        )
    except InputError as exc:
        print(f"trimule reproduce: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"trimule reproduce: interrupted; nothing was written to {out}", file=sys.stderr)
        return 130
    except TriMuleError as exc:
        kept = (
            "an earlier report there is kept as it was"
            if Path(out).exists()
            else "it was not created"
        )
        print(
            f"trimule reproduce: failed: {exc}; nothing was written to {out} ({kept})",
            file=sys.stderr,
        )
        return 1
    stats = summary["statistics"]
    for case in columns_of(summary):
        for c, d in RUNS:
            name = case.run(c, d)
            st = stats[name]
            n = st["rmse_rad_all"]["n"]
            print(
                f"{name:>22}: rmse_rad_all {st['rmse_rad_all']['mean']:.4g} rad, max |e| "
                f"{st['max_abs_err_rad']['mean']:.4g} rad, chattering "
                f"{st['chattering']['mean']:.4g} N m/s, contour "
                f"{st['contour_rmse_um']['mean']:.3g} um (mean of {n} seed"
                f"{'s' if n != 1 else ''})"
            )
    print(f"wrote {Path(out) / 'report.md'} in {summary['wall_time_s']:.1f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m trimule_mj.experiments.reproduce``: the same as ``trimule reproduce``."""
    parser = argparse.ArgumentParser(prog="trimule reproduce", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main_reproduce(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
