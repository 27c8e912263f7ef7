"""``trimule reproduce``: the paper's case study (Section 5, Figs. 6-9) regenerated as a report.

One command runs every job of the case study on the bundled model and gains, in parallel
worker processes (or on a Dask scheduler given by ``--scheduler``, through
:mod:`trimule_mj.experiments.runner`), and writes into the output directory (all or nothing):

- ``report.md``: what was run and with what (versions, seed, gain files), the figures, the
  table of tracking metrics beside the paper's own numbers, a plain reading of that table
  computed from the numbers, and the torque-check numbers;
- ``figures/*.png``: Fig. 6 (torque check, per plant and model variant), Fig. 7 (the dis1
  disturbance), Fig. 8 (PID / SMC / MSMC errors under dis1), Fig. 9 (MSMC errors under
  dis0 / dis1 / dis2) and a bar chart of RMSE per run;
- ``summary.json``: every run's metrics by run name, the torque-check summary, versions,
  wall times;
- ``runs/<name>/``: ``metrics.json`` and ``traces.npz`` of each run (and ``run.rrd`` when
  :mod:`trimule_mj.record` is available).

A failed or diverged run stops the command (exit 1, the message names the run and the
reason) and nothing is written: a missing output directory stays missing, and an output
directory that already holds an earlier report keeps it untouched.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.argtypes import int_at_least, out_dir
from trimule_mj.control import GainSet, bundled_gains_path, load_gains
from trimule_mj.control.gains import plain_table
from trimule_mj.errors import InputError, SimulationError, TriMuleError
from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    PAPER_WORST,
    QUICK_DURATION,
    QUICK_TORQUE_DT,
    RUNS,
    SEED,
    TORQUE_JOB,
    VARIANT,
    run_name,
)
from trimule_mj.experiments.figures import write_figures
from trimule_mj.experiments.report import mean, read_table, versions, write_report
from trimule_mj.names import CONTROLLERS
from trimule_mj.sim.torque_check import TORQUE_DT

DEFAULT_OUT = "out/reproduce"
# ----------------------------------------------------------------------------- jobs


@dataclass(frozen=True)
class Job:
    """One unit of work for a worker process.

    Attributes:
        name: run name (``pid-dis1``, ...) or ``torque-check``.
        kind: "run" or "torques".
        controller, disturbance, seed, duration: the run's spec (duration None: whole path).
        gains_path: the gain file the worker loads (validated beforehand).
        torque_dt: sampling step of the torque check (s).
    """

    name: str
    kind: str
    controller: str = ""
    disturbance: str = ""
    seed: int = SEED
    duration: float | None = None
    gains_path: str = ""
    torque_dt: float = TORQUE_DT


@dataclass
class JobOutcome:
    """What a worker sends back: a run's result (metrics and traces), or the torque check.

    The parent writes the run's outputs, so that workers of a remote scheduler need no access
    to the output directory.
    """

    name: str
    wall_time_s: float
    result: Any = None
    check: Any = None

    @property
    def metrics(self) -> dict[str, Any]:
        """The run's metrics ({} for the torque check)."""
        return {} if self.result is None else self.result.metrics

    @property
    def traces(self) -> dict[str, np.ndarray]:
        """The run's traces ({} for the torque check)."""
        return {} if self.result is None else self.result.traces


def job_list(gain_paths: dict[str, Path], quick: bool) -> list[Job]:
    """The case study's jobs: the torque check first (the longest), then the five runs."""
    duration = QUICK_DURATION if quick else None
    jobs = [Job(TORQUE_JOB, "torques", torque_dt=QUICK_TORQUE_DT if quick else TORQUE_DT)]
    for controller, disturbance in RUNS:
        name = run_name(controller, disturbance)
        jobs.append(Job(name, "run", controller, disturbance, SEED, duration,
                        str(gain_paths[controller])))  # fmt: skip
    return jobs


def run_job(job: Job) -> JobOutcome:
    """Do one job in this process (the workers' entry point)."""
    from trimule_mj.experiments.runner import RUN_LOCK, process_robot, process_s_path
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
    from trimule_mj.sim.torque_check import torque_check

    wall0 = time.perf_counter()
    robot, trajectory = process_robot(), process_s_path()
    if job.kind == "torques":
        check = torque_check(robot, trajectory, dt=job.torque_dt)
        return JobOutcome(job.name, time.perf_counter() - wall0, check=check)
    gains = load_gains(job.gains_path, job.controller)
    spec = RunSpec(job.controller, job.disturbance, job.seed, VARIANT, job.duration, gains,
                   job.name)  # fmt: skip
    with RUN_LOCK:
        result = run_closed_loop(robot, trajectory, spec)
    return JobOutcome(job.name, time.perf_counter() - wall0, result=result)


