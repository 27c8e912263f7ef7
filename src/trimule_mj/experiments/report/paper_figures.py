"""The report's Figs. 7, 8 and 9 with their computed captions."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from trimule_mj.experiments.report.inputs import ReportInputs


def figure_row(
    figures: Mapping[str, str], fig: str, columns: list[str], words: Mapping[str, str]
) -> list[str]:
    """A markdown table row of one figure's columns (``fig8 nominal``, ``fig8 servo``, ...)."""
    return [
        "| " + " | ".join(words[c] for c in columns) + " |",
        "|" + "---|" * len(columns),
        "| " + " | ".join(f"![{fig} {c}](figures/{figures[f'{fig} {c}']})" for c in columns) + " |",
    ]


def fig9_ratio(summary: Mapping[str, Any], plant: str) -> str:
    from trimule_mj.experiments.figures import FIGURE_COLUMNS

    r = summary["reading"][FIGURE_COLUMNS[plant].key]["msmc_rmse_over_dis1"]
    return f"{r['dis0']:.2g} and {r['dis2']:.2g}"


def section(report: ReportInputs) -> list[str]:
    """Figs. 7, 8 and 9, each with its caption (Figs. 8 and 9's computed from the runs)."""
    from trimule_mj.experiments.figures import COLUMN_WORDS, figure_columns

    summary, figures, captions = report.summary, report.figures, report.captions
    columns = figure_columns(summary["statistics"])
    return [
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
        *figure_row(figures, "fig8", columns, COLUMN_WORDS),
        "",
        "*Fig. 8: one column per law after the start transient on a shared scale (the "
        "raw error faint, its running RMS bold), and each law's running RMS over the whole "
        "run on a log scale. "
        + " ".join(f"{COLUMN_WORDS[p].capitalize()}: {captions[f'fig8 {p}']}" for p in columns)
        + "*",
        "",
        "### Fig. 9: MSMC under dis0, dis1, dis2",
        "",
        *figure_row(figures, "fig9", columns, COLUMN_WORDS),
        "",
        "*Fig. 9: one column per case, each panel on its own scale so every case is "
        "visible; MSMC's seed-mean RMSE under dis0 and dis2 is "
        + ", ".join(f"{fig9_ratio(summary, p)} ({COLUMN_WORDS[p]})" for p in columns)
        + " times its dis1 RMSE. "
        + " ".join(f"{COLUMN_WORDS[p].capitalize()}: {captions[f'fig9 {p}']}" for p in columns)
        + "*",
        "",
    ]
