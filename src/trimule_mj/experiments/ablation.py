"""Which non-ideality of a real axis moves the numbers: the drive ablation.

Reads the table of the bundled ``drives`` study (``studies/drives.toml``: every law under dis1
on the ideal drive, the compliant plant alone, the compliant plant plus one of the servo
drive's other non-idealities at a time, and the servo drive whole, all with the servo gain
set) and gives, per law and drive, the seed means of the tracking, tool-tip and vibration
metrics, and per law the non-ideality whose addition to the compliant plant moves its RMSE
the most, and the one whose removal from the whole servo drive does.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.names import LAWS
from trimule_mj.plant.drive import drive_label
from trimule_mj.sim.metrics import METRIC

DRIVE_STUDY_DIR = Path("out") / "studies" / "drives"
"""Where ``trimule study drives`` writes by default (relative to the working directory)."""
BASE = "compliant"
"""The ablation's starting point: the compliant plant alone (``drives/ablation/``)."""
ALL = "servo"
"""The servo drive whole."""
LIMIT_CYCLE_RAD = 1.0
"""A law whose seed-mean RMSE on a drive exceeds this (rad of motor angle: 1.6 mm of limb
length) is in a limit cycle there, its torque at the limits, not tracking; the "tracking"
answers of :func:`ablation_table` leave such drives out."""
ADDED = BASE + "-"
"""The prefix of a drive that adds one non-ideality to the compliant plant."""
REMOVED = ALL + "-no-"
"""The prefix of a drive that takes one non-ideality away from the servo drive."""


def drive_order(name: str) -> tuple[int, str]:
    """The table's order: ideal, compliant, compliant plus one, servo less one, servo."""
    rank = (
        0
        if name == "ideal"
        else 1
        if name == BASE
        else 2
        if name.startswith(ADDED)
        else 3
        if name.startswith(REMOVED)
        else 5
        if name == ALL
        else 4
    )
    return rank, name


COLUMNS = (
    "rmse_rad_all",
    "tip_rmse_um",
    "contour_rmse_um",
    "chattering",
    "screw_ripple_N",
    "tip_vibration_um",
)
"""The ablation table's metrics (headings from :data:`trimule_mj.sim.metrics.METRICS`); a list
metric reduced as declared there (the chattering over the motors, the ripple over the screws:
their mean)."""


def read_drive_study(folder: str | os.PathLike[str]) -> list[dict[str, Any]] | None:
    """The rows of a finished drives study in ``folder``; None if there is none (no table, or
    a table without the ablation's drives)."""
    table = Path(folder) / "results.parquet"
    if not table.is_file():
        return None
    from trimule_mj.experiments.study import read_table

    rows = read_table(table)
    names = {drive_label(str(r.get("drive", "ideal"))) for r in rows}
    if not rows or BASE not in names or ALL not in names:
        return None
    return rows


def ablation_table(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """{"drives": [...], "laws": {law: {drive: {metric: seed mean, "seeds": n, "failed": n}}},
    "added": {law: {...}}, "removed": {law: {...}}} from the study's rows.

    ``added[law]`` names the non-ideality whose addition to the compliant plant (a drive
    ``compliant-X``) moves the law's seed-mean RMSE the most, in |log ratio|: ``what`` (X),
    ``ratio`` (that drive's RMSE over the compliant plant's). ``removed[law]`` names the one
    whose removal from the servo drive (``servo-no-X``) moves it the most: ``what``, ``ratio``
    (that drive's RMSE over the servo drive's). Both also give ``servo_over_compliant``.
    ``added_tracking`` and ``removed_tracking`` are the same among the drives on which the
    law still tracks (RMSE at most :data:`LIMIT_CYCLE_RAD`); ``limit_cycles[law]`` lists the
    drives on which it does not.
    """
    drives = sorted(
        dict.fromkeys(drive_label(str(r.get("drive", "ideal"))) for r in rows), key=drive_order
    )
    laws = [c for c in LAWS if any(r["controller"] == c for r in rows)]
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for law in laws:
        table[law] = {}
        for drive in drives:
            mine = [
                r
                for r in rows
                if r["controller"] == law and drive_label(str(r.get("drive", "ideal"))) == drive
            ]
            ok = [r for r in mine if r["status"] == "ok"]
            cell: dict[str, Any] = {"seeds": len(ok), "failed": len(mine) - len(ok)}
            for key in COLUMNS:
                values = [v for v in (METRIC[key].row_value(r) for r in ok) if v is not None]
                cell[key] = float(np.mean(values)) if values else None
            table[law][drive] = cell
    answers: dict[str, dict[str, dict[str, Any]]] = {
        k: {} for k in ("added", "removed", "added_tracking", "removed_tracking")
    }
    limit_cycles: dict[str, list[str]] = {}
    for law, cells in table.items():
        rmse = {d: cells[d]["rmse_rad_all"] for d in drives if cells[d]["rmse_rad_all"]}
        limit_cycles[law] = [d for d, r in rmse.items() if r > LIMIT_CYCLE_RAD]
        base, whole = rmse.get(BASE), rmse.get(ALL)
        span = None if not (base and whole) else whole / base
        for key, prefix, ref in (("added", ADDED, base), ("removed", REMOVED, whole)):
            if not ref:
                continue
            moves = {d[len(prefix) :]: r / ref for d, r in rmse.items() if d.startswith(prefix)}
            tracking = {k: v for k, v in moves.items() if rmse[prefix + k] <= LIMIT_CYCLE_RAD}
            for name, pool in ((key, moves), (f"{key}_tracking", tracking)):
                if pool and ref <= LIMIT_CYCLE_RAD:
                    top = max(pool, key=lambda d: abs(math.log(pool[d])))
                    answers[name][law] = {
                        "what": top,
                        "ratio": pool[top],
                        "servo_over_compliant": span,
                    }
    return {"drives": drives, "laws": table, **answers, "limit_cycles": limit_cycles}