def write_run(outcome: JobOutcome, runs_dir: Path) -> None:
    """Write a finished run's metrics.json, traces.npz and run.rrd into ``runs_dir/<name>``."""
    from trimule_mj.experiments.runner import process_robot, process_s_path
    from trimule_mj.sim.outputs import write_run_outputs

    tips = process_s_path().tool_tip(outcome.traces["t"][::40])
    write_run_outputs(outcome.result, runs_dir / outcome.name, process_robot().model, tips)


def run_jobs(
    jobs: Sequence[Job], workers: int, runs_dir: Path, scheduler: str | None = None
) -> dict[str, JobOutcome]:
    """Run ``jobs`` (:func:`trimule_mj.experiments.runner.run_tasks`) with a progress bar on
    stderr, writing each run's outputs into ``runs_dir`` as it arrives.

    Raises:
        SimulationError: the first job that failed, named, with its reason; the jobs not yet
            started are cancelled and the running ones terminated.
        TriMuleError: the scheduler cannot be reached.
    """
    from tqdm import tqdm

    from trimule_mj.experiments.runner import run_tasks

    outcomes: dict[str, JobOutcome] = {}
    keys = [f"trimule-reproduce-{j.name}-{os.getpid()}-{time.time_ns()}" for j in jobs]
    with tqdm(total=len(jobs), desc="reproduce", unit="job", file=sys.stderr) as bar:
        for done in run_tasks(run_job, jobs, workers=None if scheduler else workers,
                              scheduler=scheduler, keys=keys):  # fmt: skip
            job = jobs[done.index]
            if done.error is not None:
                raise _job_failure(job, done.error) from done.error
            outcome = done.value
            assert outcome is not None
            if job.kind == "run":
                write_run(outcome, runs_dir)
            outcomes[job.name] = outcome
            bar.set_postfix_str(job.name, refresh=False)
            bar.update()
    return outcomes


def _job_failure(job: Job, exc: BaseException) -> TriMuleError:
    from trimule_mj.experiments.runner import describe_failure

    what = "run" if job.kind == "run" else "job"
    message = describe_failure(exc)
    if isinstance(exc, TriMuleError):
        if job.name not in message:
            message = f"{what} {job.name} failed: {message}"
        return type(exc)(message)
    return SimulationError(f"{what} {job.name} failed: {message}")


# ----------------------------------------------------------------------------- inputs


def gain_files(gains_dir: str | os.PathLike[str] | None) -> dict[str, Path]:
    """The gain file of each controller: the bundled one unless ``gains_dir`` holds
    ``<controller>.toml``.

    Raises:
        InputError: ``gains_dir`` is not a directory or holds none of pid/smc/msmc.toml.
    """
    paths = {c: bundled_gains_path(c) for c in CONTROLLERS}
    if gains_dir is None:
        return paths
    folder = Path(gains_dir)
    if not folder.is_dir():
        raise InputError(f"--gains-dir {folder}: not a directory")
    found = {c: folder / f"{c}.toml" for c in CONTROLLERS if (folder / f"{c}.toml").is_file()}
    if not found:
        raise InputError(f"--gains-dir {folder}: holds none of pid.toml, smc.toml, msmc.toml")
    paths.update(found)
    return paths


def validate_inputs(gain_paths: dict[str, Path], quick: bool) -> dict[str, GainSet]:
    """Load every gain file and check every run's spec before any work starts."""
    from trimule_mj.path.motion import s_path
    from trimule_mj.sim.closed_loop import RunSpec, validate_spec

    gains = {c: load_gains(p, c) for c, p in gain_paths.items()}
    trajectory = s_path()
    for controller, disturbance in RUNS:
        spec = RunSpec(controller, disturbance, SEED, VARIANT,
                       QUICK_DURATION if quick else None, gains[controller])  # fmt: skip
        validate_spec(spec, trajectory)
    return gains


# ----------------------------------------------------------------------------- outputs


