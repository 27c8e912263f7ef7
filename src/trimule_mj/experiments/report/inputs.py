"""What every section of report.md is written from."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trimule_mj.control import GainSet


@dataclass(frozen=True)
class ReportInputs:
    """A finished reproduction, as the report's sections read it.

    Attributes:
        summary: summary.json's contents.
        gains: {gain set: {law: gains}} (the ideal drive's set and the servo drive's).
        figures: {figure key: file name in ``figures/``}.
        sentences: the reading of each report column's seed table
            (:func:`~trimule_mj.experiments.report.reading.read_table`), by column key.
        out: the output folder as the user named it (the commands the report suggests are
            relative to the folder reproduce ran in; the files it names, to this folder).
        captions: the computed sentences of Figs. 8 and 9 per column
            (:func:`trimule_mj.experiments.figures.figure_captions`).
    """

    summary: Mapping[str, Any]
    gains: Mapping[str, Mapping[str, GainSet]]
    figures: Mapping[str, str]
    sentences: Mapping[str, list[str]]
    out: Path
    captions: Mapping[str, str]
