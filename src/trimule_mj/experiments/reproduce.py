"""``trimule reproduce``: the paper's case study (Section 5, Figs. 6-9) regenerated as a report.

One command runs every job of the case study on the bundled model and gains, in parallel
worker processes, and writes into the output directory (all or nothing):

- ``report.md``: what was run and with what (versions, seed, gain files), the figures, the
  table of tracking metrics beside the paper's own numbers, a plain reading of that table
  computed from the numbers, and the torque-check numbers;
- ``figures/*.png``: Fig. 6 (torque check, per plant and model variant), Fig. 7 (the dis1
  disturbance), Fig. 8 (PID / SMC / MSMC errors under dis1), Fig. 9 (MSMC errors under
  dis0 / dis1 / dis2) and a bar chart of RMSE per run;
- ``summary.json``: every run's metrics by run name, the torque-check summary, versions,
  wall times;
- ``runs/<name>/``: ``metrics.json`` and ``traces.npz`` of each run (and ``run.rrd`` when
  :mod:`trimule_mj.record.recording` is available).

A failed or diverged run stops the command (exit 1, the message names the run and the
reason) and nothing is written: a missing output directory stays missing, and an output
directory that already holds an earlier report keeps it untouched.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import sys
import time
from collections.abc import Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.argtypes import int_at_least
from trimule_mj.control import GainSet, bundled_gains_path, load_gains
from trimule_mj.control.gains import plain_table
from trimule_mj.errors import InputError, SimulationError, TriMuleError
from trimule_mj.names import CONTROLLERS, PAPER_DISTURBANCES
from trimule_mj.parameters import TRIMULE
from trimule_mj.sim.torque_check import PLANTS, TORQUE_DT

DEFAULT_OUT = "out/reproduce"
SEED = 0
"""The one seed of every run: the dis1/dis2 noise of all runs is drawn from it (dis0 draws
nothing), so the three dis1 runs see the very same disturbance sequence."""
QUICK_DURATION = 1.0
"""Simulated time of every run under ``--quick`` (s); a full run covers the 16 s path."""
QUICK_TORQUE_DT = 0.1
"""Sampling step of the torque check under ``--quick`` (s); the full check uses TORQUE_DT."""
VARIANT = "exact"
"""The analytic model variant the controllers use."""

RUNS: tuple[tuple[str, str], ...] = (
    ("pid", "dis1"),
    ("smc", "dis1"),
    ("msmc", "dis1"),
    ("msmc", "dis0"),
    ("msmc", "dis2"),
)
"""(controller, disturbance) of every closed-loop run; msmc-dis1 serves Fig. 8 and Fig. 9."""
FIG8_RUNS = ("pid-dis1", "smc-dis1", "msmc-dis1")
FIG9_RUNS = ("msmc-dis0", "msmc-dis1", "msmc-dis2")
TORQUE_JOB = "torque-check"

# The paper's own numbers, Zhao et al. 2024, Section 5 "Control behavior analysis" (the text
# after Figs. 7-9): with MSMC "the three active joints' maximum tracking errors don't exceed
# 0.02 rad", "the root-mean-square error is remarkably reduced from 0.039 rad to 0.011 rad"
# (SMC -> MSMC, reference path, disturbance N(0, 0.02)), and PID is the worst of the three
# ("the control performance of the proposed MSMC and the SMC ... is much better than that of
# PID control"). Comparison targets for the report only, never test fixtures.
PAPER_SMC_RMSE_RAD = 0.039
PAPER_MSMC_RMSE_RAD = 0.011
PAPER_MSMC_MAX_ABS_ERR_RAD = 0.02
PAPER_WORST = "pid"

TABLE_EXPLANATION = """\
Each row is one closed-loop run along the S path: controller, disturbance case, seed 0.
Errors are e = theta - theta_r of the three active motors in motor-angle coordinates
(rad; theta_i = 2 pi q_i / p, so 1 rad of motor angle is {mm_per_rad:.3f} mm of limb length),
over every control tick of the run (1 kHz, the start included).

