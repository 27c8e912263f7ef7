"""report.md of ``trimule reproduce``: one file per section, composed in the report's order.

Each section module owns its markdown, its figures' captions and the summary keys it reads
(``section(report) -> lines``); :func:`write_report` only puts them in order.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from trimule_mj.control import GainSet
from trimule_mj.experiments.report import (
    appendix,
    claims,
    damping,
    drive,
    header,
    paper_figures,
    program,
    torque,
    tracking,
)
from trimule_mj.experiments.report.appendix import versions
from trimule_mj.experiments.report.common import columns_of
from trimule_mj.experiments.report.inputs import ReportInputs
from trimule_mj.experiments.report.reading import read_table

__all__ = ["SECTIONS", "ReportInputs", "columns_of", "read_table", "versions", "write_report"]

SECTIONS: tuple[Callable[[ReportInputs], list[str]], ...] = (
    header.section,
    claims.section,
    tracking.section,
    drive.section,
    program.section,
    paper_figures.section,
    damping.section,
    torque.section,
    appendix.section,
)
"""The report's sections in order, each ``section(report) -> markdown lines``."""


def write_report(
    path: Path,
    summary: Mapping[str, Any],
    gains: Mapping[str, Mapping[str, GainSet]],
    figures: Mapping[str, str],
    sentences: Mapping[str, list[str]],
    out: Path,
    captions: Mapping[str, str],
) -> None:
    """Write report.md of a finished reproduction to ``path``: every section of
    :data:`SECTIONS` in order (the arguments as :class:`ReportInputs` names them)."""
    report = ReportInputs(summary, gains, figures, sentences, out, captions)
    lines = [line for section in SECTIONS for line in section(report)]
    path.write_text("\n".join(lines) + "\n")