def reproduce(out_dir: str | os.PathLike[str], quick: bool = False, jobs: int | None = None,
              gains_dir: str | os.PathLike[str] | None = None,
              scheduler: str | None = None) -> dict[str, Any]:  # fmt: skip
    """Run the case study and write its report into ``out_dir`` (all or nothing).

    Args:
        out_dir: output directory: missing, empty, or an earlier report, which is replaced
            whole on success (:func:`trimule_mj.outputs.staged_output`).
        quick: short horizon (QUICK_DURATION runs, torque check every QUICK_TORQUE_DT s).
        jobs: worker processes (default: all cores).
        gains_dir: a directory whose pid/smc/msmc.toml override the bundled gain files.
        scheduler: address of a running Dask scheduler to run the jobs on (``jobs`` is then
            the scheduler's business); None runs them in local worker processes.

    Returns:
        The contents of summary.json.

    Raises:
        InputError: bad gain files or output path, before any run starts.
        SimulationError: a run failed or diverged (named); nothing is written and an earlier
            report in ``out_dir`` is left untouched.
    """
    from trimule_mj.outputs import check_out_dir, staged_output, write_json
    from trimule_mj.sim.closed_loop import CHATTER_SKIP

    wall0 = time.perf_counter()
    out = check_out_dir(out_dir, "reproduce")
    workers = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if workers < 1:
        raise InputError(f"--jobs must be at least 1, got {workers}")
    gain_paths = gain_files(gains_dir)
    gains = validate_inputs(gain_paths, quick)
    with staged_output(out, "reproduce") as tmp:
        job_defs = job_list(gain_paths, quick)
        workers = min(workers, len(job_defs))
        outcomes = run_jobs(job_defs, workers, tmp / "runs", scheduler)
        runs = {j.name: outcomes[j.name].metrics for j in job_defs if j.kind == "run"}
        check = outcomes[TORQUE_JOB].check
        dis1 = [outcomes[n].traces["disturbance"] for n in runs if n.endswith("-dis1")]
        figures = write_figures(outcomes, tmp / "figures")
        sentences, facts = read_table(runs, quick)
        np.savez(tmp / "torque_check.npz", t=check.t,
                 **{f"plant_{p}": v for p, v in check.plant.items()},
                 **{f"analytic_{p}_{v}": a for (p, v), a in check.analytic.items()})  # fmt: skip
        summary: dict[str, Any] = {
            "quick": quick,
            "seed": SEED,
            "variant": VARIANT,
            "horizon_s": QUICK_DURATION if quick else None,
            "torque_check_dt_s": job_defs[0].torque_dt,
            "chatter_skip_s": CHATTER_SKIP,
            "runs": runs,
            "torque_check": check.summary(),
            "reading": facts,
            "paper": {
                "smc_rmse_rad": PAPER_SMC_RMSE_RAD,
                "msmc_rmse_rad": PAPER_MSMC_RMSE_RAD,
                "msmc_max_abs_err_rad_below": PAPER_MSMC_MAX_ABS_ERR_RAD,
                "worst": PAPER_WORST,
            },
            "gains": {c: {"path": str(p), "active": plain_table(gains[c].active),
                          "wrist": plain_table(gains[c].wrist)} for c, p in gain_paths.items()},
            "dis1_disturbance_identical": all(np.array_equal(dis1[0], d) for d in dis1[1:]),
            "versions": versions(),
            "workers": workers if scheduler is None else None,
            "scheduler": scheduler,
            "job_wall_time_s": {n: o.wall_time_s for n, o in outcomes.items()},
        }  # fmt: skip
        summary["wall_time_s"] = time.perf_counter() - wall0
        write_json(tmp / "summary.json", summary)
        write_report(tmp / "report.md", summary, gains, figures, sentences)
    return summary


# ----------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``trimule reproduce``."""
    parser.add_argument("--out", default=DEFAULT_OUT, type=out_dir("reproduce"),
                        help=f"output directory (default {DEFAULT_OUT})")  # fmt: skip
    parser.add_argument("--quick", action="store_true",
                        help=f"short horizon for CI: {QUICK_DURATION:g} s runs, torque check "
                        f"every {QUICK_TORQUE_DT:g} s (numbers not comparable with the paper)")
    parser.add_argument("--jobs", type=int_at_least(1), default=os.cpu_count() or 1,
                        help="local worker processes (default: all cores)")  # fmt: skip
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of a running Dask scheduler to run the jobs on, e.g. "
                             "tcp://127.0.0.1:8786 (default: local worker processes)")  # fmt: skip
    # Testing only: a directory whose pid/smc/msmc.toml override the bundled gain files.
    parser.add_argument("--gains-dir", default=None, help=argparse.SUPPRESS)


def main_reproduce(args: argparse.Namespace) -> int:
    """Run ``trimule reproduce``: 0 on success, 2 on bad input, 1 on a failed run."""
    try:
        summary = reproduce(args.out, args.quick, args.jobs, args.gains_dir, args.scheduler)
    except InputError as exc:
        print(f"trimule reproduce: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"trimule reproduce: interrupted; nothing was written to {args.out}",
              file=sys.stderr)  # fmt: skip
        return 130
    except TriMuleError as exc:
        kept = ("an earlier report there is kept as it was" if Path(args.out).exists()
                else "it was not created")  # fmt: skip
        print(f"trimule reproduce: failed: {exc}; nothing was written to {args.out} ({kept})",
              file=sys.stderr)  # fmt: skip
        return 1
    runs = summary["runs"]
    for name, m in runs.items():
        print(f"{name:>10}: rmse_rad_all {m['rmse_rad_all']:.4g} rad, max |e| "
              f"{max(m['max_abs_err_rad']):.4g} rad, chattering "
              f"{mean(m['chattering']):.4g} N m/s")  # fmt: skip
    print(f"wrote {Path(args.out) / 'report.md'} in {summary['wall_time_s']:.1f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m trimule_mj.experiments.reproduce``: the same as ``trimule reproduce``."""
    parser = argparse.ArgumentParser(prog="trimule reproduce", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main_reproduce(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