- *RMSE e1, e2, e3*: root-mean-square error of each motor (rad).
- *RMSE all*: the root-mean-square over the three motors together (rad),
  sqrt(mean(e1^2 + e2^2 + e3^2) / 3); this is the number set against the paper's single RMSE.
- *max abs e*: the largest |e| of any of the three motors at any tick (rad), against the
  paper's bound for MSMC.
- *chattering*: total variation of each motor's torque per second after the first
  {skip:g} s, averaged over the three motors (N m/s); smaller is smoother.
- *paper*: what the paper states for that controller and case (Section 5): it prints two
  RMSE values (SMC 0.039 rad, MSMC 0.011 rad, under its N(0, 0.02) disturbance), a bound on
  MSMC's maximum error (0.02 rad), that PID is the worst, and, for Fig. 9, only that the
  three disturbance cases differ little. A dash means the paper gives no number there.

dis0 is no disturbance; dis1 is white-noise torque N(0, 0.02) (variance 0.02 N^2 m^2) on
each active motor, drawn at the control rate from the seed; dis2 (the paper's "dis 3") is
dis1 plus viscous damping in the plant that the controllers' model does not know. The paper's
plant (Simscape) and its gains are not ours, so absolute values are expected to differ; the
orderings and ratios are what the reading below compares.
"""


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
        run_dir: where the worker writes the run's outputs.
    """

    name: str
    kind: str
    controller: str = ""
    disturbance: str = ""
    seed: int = SEED
    duration: float | None = None
    gains_path: str = ""
    torque_dt: float = TORQUE_DT
    run_dir: str = ""


@dataclass
class JobOutcome:
    """What a worker sends back: metrics and the traces the figures need, or the torque check."""

    name: str
    wall_time_s: float
    metrics: dict[str, Any] = field(default_factory=dict)
    traces: dict[str, np.ndarray] = field(default_factory=dict)
    check: Any = None


def run_name(controller: str, disturbance: str) -> str:
    """The name of a run in outputs and messages, e.g. ``msmc-dis1``."""
    return f"{controller}-{disturbance}"


def job_list(gain_paths: dict[str, Path], runs_dir: Path, quick: bool) -> list[Job]:
    """The case study's jobs: the torque check first (the longest), then the five runs."""
    duration = QUICK_DURATION if quick else None
    jobs = [Job(TORQUE_JOB, "torques", torque_dt=QUICK_TORQUE_DT if quick else TORQUE_DT)]
    for controller, disturbance in RUNS:
        name = run_name(controller, disturbance)
        jobs.append(Job(name, "run", controller, disturbance, SEED, duration,
                        str(gain_paths[controller]), run_dir=str(runs_dir / name)))  # fmt: skip
    return jobs


_WORKER: dict[str, Any] = {}


def _worker_context() -> tuple[Any, Any]:
    """The robot and the S path, loaded once per worker process."""
    if not _WORKER:
        import trimule_mj as tm

        _WORKER["robot"] = tm.load_robot()
        _WORKER["trajectory"] = tm.s_path()
    return _WORKER["robot"], _WORKER["trajectory"]


def run_job(job: Job) -> JobOutcome:
    """Do one job in this process (the worker's entry point)."""
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
    from trimule_mj.sim.outputs import write_run_outputs
    from trimule_mj.sim.torque_check import torque_check

    wall0 = time.perf_counter()
    robot, trajectory = _worker_context()
    if job.kind == "torques":
        check = torque_check(robot, trajectory, dt=job.torque_dt)
        return JobOutcome(job.name, time.perf_counter() - wall0, check=check)
    gains = load_gains(job.gains_path, job.controller)
    spec = RunSpec(job.controller, job.disturbance, job.seed, VARIANT, job.duration, gains,
                   job.name)  # fmt: skip
    result = run_closed_loop(robot, trajectory, spec)
    run_dir = Path(job.run_dir)
    tips = trajectory.tool_tip(result.traces["t"][::40])
    write_run_outputs(result, run_dir, robot.model, tips)
    traces = {k: result.traces[k] for k in ("t", "e", "tau", "disturbance")}
    return JobOutcome(job.name, time.perf_counter() - wall0, result.metrics, traces)


def run_jobs(jobs: Sequence[Job], workers: int) -> dict[str, JobOutcome]:
    """Run ``jobs`` in ``workers`` spawned processes with a progress bar on stderr.

    Spawned, not forked: MuJoCo and numba are not fork-safe once threads exist.

    Raises:
        SimulationError: the first job that failed, named, with its reason; the jobs not yet
            started are cancelled and the running ones are waited for.
    """
    from tqdm import tqdm

    context = multiprocessing.get_context("spawn")
    outcomes: dict[str, JobOutcome] = {}
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(jobs))),
                             mp_context=context) as pool:  # fmt: skip
        futures: dict[Future[JobOutcome], Job] = {pool.submit(run_job, j): j for j in jobs}
        with tqdm(total=len(jobs), desc="reproduce", unit="job", file=sys.stderr) as bar:
            for future in as_completed(futures):
                job = futures[future]
                try:
                    outcomes[job.name] = future.result()
                except Exception as exc:
                    pool.shutdown(wait=True, cancel_futures=True)
                    raise _job_failure(job, exc) from exc
                bar.set_postfix_str(job.name, refresh=False)
                bar.update()
    return outcomes


