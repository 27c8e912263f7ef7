"""The report's figures (Figs. 6-9, the RMSE bars, the damping sweep) and their computed
captions, one module per figure family: ``torques`` (Fig. 6), ``errors`` (Figs. 7 and 8),
``cases`` (Fig. 9), ``bars`` (the RMSE bars), ``common`` (what they share) and ``figure_set``
(the set the report draws)."""

from __future__ import annotations

from trimule_mj.experiments.figures.bars import rmse_bar_figure
from trimule_mj.experiments.figures.cases import case_figure, fig9_caption, fig9_steps, one_sided
from trimule_mj.experiments.figures.common import (
    COLUMN_WORDS,
    FIGURE_COLUMNS,
    WRIST_WORDS,
    figure_columns,
    running_rms,
)
from trimule_mj.experiments.figures.errors import (
    MARGIN_SDS,
    band_groups,
    disturbance_figure,
    error_figure,
    fig8_caption,
)
from trimule_mj.experiments.figures.figure_set import figure_captions, iter_figures, write_figures
from trimule_mj.experiments.figures.torques import torque_comparison_figure, torque_figure

__all__ = [
    "COLUMN_WORDS",
    "FIGURE_COLUMNS",
    "MARGIN_SDS",
    "WRIST_WORDS",
    "band_groups",
    "case_figure",
    "disturbance_figure",
    "error_figure",
    "fig8_caption",
    "fig9_caption",
    "fig9_steps",
    "figure_captions",
    "figure_columns",
    "iter_figures",
    "one_sided",
    "rmse_bar_figure",
    "running_rms",
    "torque_comparison_figure",
    "torque_figure",
    "write_figures",
]
