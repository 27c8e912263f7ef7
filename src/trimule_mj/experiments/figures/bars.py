"""The RMSE bars: each case's seed mean and 95 % interval per plant, beside the paper's values."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    RUNS,
    run_name,
)
from trimule_mj.experiments.figures.common import COLUMN_WORDS, DIS1_WORDS, figure_columns, run_on
from trimule_mj.plotting import (
    _finish,
    legend_below,
    new_figure,
)


def _disturbance_words(disturbance: str) -> str:
    from trimule_mj.plant.disturbance import MOTOR_DAMPING

    return {
        "dis0": "dis0: no disturbance",
        "dis1": DIS1_WORDS,
        "dis2": f"dis2: dis1 + unmodelled motor damping {MOTOR_DAMPING:g} N m s/rad",
    }.get(disturbance, disturbance)


def rmse_bar_figure(
    statistics: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """RMSE over the three motors per paper case and plant (rad, log axis): seed mean with its
    95 % interval, the paper's two values marked; saved to ``path`` if given."""
    names = [run_name(c, d) for c, d in RUNS]
    fig = new_figure((10.0, 5.5))
    ax = fig.subplots()
    x = np.arange(len(names))
    columns = figure_columns(statistics)
    width = 0.8 / len(columns)
    for j, plant in enumerate(columns):
        stats = [statistics[run_on(n, plant)]["rmse_rad_all"] for n in names]
        mean = np.array([s["mean"] for s in stats])
        lo = np.array([s["ci95"][0] for s in stats])
        hi = np.array([s["ci95"][1] for s in stats])
        ax.bar(
            x + (j - (len(columns) - 1) / 2) * width,
            mean,
            width,
            yerr=[mean - lo, hi - mean],
            capsize=3,
            label=COLUMN_WORDS[plant],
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
            label="paper (dis1)" if name == "smc-dis1" else "_nolegend_",
        )
    ax.set_yscale("log")
    ax.set_xticks(x, names)
    ax.set_xlabel("run (controller-disturbance)")
    ax.set_ylabel("RMSE over the three motors (rad), seed mean")
    disturbances = sorted({d for _, d in RUNS})
    fig.suptitle(
        "Tracking RMSE per run, seed mean and 95 % interval over seeds ("
        + "; ".join(_disturbance_words(d) for d in disturbances)
        + ")"
    )
    ax.grid(alpha=0.3, axis="y", which="both")
    handles, labels = ax.get_legend_handles_labels()
    legend_below(fig, handles, labels)
    return _finish(fig, path)
