"""The metrics of a closed-loop run (metrics.json), computed from its traces."""

from __future__ import annotations

from typing import Any

import numpy as np

CONTROL_DT = 0.001
"""Control period (s): 1 kHz."""
CHATTER_SKIP = 0.5
"""The chattering index ignores the first CHATTER_SKIP seconds (s) of the run."""


def chattering_index(tau: np.ndarray, t: np.ndarray, skip: float = CHATTER_SKIP) -> np.ndarray:
    """Total variation of each motor torque per second after ``skip`` seconds (N m/s).

    .. math:: \\chi_i = \\frac{1}{t_{end} - t_0}\\sum_k |\\tau_{i,k+1} - \\tau_{i,k}|
    """
    keep = t >= skip
    if keep.sum() < 2:
        return np.zeros(tau.shape[1])
    span = t[keep][-1] - t[keep][0]
    return np.sum(np.abs(np.diff(tau[keep], axis=0)), axis=0) / span


def compute_metrics(traces: dict[str, np.ndarray], spec: Any, wall: float) -> dict[str, Any]:
    """The metrics of metrics.json from a run's traces (rad, N m/s, m, s).

    Args:
        traces: the run's traces (t, e, tau, loop_closure at least).
        spec: the run's :class:`~trimule_mj.sim.closed_loop.RunSpec` (names, seed, variant).
        wall: the run's wall time (s).
    """
    e = traces["e"]
    t = traces["t"]
    sim_time = float(len(t) * CONTROL_DT)
    return {
        "controller": spec.controller,
        "disturbance": spec.disturbance,
        "seed": spec.seed,
        "variant": spec.variant,
        "plant": spec.plant,
        "rmse_rad": np.sqrt(np.mean(e[:, :3] ** 2, axis=0)).tolist(),
        "rmse_rad_all": float(np.sqrt(np.mean(e[:, :3] ** 2))),
        "max_abs_err_rad": np.max(np.abs(e[:, :3]), axis=0).tolist(),
        "wrist_rmse_rad": np.sqrt(np.mean(e[:, 3:] ** 2, axis=0)).tolist(),
        "chattering": chattering_index(traces["tau"][:, :3], t).tolist(),
        "loop_closure_max_m": float(np.max(traces["loop_closure"])),
        "sim_time_s": sim_time,
        "wall_time_s": float(wall),
        "realtime_factor": float(sim_time / wall),
    }
