"""The report's set of figures: which it draws, their files, and Figs. 8 and 9's computed
captions."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from trimule_mj.experiments.case_study import (
    FIG8_RUNS,
    SEED,
    TRANSIENT_S,
)
from trimule_mj.experiments.figures.bars import rmse_bar_figure
from trimule_mj.experiments.figures.cases import case_figure, fig9_caption
from trimule_mj.experiments.figures.common import (
    COLUMN_WORDS,
    DIS1_WORDS,
    LABEL,
    WRIST_WORDS,
    column_suffix,
    fig8_traces,
    fig9_traces,
    figure_columns,
    run_on,
)
from trimule_mj.experiments.figures.errors import disturbance_figure, error_figure, fig8_caption
from trimule_mj.experiments.figures.torques import torque_comparison_figure
from trimule_mj.plotting import (
    save_figure,
)


def figure_captions(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    tangent_times: Sequence[float],
    transient: float = TRANSIENT_S,
    seed_metrics: Mapping[str, Sequence[Mapping[str, Any]]] | None = None,
) -> dict[str, str]:
    """The computed sentences of Figs. 8 and 9 per plant, keyed as :func:`write_figures`'
    files (``fig8 nominal``, ``fig9 cad``, ...), from the same {run name: seed-0 traces} and
    tangent times (s) :func:`write_figures` draws; ``seed_metrics`` ({run name: every seed's
    metrics}) gives Fig. 8 its seed-to-seed variation (:func:`fig8_seeds`)."""
    out: dict[str, str] = {}
    for plant in figure_columns(traces):
        out[f"fig8 {plant}"] = fig8_caption(
            fig8_traces(traces, plant), transient, fig8_seeds(seed_metrics, plant, transient)
        )
        out[f"fig9 {plant}"] = fig9_caption(
            fig9_traces(traces, plant), tangent_times, skip=transient
        )
    return out


def fig8_seeds(
    seed_metrics: Mapping[str, Sequence[Mapping[str, Any]]] | None, plant: str, transient: float
) -> dict[str, list[float]] | None:
    """Fig. 8's laws' RMS after the transient per seed on ``plant`` ({law label: rad}, paired
    by seed): each seed's ``rmse_rad_all_steady``, whose window (motion time t >=
    :data:`~trimule_mj.sim.metrics.STEADY_AFTER`) is the caption's only when ``transient``
    is that time; None otherwise, or without seed metrics."""
    from trimule_mj.sim.metrics import STEADY_AFTER

    if seed_metrics is None or transient != STEADY_AFTER:
        return None
    out = {}
    for name in FIG8_RUNS:
        values = [m.get("rmse_rad_all_steady") for m in seed_metrics[run_on(name, plant)]]
        out[LABEL[name.split("-")[0]]] = [float(v) for v in values if v is not None]
    return out


def iter_figures(
    checks: Mapping[str, Any],
    traces: Mapping[str, Mapping[str, np.ndarray]],
    statistics: Mapping[str, Mapping[str, Any]],
    tangent_times: Sequence[float],
    damping: Mapping[str, Mapping[str, Any]] | None = None,
) -> Iterator[tuple[str, str, Figure]]:
    """Every figure of the report, one at a time: (caption key, file name, Figure).
    Arguments as :func:`write_figures`'."""
    first = next(iter(checks.values()))
    for wrist, variant in first.analytic:
        columns = {
            p: (c.t, c.plant[wrist], c.analytic[(wrist, variant)]) for p, c in checks.items()
        }
        fig = torque_comparison_figure(
            columns,
            tangent_times,
            f"Fig. 6: S path driving torque, {WRIST_WORDS.get(wrist, wrist)}, {variant} model",
        )
        yield f"fig6 {wrist} {variant}", f"fig6_torque_{wrist}_{variant}.png", fig
    dis1 = traces["msmc-dis1"]
    yield "fig7", "fig7_disturbance.png", disturbance_figure(dis1["t"], dis1["disturbance"])
    for plant in figure_columns(traces):
        fig = error_figure(
            fig8_traces(traces, plant),
            f"Fig. 8: tracking errors under {DIS1_WORDS}, {COLUMN_WORDS[plant]}, seed {SEED}",
        )
        yield f"fig8 {plant}", f"fig8_errors_dis1{column_suffix(plant)}.png", fig
        fig = case_figure(
            fig9_traces(traces, plant),
            f"Fig. 9: MSMC errors, each panel on its own scale, dis0 / dis1 (variance "
            f"0.02 N^2 m^2) / dis2 (dis1 + damping), {COLUMN_WORDS[plant]}, seed {SEED}",
            tangent_times=tangent_times,
        )
        yield f"fig9 {plant}", f"fig9_msmc_disturbances{column_suffix(plant)}.png", fig
    yield "rmse", "rmse_bars.png", rmse_bar_figure(statistics)
    if damping:
        from trimule_mj.experiments.damping import damping_figure

        yield "damping", "fig9_damping.png", damping_figure(damping)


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
        tangent_times: times (s) of the path's tangent points, marked on Figs. 6 and 9.
        fig_dir: output folder (created).
        damping: per-law ratios of a damping study
            (:func:`trimule_mj.experiments.damping.damping_ratios`); None: no sweep figure.
    """
    del metrics
    fig_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    for key, name, fig in iter_figures(checks, traces, statistics, tangent_times, damping):
        save_figure(fig, fig_dir / name)
        files[key] = name
    return files
