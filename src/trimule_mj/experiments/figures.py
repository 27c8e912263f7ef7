"""Matplotlib figures (Agg canvas, no display): torque check, tracking errors, disturbance."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from trimule_mj.experiments.case_study import (
    FIG8_RUNS,
    FIG9_RUNS,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    RUNS,
    SEED,
    TORQUE_JOB,
    run_name,
)

if TYPE_CHECKING:
    from trimule_mj.experiments.reproduce import JobOutcome


MOTORS = ("motor 1", "motor 2", "motor 3")


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)


def _three_motor_figure(
    plot: Callable[[int, Axes], object], ylabels: list[str], title: str, path: Path,
    legend: bool = True, height: float = 7,
) -> None:
    """Three stacked axes sharing t (s), one per motor; ``plot(i, ax)`` draws motor i."""
    fig = Figure(figsize=(8, height), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        plot(i, ax)
        ax.set_ylabel(ylabels[i])
        ax.grid(alpha=0.3)
    if legend:
        axes[0].legend(loc="best")
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    _save(fig, path)


def torque_figure(t: np.ndarray, plant: np.ndarray, analytic: np.ndarray, title: str,
                  path: Path) -> None:  # fmt: skip
    """Fig. 6 style: analytic against plant driving torque of the three motors (N m)."""

    def plot(i: int, ax: Axes) -> None:
        ax.plot(t, plant[:, i], label="MuJoCo plant", lw=2.0, color="tab:blue")
        ax.plot(t, analytic[:, i], "--", label="analytic model", lw=1.2, color="tab:red")

    _three_motor_figure(plot, [f"{m} torque (N m)" for m in MOTORS], title, path)


def error_figure(runs: dict[str, dict[str, np.ndarray]], title: str, path: Path) -> None:
    """Tracking errors e_1..e_3 (rad) of several runs on shared axes (Figs. 8, 9)."""

    def plot(i: int, ax: Axes) -> None:
        for name, tr in runs.items():
            ax.plot(tr["t"], tr["e"][:, i], lw=0.8, label=name)

    _three_motor_figure(plot, [f"e{i + 1} (rad)" for i in range(3)], title, path)


def disturbance_figure(t: np.ndarray, torque: np.ndarray, title: str, path: Path) -> None:
    """The imposed motor disturbance torques (N m) (Fig. 7)."""
    labels = [f"{m} (N m)" for m in MOTORS]
    _three_motor_figure(lambda i, ax: ax.plot(t, torque[:, i], lw=0.5), labels, title, path,
                        legend=False, height=6)  # fmt: skip


def _rmse_bar_figure(runs: dict[str, dict[str, Any]], path: Path) -> None:
    """RMSE per run and motor (rad, log axis) with the paper's two RMSE values marked."""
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
                  label="paper, all motors" if name == "smc-dis1" else "_nolegend_")  # fmt: skip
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
