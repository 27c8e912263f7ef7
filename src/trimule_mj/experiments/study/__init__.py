"""Monte-Carlo robustness studies: model uncertainty, gain and disturbance sweeps.

A study is a TOML spec (``studies/*.toml``, format in ``docs/studies.md``) expanded into
points, each one closed-loop S-path run: controller x disturbance x seed x uncertainty
sample. The uncertainty acts on the plant only (:func:`trimule_mj.parameters.
perturb_parameters`); the controller keeps the nominal analytic model. Sample i is the same
plant for every controller, disturbance and seed (a paired comparison).

Points run in local worker processes, or on a Dask ``distributed`` cluster when a scheduler
address is given (:mod:`trimule_mj.experiments.runner`). The package: :mod:`.schema` (the
format's keys), :mod:`.spec` (a spec read and checked), :mod:`.uncertainty` (the plants'
dimensions), :mod:`.sweep` (the laws, seeds, drives and gains), :mod:`.points` (the plants
sampled and the points), :mod:`.columns` (the table's columns), :mod:`.execution` (running
and resuming), :mod:`.report` (the table and figures), :mod:`.worst` (worst.md), :mod:`.cli`.
Every result is written to ``<out>/points/<id>.json`` as it arrives, so an interrupted study
keeps what finished and a re-run only runs the missing points. At the end the table
(``results.parquet``, ``results.csv``, one row per point sorted by id), the figures
(``figures/*.png``), ``worst.md`` and ``summary.json`` are assembled from those files.

A point that diverges (SimulationError) or has an input the run rejects (InputError) is a
``failed`` row with its message; it never stops the study.
"""

from __future__ import annotations

from trimule_mj.experiments.study.cli import add_arguments, main, main_study
from trimule_mj.experiments.study.columns import METRIC_COLUMNS, TIME_COLUMNS
from trimule_mj.experiments.study.execution import (
    StudyOutcome,
    execute_study,
    flatten_metrics,
    point_columns,
    point_gain_set,
    run_point,
    run_study,
)
from trimule_mj.experiments.study.points import expand_points, point_id, uncertainty_samples
from trimule_mj.experiments.study.report import read_table, write_table
from trimule_mj.experiments.study.spec import StudySpec, load_study, parse_study, resolve_spec_path
from trimule_mj.experiments.study.uncertainty import Dimension
from trimule_mj.experiments.study.worst import worst_cases_markdown
from trimule_mj.parameters import perturb

__all__ = [
    "METRIC_COLUMNS",
    "TIME_COLUMNS",
    "Dimension",
    "StudyOutcome",
    "StudySpec",
    "add_arguments",
    "execute_study",
    "expand_points",
    "flatten_metrics",
    "load_study",
    "main",
    "main_study",
    "parse_study",
    "perturb",
    "point_columns",
    "point_gain_set",
    "point_id",
    "read_table",
    "resolve_spec_path",
    "run_point",
    "run_study",
    "uncertainty_samples",
    "worst_cases_markdown",
    "write_table",
]
