"""Matplotlib figures of ``trimule reproduce`` (Agg canvas, no display), from plain data.

Every figure sets the nominal and the cad plant side by side, keeps its legend off the data
(below the axes) and names its units; the report gives each a one-sentence caption.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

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
    TRANSIENT_S,
    run_name,
)
from trimule_mj.names import PLANTS

MOTORS = ("motor 1", "motor 2", "motor 3")
DIS1_WORDS = "dis1: N(0, 0.02), a variance of 0.02 N^2 m^2"
"""How every title names the dis1 noise: the paper's N(0, 0.02) is a variance."""
LABEL = {"pid": "PID", "smc": "SMC", "msmc": "MSMC"}


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=100)


def _legend_below(fig: Figure, ax: Axes, ncol: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False)


def _mark_tangents(ax: Axes, tangent_times: Sequence[float]) -> None:
    for t in tangent_times:
        ax.axvline(t, color="grey", lw=0.6, ls=":")


def torque_figure(
    t: np.ndarray, plant: np.ndarray, analytic: np.ndarray, title: str, path: Path
) -> None:
    """One plant's torque check (``trimule torques``): plant and analytic driving torque of
    the three motors (N m) and their residual on its own scale per motor."""
    torque_comparison_figure({"": (t, plant, analytic)}, (), title, path)


