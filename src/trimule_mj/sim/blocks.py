"""A part program's per-block table of a run (``metrics["blocks"]``, blocks.csv)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from trimule_mj.path.program import Reference


BLOCK_COLUMNS = (
    ("line", ""),
    ("n", ""),
    ("code", ""),
    ("feed", "feed_unit"),
    ("peak_feed", "feed_unit"),
    ("feed_unit", ""),
    ("t_start_s", "s"),
    ("t_end_s", "s"),
    ("ticks", ""),
    ("contour_rmse_um", "µm"),
    ("contour_max_um", "µm"),
    ("tip_rmse_um", "µm"),
    ("axis_max_urad", "µrad"),
)
"""The columns of a part program's per-block table (``metrics["blocks"]``, blocks.csv)."""


def block_metrics(
    trajectory: Reference, t: np.ndarray, errors: dict[str, np.ndarray]
) -> list[dict[str, Any]] | None:
    """Per block of a part program, its tool-tip errors over the ticks whose reference lies in
    it (t in [block start, next block start); the hold before t = 0 belongs to none), or None
    for a reference without blocks. Units in the keys (:data:`BLOCK_COLUMNS`); a block shorter
    than a tick has ``ticks`` 0 and no error entries."""
    from trimule_mj.path.program import ProgramTrajectory
    from trimule_mj.sim.tooltip import tool_tip_metrics

    if not isinstance(trajectory, ProgramTrajectory):
        return None
    starts = trajectory.key_times
    which = np.searchsorted(starts, t, side="right") - 1
    rows: list[dict[str, Any]] = []
    plan = trajectory.block_rows()
    for k, block in enumerate(trajectory.blocks):
        window = np.flatnonzero(which == k)
        row: dict[str, Any] = {
            "line": block.line,
            "n": block.n,
            "code": block.code,
            "feed": plan[k]["feed_per_min"],
            "peak_feed": plan[k]["peak_per_min"],
            "feed_unit": plan[k]["unit"],
            "t_start_s": float(starts[k]),
            "t_end_s": float(starts[k + 1]),
            "ticks": int(len(window)),
        }
        if len(window):
            over = tool_tip_metrics(errors, window)
            row["contour_rmse_um"] = over["contour_rmse_um"]
            row["contour_max_um"] = over["contour_max_um"]
            row["tip_rmse_um"] = over["tip_rmse_um"]
            row["axis_max_urad"] = float(1e6 * np.max(errors["tilt"][window]))
        rows.append(row)
    return rows


def worst_blocks(blocks: list[dict[str, Any]], n: int = 5) -> list[dict[str, Any]]:
    """The ``n`` cutting blocks (G1-G3; a G0 cuts no metal) with the largest contour RMSE,
    worst first, among those the run reached (every reached block if none cuts)."""
    ticked = [b for b in blocks if b["ticks"] > 0]
    cutting = [b for b in ticked if b["code"] != "G0"] or ticked
    return sorted(cutting, key=lambda b: -b["contour_rmse_um"])[:n]