def _job_failure(job: Job, exc: Exception) -> TriMuleError:
    what = "run" if job.kind == "run" else "job"
    if isinstance(exc, BrokenProcessPool):
        return SimulationError(f"{what} {job.name} failed: a worker process died ({exc})")
    message = str(exc)
    if isinstance(exc, TriMuleError):
        if job.name not in message:
            message = f"{what} {job.name} failed: {message}"
        return type(exc)(message)
    return SimulationError(f"{what} {job.name} failed: {type(exc).__name__}: {message}")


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


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values))


ROBUST_SPREAD = 1.5
"""The reading of Fig. 9's "relatively small" difference: MSMC's RMSE under dis0, dis1 and
dis2 within this factor of each other (the project's issue states it so)."""


def read_table(runs: dict[str, dict[str, Any]], quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Plain-words reading of the metrics table, every statement computed from the numbers.

    Returns:
        (sentences, facts): the paragraph's sentences and the computed facts behind them.
    """
    rmse = {c: runs[run_name(c, "dis1")]["rmse_rad_all"] for c in CONTROLLERS}
    peak = {c: max(runs[run_name(c, "dis1")]["max_abs_err_rad"]) for c in CONTROLLERS}
    chatter = {c: _mean(runs[run_name(c, "dis1")]["chattering"]) for c in CONTROLLERS}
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
        s.append(f"Quick mode: every run covers only the first {QUICK_DURATION:g} s of the "
                 "16 s path, so these numbers check the pipeline and are not comparable with "
                 "the paper's.")  # fmt: skip
    s.append(
        "Under dis1 the RMSE over the three motors is "
        + ", ".join(f"{names[c]} {rmse[c]:.3g} rad" for c in CONTROLLERS)
        + ": the paper's ordering PID > SMC > MSMC "
        + ("holds" if ordering_holds else "does not hold")
        + f" (here {' > '.join(names[c] for c in order)})."
    )
    if order[0] == PAPER_WORST:
        s.append("PID has the largest RMSE, as in the paper"
                 + (" and also the largest max |e|." if facts["pid_worst_max_abs_err"]
                    else ", though not the largest max |e|."))  # fmt: skip
    else:
        s.append(f"PID is not the worst here: {names[order[0]]} has the largest RMSE.")
    if improvement >= 1.0:
        s.append(f"MSMC's RMSE is {improvement:.2f} times smaller than SMC's "
                 f"(paper: {PAPER_SMC_RMSE_RAD} -> {PAPER_MSMC_RMSE_RAD} rad, "
                 f"{paper_improvement:.2f} times).")  # fmt: skip
    else:
        s.append(f"MSMC's RMSE is {1.0 / improvement:.2f} times larger than SMC's, against "
                 f"the paper's {paper_improvement:.2f} times smaller.")  # fmt: skip
    s.append(f"In absolute terms SMC's RMSE is {facts['smc_rmse_over_paper']:.2g} times the "
             f"paper's {PAPER_SMC_RMSE_RAD} rad and MSMC's {facts['msmc_rmse_over_paper']:.2g} "
             f"times the paper's {PAPER_MSMC_RMSE_RAD} rad.")  # fmt: skip
    s.append(f"MSMC's largest |e| is {peak['msmc']:.3g} rad, "
             + ("within" if facts["msmc_within_paper_bound"] else "beyond")
             + f" the paper's bound of {PAPER_MSMC_MAX_ABS_ERR_RAD} rad.")  # fmt: skip
    ratio = facts["msmc_over_smc_chattering"]
    s.append(f"MSMC's chattering index is {ratio:.2f} of SMC's ("
             + ("below it: a smoother drive torque; the paper's \"much smoother\" is said of "
                "its error curves" if ratio < 1.0
                else "not below it: not smoother by this measure of the drive torque")
             + f"); PID's is {chatter['pid']:.3g} N m/s against SMC's {chatter['smc']:.3g} "
             f"and MSMC's {chatter['msmc']:.3g} N m/s.")  # fmt: skip
    rel = {d: msmc_cases[d] / msmc_cases["dis1"] for d in ("dis0", "dis2")}
    s.append("Across the disturbance cases MSMC's RMSE is "
             + ", ".join(f"{msmc_cases[d]:.3g} rad ({d})" for d in PAPER_DISTURBANCES)
             + f": dis0 is {rel['dis0']:.3g} times dis1's and dis2 {rel['dis2']:.3g} times, the "
             f"largest ({hi}) {spread:.3g} times the smallest ({lo}); MSMC under dis2 is "
             + ("above" if msmc_cases["dis2"] > rmse["pid"] else "below")
             + f" PID under dis1 ({rmse['pid']:.3g} rad). The paper shows this spread only as "
             "curves (Fig. 9) and calls the difference relatively small; taking that as the "
             f"three within a factor of {ROBUST_SPREAD:g}, it is "
             + ("reproduced here." if facts["msmc_cases_within_spread"]
                else "not reproduced here."))  # fmt: skip
    return s, facts


# ----------------------------------------------------------------------------- outputs


def _rmse_bar_figure(runs: dict[str, dict[str, Any]], path: Path) -> None:
    """RMSE per run and motor (rad, log axis) with the paper's two RMSE values marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = [run_name(c, d) for c, d in RUNS]
    series = [("motor 1", 0), ("motor 2", 1), ("motor 3", 2), ("all motors", None)]
    fig = Figure(figsize=(9, 5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    x = np.arange(len(names))
    width = 0.8 / len(series)
    for j, (label, i) in enumerate(series):
        values = [runs[n]["rmse_rad_all"] if i is None else runs[n]["rmse_rad"][i] for n in names]
        ax.bar(x + (j - (len(series) - 1) / 2) * width, values, width, label=label)
    for name, value in (("smc-dis1", PAPER_SMC_RMSE_RAD), ("msmc-dis1", PAPER_MSMC_RMSE_RAD)):
        k = names.index(name)
        ax.hlines(value, k - 0.45, k + 0.45, colors="black", linestyles="--", lw=1.5,
                  label="paper, all motors" if name == "smc-dis1" else None)  # fmt: skip
    ax.set_yscale("log")
    ax.set_xticks(x, names)
    ax.set_xlabel("run (controller-disturbance, seed 0)")
    ax.set_ylabel("RMSE of motor angle (rad)")
    ax.set_title("Tracking RMSE per run and motor, with the paper's values")
    ax.grid(alpha=0.3, axis="y", which="both")
    ax.legend(loc="best")
    fig.savefig(path, dpi=110)


def write_figures(outcomes: dict[str, JobOutcome], fig_dir: Path) -> dict[str, str]:
    """All figures into ``fig_dir``; returns {caption key: file name}."""
    from trimule_mj.experiments.figures import disturbance_figure, error_figure, torque_figure

    fig_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    check = outcomes[TORQUE_JOB].check
    for (plant, variant), tau in check.analytic.items():
        name = f"fig6_torque_{plant}_{variant}.png"
        torque_figure(check.t, check.plant[plant], tau,
                      f"Fig. 6: S path driving torque, {plant} plant, {variant} model",
                      fig_dir / name)  # fmt: skip
        files[f"fig6 {plant} {variant}"] = name
    dis1 = outcomes["msmc-dis1"].traces
    disturbance_figure(dis1["t"], dis1["disturbance"],
                       f"Fig. 7: imposed motor disturbance torque, dis1: N(0, 0.02), seed {SEED}",
                       fig_dir / "fig7_disturbance.png")  # fmt: skip
    files["fig7"] = "fig7_disturbance.png"
    label = {"pid": "PID", "smc": "SMC", "msmc": "MSMC"}
    error_figure({label[n.split("-")[0]]: outcomes[n].traces for n in FIG8_RUNS},
                 "Fig. 8: tracking errors of the active motors under dis1",
                 fig_dir / "fig8_errors_dis1.png")  # fmt: skip
    files["fig8"] = "fig8_errors_dis1.png"
    error_figure({n.split("-")[1]: outcomes[n].traces for n in FIG9_RUNS},
                 "Fig. 9: MSMC tracking errors under dis0, dis1, dis2",
                 fig_dir / "fig9_msmc_disturbances.png")  # fmt: skip
    files["fig9"] = "fig9_msmc_disturbances.png"
    _rmse_bar_figure({n: outcomes[n].metrics for n in outcomes if n != TORQUE_JOB},
                     fig_dir / "rmse_bars.png")  # fmt: skip
    files["rmse"] = "rmse_bars.png"
    return files


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _vec(values: Sequence[float]) -> str:
    return "[" + ", ".join(_fmt(v) for v in values) + "]"


def _gain_lines(gains: dict[str, GainSet]) -> list[str]:
    lines = []
    for c in CONTROLLERS:
        g = gains[c]
        lines.append(f"- **{c}**: `{g.source}` (format version {g.version})")
        for part, table in (("active", g.active), ("wrist", g.wrist)):
            values = ", ".join(
                f"{k} = {_vec(v) if isinstance(v, np.ndarray) else _fmt(v)}"
                for k, v in table.items()
            )
            lines.append(f"  - {part}: {values}")
    return lines


def _paper_cell(name: str) -> str:
    return {
        "pid-dis1": "worst of the three",
        "smc-dis1": f"RMSE {PAPER_SMC_RMSE_RAD}",
        "msmc-dis1": f"RMSE {PAPER_MSMC_RMSE_RAD}, max abs e < {PAPER_MSMC_MAX_ABS_ERR_RAD}",
    }.get(name, "-")


def metrics_table(runs: dict[str, dict[str, Any]]) -> list[str]:
    """The report's Markdown table of tracking metrics (rad, N m/s) beside the paper's."""
    head = ("| run | controller | disturbance | RMSE e1 (rad) | RMSE e2 (rad) | RMSE e3 (rad) "
            "| RMSE all (rad) | max abs e (rad) | chattering (N m/s) | paper (rad) |")  # fmt: skip
    lines = [head, "|" + "---|" * 10]
    for controller, disturbance in RUNS:
        name = run_name(controller, disturbance)
        m = runs[name]
        lines.append(
            f"| {name} | {controller} | {disturbance} | "
            + " | ".join(_fmt(v) for v in m["rmse_rad"])
            + f" | {_fmt(m['rmse_rad_all'])} | {_fmt(max(m['max_abs_err_rad']))}"
            f" | {_fmt(_mean(m['chattering']))} | {_paper_cell(name)} |"
        )
    return lines


def torque_table(summary: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """The torque-check numbers per plant and model variant (N m, relative)."""
    lines = ["| plant | model variant | rms diff (N m) | max abs diff (N m) | peak torque (N m) "
             "| rms diff / peak |", "|" + "---|" * 6]  # fmt: skip
    for plant in PLANTS:
        for variant, m in summary.get(plant, {}).items():
            lines.append(f"| {plant} | {variant} | {_vec(m['rms_diff_Nm'])} | "
                         f"{_vec(m['max_abs_diff_Nm'])} | {_vec(m['peak_torque_Nm'])} | "
                         f"{_vec(m['rel_rms'])} |")  # fmt: skip
    return lines


def write_report(path: Path, summary: dict[str, Any], gains: dict[str, GainSet],
                 figures: dict[str, str], sentences: list[str]) -> None:  # fmt: skip
    """report.md of a finished reproduction."""
    quick = summary["quick"]
    runs = summary["runs"]
    v = summary["versions"]
    horizon = f"{QUICK_DURATION:g} s (quick mode)" if quick else "the whole 16 s S path"
    L: list[str] = [
        "# Reproduction of the case study of Zhao et al. 2024 (Section 5, Figs. 6-9)",
        "",
        f"Generated by `trimule reproduce{' --quick' if quick else ''}` in "
        f"{summary['wall_time_s']:.1f} s of wall time with {summary['workers']} worker "
        "processes.",
    ]
    if quick:
        L += ["", f"**Quick mode**: runs stop after {QUICK_DURATION:g} s and the torque check "
              f"samples the path every {QUICK_TORQUE_DT:g} s. The numbers check the pipeline; "
              "they are not the reproduction."]  # fmt: skip
    L += ["", "## What was run", "",
          f"On the bundled plant (`models/trimule.xml`) along the paper's S path, controller "
          f"model variant `{VARIANT}`, horizon {horizon}, seed {SEED} for every run:", ""]
    L.append(f"- `{TORQUE_JOB}` (Fig. 6): analytic against plant driving torque along the path, "
             f"sampled every {summary['torque_check_dt_s']:g} s, for the plants "
             f"{', '.join(PLANTS)} and the model variants exact and paper "
             f"({summary['job_wall_time_s'][TORQUE_JOB]:.1f} s).")  # fmt: skip
    for controller, disturbance in RUNS:
        name = run_name(controller, disturbance)
        use = ["Fig. 7" if disturbance == "dis1" else "", "Fig. 8" if name in FIG8_RUNS else "",
               "Fig. 9" if name in FIG9_RUNS else ""]  # fmt: skip
        L.append(f"- `{name}`: {controller} under {disturbance} ({', '.join(u for u in use if u)};"
                 f" {summary['job_wall_time_s'][name]:.1f} s): "
                 f"[`runs/{name}/metrics.json`](runs/{name}/metrics.json), "
                 f"`runs/{name}/traces.npz`, [`runs/{name}/run.rrd`](runs/{name}/run.rrd) "
                 f"(`trimule view runs/{name}/run.rrd`).")  # fmt: skip
    same = summary["dis1_disturbance_identical"]
    L += ["", f"The three dis1 runs share seed {SEED}; their disturbance sequences are "
          + ("identical" if same else "NOT identical (unexpected)") + ", so Fig. 7 is the "
          "sequence every dis1 run saw."]  # fmt: skip
    L += ["", "### Versions", "", "| package | version |", "|---|---|"]
    L += [f"| {k} | {val} |" for k, val in v.items()]
    L += ["", "### Gain files", ""] + _gain_lines(gains)
    L += ["", "## Tracking: the table", ""] + metrics_table(runs)
    L += ["", TABLE_EXPLANATION.format(mm_per_rad=1e3 / TRIMULE.screw_ratio,
                                       skip=summary["chatter_skip_s"])]  # fmt: skip
    L += ["### Reading the table", "", " ".join(sentences), ""]
    L += [f"![RMSE per run](figures/{figures['rmse']})", ""]
    L += ["## Figures", "",
          "### Fig. 7: the imposed disturbance", "", f"![Fig. 7](figures/{figures['fig7']})", "",
          "### Fig. 8: PID, SMC and MSMC under dis1", "", f"![Fig. 8](figures/{figures['fig8']})",
          "", "### Fig. 9: MSMC under dis0, dis1, dis2", "",
          f"![Fig. 9](figures/{figures['fig9']})", ""]  # fmt: skip
    L += ["## Fig. 6: the torque check", "",
          "The driving torque of the three motors from the analytic model (eq. 40) against the "
          "plant's closed-chain inverse dynamics along the commanded path. `locked_wrist` holds "
          "the wrist still so the model's assumptions hold; `full` lets the wrist follow its "
          "commands, whose relative motion the model's lumped wrist does not see.", ""]
    L += torque_table(summary["torque_check"])
    L.append("")
    for key, name in figures.items():
        if key.startswith("fig6"):
            L += [f"![{key}](figures/{name})", ""]
    path.write_text("\n".join(L))


def reproduce(out_dir: str | os.PathLike[str], quick: bool = False, jobs: int | None = None,
              gains_dir: str | os.PathLike[str] | None = None) -> dict[str, Any]:  # fmt: skip
    """Run the case study and write its report into ``out_dir`` (all or nothing).

    Args:
        out_dir: output directory; created, or its earlier report replaced on success.
        quick: short horizon (QUICK_DURATION runs, torque check every QUICK_TORQUE_DT s).
        jobs: worker processes (default: all cores).
        gains_dir: a directory whose pid/smc/msmc.toml override the bundled gain files.

    Returns:
        The contents of summary.json.

    Raises:
        InputError: bad gain files or output path, before any run starts.
        SimulationError: a run failed or diverged (named); nothing is written and an earlier
            report in ``out_dir`` is left untouched.
    """
    from trimule_mj.outputs import staged_output, write_json
    from trimule_mj.sim.closed_loop import CHATTER_SKIP

    wall0 = time.perf_counter()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    workers = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if workers < 1:
        raise InputError(f"--jobs must be at least 1, got {workers}")
    gain_paths = gain_files(gains_dir)
    gains = validate_inputs(gain_paths, quick)
    with staged_output(out, last=("summary.json", "report.md")) as tmp:
        job_defs = job_list(gain_paths, tmp / "runs", quick)
        workers = min(workers, len(job_defs))
        outcomes = run_jobs(job_defs, workers)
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
            "workers": workers,
            "job_wall_time_s": {n: o.wall_time_s for n, o in outcomes.items()},
        }  # fmt: skip
        summary["wall_time_s"] = time.perf_counter() - wall0
        write_json(tmp / "summary.json", summary)
        write_report(tmp / "report.md", summary, gains, figures, sentences)
    return summary


# ----------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``trimule reproduce``."""
    parser.add_argument("--out", default=DEFAULT_OUT,
                        help=f"output directory (default {DEFAULT_OUT})")  # fmt: skip
    parser.add_argument("--quick", action="store_true",
                        help=f"short horizon for CI: {QUICK_DURATION:g} s runs, torque check "
                        f"every {QUICK_TORQUE_DT:g} s (numbers not comparable with the paper)")
    parser.add_argument("--jobs", type=int_at_least(1), default=os.cpu_count() or 1,
                        help="worker processes (default: all cores)")  # fmt: skip
    # Testing only: a directory whose pid/smc/msmc.toml override the bundled gain files.
    parser.add_argument("--gains-dir", default=None, help=argparse.SUPPRESS)


def main_reproduce(args: argparse.Namespace) -> int:
    """Run ``trimule reproduce``: 0 on success, 2 on bad input, 1 on a failed run."""
    try:
        summary = reproduce(args.out, args.quick, args.jobs, args.gains_dir)
    except InputError as exc:
        print(f"trimule reproduce: error: {exc}", file=sys.stderr)
        return 2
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
              f"{_mean(m['chattering']):.4g} N m/s")  # fmt: skip
    print(f"wrote {Path(args.out) / 'report.md'} in {summary['wall_time_s']:.1f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m trimule_mj.experiments.reproduce``: the same as ``trimule reproduce``."""
    parser = argparse.ArgumentParser(prog="trimule reproduce", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main_reproduce(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