def torque_comparison_figure(
    columns: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    tangent_times: Sequence[float],
    title: str,
    path: Path,
) -> None:
    """Fig. 6: plant and analytic driving torque of the three motors (N m), and their
    residual on its own scale per motor, one column per plant; tangent points dotted.

    Args:
        columns: {plant label: (t (s), plant torque (n, 3) N m, analytic torque (n, 3) N m)}.
        tangent_times: times (s) to mark; () marks none.
        title: the figure's title. path: the PNG.
    """
    fig = Figure(figsize=(6 * len(columns), 11), layout="constrained")
    axes = fig.subplots(6, len(columns), sharex=True, squeeze=False)
    for j, (label, (t, tau_p, tau_a)) in enumerate(columns.items()):
        for i in range(3):
            ax = axes[i, j]
            ax.plot(t, tau_p[:, i], lw=2.0, color="tab:blue", label="MuJoCo plant")
            ax.plot(t, tau_a[:, i], "--", lw=1.2, color="tab:red", label="analytic model")
            ax.set_ylabel(f"{MOTORS[i]} torque (N m)")
            r = axes[3 + i, j]
            r.plot(
                t,
                tau_p[:, i] - tau_a[:, i],
                lw=0.9,
                color="black",
                label="plant - analytic (own scale per motor)",
            )
            r.set_ylabel(f"{MOTORS[i]} residual (N m)")
        if label:
            axes[0, j].set_title(f"{label} plant")
        for ax in axes[:, j]:
            _mark_tangents(ax, tangent_times)
            ax.grid(alpha=0.3)
        axes[-1, j].set_xlabel("t (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra_h, extra_l = axes[3, 0].get_legend_handles_labels()
    handles, labels = handles + extra_h, labels + extra_l
    if len(tangent_times):
        handles.append(axes[0, 0].axvline(np.nan, color="grey", lw=0.6, ls=":"))
        labels.append("tangent points (curvature jumps)")
    fig.legend(handles, labels, loc="outside lower center", ncol=4, frameon=False)
    fig.suptitle(title)
    _save(fig, path)


def disturbance_figure(t: np.ndarray, torque: np.ndarray, path: Path) -> None:
    """Fig. 7: the imposed motor disturbance torques (N m) of seed 0."""
    fig = Figure(figsize=(9, 6), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, torque[:, i], lw=0.4)
        ax.set_ylabel(f"{MOTORS[i]} (N m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title(f"Fig. 7: imposed motor disturbance torque, {DIS1_WORDS}, seed {SEED}")
    _save(fig, path)


def error_figure(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    title: str,
    path: Path,
    transient: float = TRANSIENT_S,
) -> None:
    """Fig. 8: tracking errors e1..e3 (rad) of several runs, the whole run (left) and after
    the start transient (right, own scale)."""
    fig = Figure(figsize=(12, 8), layout="constrained")
    axes = fig.subplots(3, 2, squeeze=False)
    for i in range(3):
        for label, tr in traces.items():
            axes[i, 0].plot(tr["t"], tr["e"][:, i], lw=0.6, label=label)
            late = tr["t"] >= transient
            axes[i, 1].plot(tr["t"][late], tr["e"][late, i], lw=0.6, label=label)
        axes[i, 0].set_ylabel(f"e{i + 1} (rad)")
        for ax in axes[i]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("whole run")
    axes[0, 1].set_title(f"after the start transient, t >= {transient:g} s")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    _legend_below(fig, axes[0, 0], len(traces))
    fig.suptitle(title)
    _save(fig, path)


def case_figure(traces: Mapping[str, Mapping[str, np.ndarray]], title: str, path: Path) -> None:
    """Fig. 9: one column per case, one row per motor, e (rad) on each panel's own scale (the
    cases differ by orders of magnitude: on a shared scale dis0 would be a flat line)."""
    fig = Figure(figsize=(12, 7), layout="constrained")
    axes = fig.subplots(3, len(traces), sharex=True, squeeze=False)
    for j, (label, tr) in enumerate(traces.items()):
        for i in range(3):
            axes[i, j].plot(tr["t"], tr["e"][:, i], lw=0.5, color=f"C{j}")
            axes[i, j].grid(alpha=0.3)
        axes[0, j].set_title(label)
        axes[-1, j].set_xlabel("t (s)")
    for i in range(3):
        axes[i, 0].set_ylabel(f"e{i + 1} (rad)")
    fig.suptitle(title)
    _save(fig, path)


def rmse_bar_figure(statistics: Mapping[str, Mapping[str, Any]], path: Path) -> None:
    """RMSE over the three motors per paper case and plant (rad, log axis): seed mean with its
    95 % interval, the paper's two values marked."""
    names = [run_name(c, d) for c, d in RUNS]
    fig = Figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(names))
    width = 0.8 / len(PLANTS)
    for j, plant in enumerate(PLANTS):
        stats = [statistics[run_name(c, d, plant)]["rmse_rad_all"] for c, d in RUNS]
        mean = np.array([s["mean"] for s in stats])
        lo = np.array([s["ci95"][0] for s in stats])
        hi = np.array([s["ci95"][1] for s in stats])
        ax.bar(
            x + (j - (len(PLANTS) - 1) / 2) * width,
            mean,
            width,
            yerr=[mean - lo, hi - mean],
            capsize=3,
            label=f"{plant} plant",
        )
    for name, value in (("smc-dis1", PAPER_SMC_RMSE_RAD), ("msmc-dis1", PAPER_MSMC_RMSE_RAD)):
        k = names.index(name)
        ax.hlines(
            value,
            k - 0.45,
            k + 0.45,
            colors="black",
            linestyles="--",
            lw=1.5,
            label="paper" if name == "smc-dis1" else "_nolegend_",
        )
    ax.set_yscale("log")
    ax.set_xticks(x, names)
    ax.set_xlabel("run (controller-disturbance)")
    ax.set_ylabel("RMSE over the three motors (rad), seed mean")
    ax.set_title(f"Tracking RMSE, mean and 95 % interval over seeds ({DIS1_WORDS})")
    ax.grid(alpha=0.3, axis="y", which="both")
    _legend_below(fig, ax, len(PLANTS) + 1)
    _save(fig, path)


def _on(name: str, plant: str) -> str:
    """The run ``name`` (``msmc-dis1``) on ``plant``."""
    controller, disturbance = name.split("-")
    return run_name(controller, disturbance, plant)


def write_figures(
    checks: Mapping[str, Any],
    traces: Mapping[str, Mapping[str, np.ndarray]],
    metrics: Mapping[str, Mapping[str, Any]],
    statistics: Mapping[str, Mapping[str, Any]],
    tangent_times: Sequence[float],
    fig_dir: Path,
    damping: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, str]:
    """Every figure into ``fig_dir``; returns {caption key: file name}.

    Args:
        checks: {plant: TorqueCheck} (:func:`trimule_mj.sim.torque_check.torque_check`).
        traces: {run name: seed-0 traces}, the run names of :func:`run_name`.
        metrics: {run name: seed-0 metrics} (kept for callers' symmetry; figures use traces).
        statistics: {run name: seed statistics}
            (:func:`trimule_mj.experiments.seeds.seed_statistics`).
        tangent_times: times (s) of the path's tangent points, marked on Fig. 6.
        fig_dir: output folder (created).
        damping: per-law ratios of a damping study
            (:func:`trimule_mj.experiments.damping.damping_ratios`); None: no sweep figure.
    """
    del metrics
    fig_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    first = next(iter(checks.values()))
    for wrist, variant in first.analytic:
        name = f"fig6_torque_{wrist}_{variant}.png"
        columns = {
            p: (c.t, c.plant[wrist], c.analytic[(wrist, variant)]) for p, c in checks.items()
        }
        torque_comparison_figure(
            columns,
            tangent_times,
            f"Fig. 6: S path driving torque, wrist {wrist.replace('_', ' ')}, {variant} model",
            fig_dir / name,
        )
        files[f"fig6 {wrist} {variant}"] = name
    dis1 = traces["msmc-dis1"]
    disturbance_figure(dis1["t"], dis1["disturbance"], fig_dir / "fig7_disturbance.png")
    files["fig7"] = "fig7_disturbance.png"
    for plant in PLANTS:
        suffix = "" if plant == "nominal" else f"_{plant}"
        runs8 = {LABEL[n.split("-")[0]]: traces[_on(n, plant)] for n in FIG8_RUNS}
        error_figure(
            runs8,
            f"Fig. 8: tracking errors under {DIS1_WORDS}, {plant} plant, seed {SEED}",
            fig_dir / f"fig8_errors_dis1{suffix}.png",
        )
        files[f"fig8 {plant}"] = f"fig8_errors_dis1{suffix}.png"
        runs9 = {n.split("-")[1]: traces[_on(n, plant)] for n in FIG9_RUNS}
        case_figure(
            runs9,
            f"Fig. 9: MSMC errors, dis0 / dis1 (variance 0.02 N^2 m^2) / "
            f"dis2 (dis1 + damping), {plant} plant, seed {SEED}",
            fig_dir / f"fig9_msmc_disturbances{suffix}.png",
        )
        files[f"fig9 {plant}"] = f"fig9_msmc_disturbances{suffix}.png"
    rmse_bar_figure(statistics, fig_dir / "rmse_bars.png")
    files["rmse"] = "rmse_bars.png"
    if damping:
        from trimule_mj.experiments.damping import damping_figure

        damping_figure(damping, fig_dir / "fig9_damping.png")
        files["damping"] = "fig9_damping.png"
    return files
