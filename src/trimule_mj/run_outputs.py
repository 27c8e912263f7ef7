"""What a closed-loop run leaves on disk: metrics.json and traces.npz (and run.rrd later)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trimule_mj.outputs import staged_output, write_json
from trimule_mj.simulation import RunResult

TRACE_KEYS = (
    "t", "theta_r", "theta_r_dot", "theta_r_ddot", "theta", "theta_dot", "e", "e_dot", "s",
    "epsilon", "tau", "disturbance", "tool_force", "loop_closure", "qpos",
)  # fmt: skip
"""Arrays of traces.npz, one row per control tick (SI units; see docs/metrics.md)."""


def write_run_outputs(result: RunResult, out_dir: Path) -> list[Path]:
    """Write metrics.json and traces.npz of a run into ``out_dir`` (all or nothing)."""
    with staged_output(out_dir) as tmp:
        write_json(tmp / "metrics.json", result.metrics)
        np.savez(tmp / "traces.npz", **{k: result.traces[k] for k in TRACE_KEYS})
    return [out_dir / "metrics.json", out_dir / "traces.npz"]
