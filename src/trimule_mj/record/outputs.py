"""What a closed-loop run leaves on disk: metrics.json, traces.npz and run.rrd, all or nothing.

A layer above sim, so that a run's folder and its Rerun recording are written by one call
without sim importing the layer that draws: ``trimule run`` and reproduce's jobs call it.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from trimule_mj.outputs import save_npz, staged_output, write_json
from trimule_mj.sim.closed_loop import RunResult
from trimule_mj.sim.outputs import TRACE_KEYS


def write_run_outputs(
    result: RunResult,
    out_dir: Path,
    model: mujoco.MjModel | None = None,
    reference_tip: np.ndarray | None = None,
    trajectory: Any = None,
) -> list[Path]:
    """Write metrics.json, traces.npz and (given the plant ``model``) run.rrd, all or nothing.

    With a recording, metrics.json also holds its cost, ``recording_wall_s`` (s).

    Args:
        result: the finished run.
        out_dir: its directory.
        model: the plant model for the Rerun recording; None writes no recording.
        reference_tip: (M, 3) reference tool-tip points (m) to draw; None draws none.
        trajectory: the run's reference; a part program adds ``contour.png``, its tip path
            coloured by the contour error, and the recording's program timeline.
    """
    names = ["metrics.json", "traces.npz"]
    metrics = dict(result.metrics)
    with staged_output(out_dir) as tmp:
        if model is not None:
            from trimule_mj.record.files import write_run_recording  # loads rerun-sdk

            t0 = time.perf_counter()
            write_run_recording(
                tmp / "run.rrd",
                result.traces,
                result.metrics,
                model,
                result.spec.label(),
                reference_tip=reference_tip,
                program_events=(trajectory.timeline() if hasattr(trajectory, "timeline") else None),
            )
            # Apart from the run's wall_time_s, which ends with the metrics.
            metrics["recording_wall_s"] = time.perf_counter() - t0
            names.append("run.rrd")
        if "blocks" in metrics and "contour" in result.traces:
            from trimule_mj.path.outputs import program_figure

            program_figure(
                trajectory,
                tmp / "contour.png",
                result.traces["tip"],
                result.traces["contour"],
                f"{result.spec.label()}: contour error along the program",
            )
            names.append("contour.png")
        write_json(tmp / "metrics.json", metrics)
        save_npz(
            tmp / "traces.npz", {k: result.traces[k] for k in TRACE_KEYS if k in result.traces}
        )
    return [out_dir / n for n in names]
