"""Which non-ideality of a real axis moves the numbers: the drive ablation.

Reads the table of the bundled ``drives`` study (``studies/drives.toml``: every law under dis1
on the ideal drive, the compliant plant alone, the compliant plant plus one of the servo
drive's other non-idealities at a time, and the servo drive whole, all with the servo gain
set) and gives, per law and drive, the seed means of the tracking, tool-tip and vibration
metrics, and per law the non-ideality whose addition to the compliant plant moves its RMSE
the most.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.names import LAWS

DRIVE_STUDY_DIR = Path("out") / "studies" / "drives"
"""Where ``trimule study drives`` writes by default (relative to the working directory)."""
BASE = "compliant"
"""The ablation's starting point: the compliant plant alone (``drives/ablation/``)."""
ALL = "servo"
"""The servo drive whole."""
COLUMNS = (
    ("rmse_rad_all", "RMSE (rad)", 1.0),
    ("tip_rmse_um", "tip RMSE (µm)", 1.0),
    ("contour_rmse_um", "contour RMSE (µm)", 1.0),
    ("chattering", "chattering (N m/s)", 1.0),
    ("screw_ripple_N", "screw ripple (N)", 1.0),
    ("tip_vibration_um", "tip vibration (µm)", 1.0),
)
"""The ablation table's metrics (key, heading, factor); list metrics are averaged over the
three motors or screws."""


def drive_name(value: str) -> str:
    """A table's ``drive`` cell as the report names it: "ideal", "servo", or a file's stem."""
    return value if value in ("ideal", "servo") else Path(value).stem


def read_drive_study(folder: str | os.PathLike[str]) -> list[dict[str, Any]] | None:
    """The rows of a finished drives study in ``folder``; None if there is none (no table, or
    a table without the ablation's drives)."""
    table = Path(folder) / "results.parquet"
    if not table.is_file():
        return None
    from trimule_mj.experiments.study import read_table

    rows = read_table(table)
    names = {drive_name(str(r.get("drive", "ideal"))) for r in rows}
    if not rows or BASE not in names or ALL not in names:
        return None
    return rows


def _value(row: Mapping[str, Any], key: str) -> float | None:
    """A row's metric, the mean of its .1 .2 .3 columns for a list metric; None if absent."""
    if key in row and row[key] is not None:
        v = float(row[key])
        return None if math.isnan(v) else v
    parts = [row.get(f"{key}.{i}") for i in (1, 2, 3)]
    if all(p is not None and not math.isnan(float(p)) for p in parts):
        return float(np.mean([float(p) for p in parts]))  # type: ignore[arg-type]
    return None


def ablation_table(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """{"drives": [...], "laws": {law: {drive: {metric: seed mean, "seeds": n, "failed": n}}},
    "largest": {law: {...}}} from the study's rows.

    ``largest[law]`` names the single non-ideality (a drive other than ideal, compliant and
    servo) whose seed-mean RMSE differs most from the compliant plant's, in log ratio:
    ``drive``, ``ratio`` (its RMSE over the compliant plant's), and ``servo_ratio`` (the whole
    servo drive's RMSE over the compliant plant's).
    """
    drives = list(dict.fromkeys(drive_name(str(r.get("drive", "ideal"))) for r in rows))
    laws = [c for c in LAWS if any(r["controller"] == c for r in rows)]
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for law in laws:
        table[law] = {}
        for drive in drives:
            mine = [
                r
                for r in rows
                if r["controller"] == law and drive_name(str(r.get("drive", "ideal"))) == drive
            ]
            ok = [r for r in mine if r["status"] == "ok"]
            cell: dict[str, Any] = {"seeds": len(ok), "failed": len(mine) - len(ok)}
            for key, _, _ in COLUMNS:
                values = [v for v in (_value(r, key) for r in ok) if v is not None]
                cell[key] = float(np.mean(values)) if values else None
            table[law][drive] = cell
    largest: dict[str, dict[str, Any]] = {}
    singles = [d for d in drives if d not in ("ideal", BASE, ALL)]
    for law, cells in table.items():
        base = cells.get(BASE, {}).get("rmse_rad_all")
        if not base:
            continue
        moves = {d: cells[d]["rmse_rad_all"] / base for d in singles if cells[d]["rmse_rad_all"]}
        if not moves:
            continue
        top = max(moves, key=lambda d: abs(math.log(moves[d])))
        whole = cells.get(ALL, {}).get("rmse_rad_all")
        largest[law] = {
            "drive": top,
            "ratio": moves[top],
            "servo_ratio": None if not whole else whole / base,
        }
    return {"drives": drives, "laws": table, "largest": largest}
