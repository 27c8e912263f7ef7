"""Which of a closed-loop run's traces its traces.npz holds.

The folder a run leaves (metrics.json, traces.npz, run.rrd) is written a layer up, by
:func:`trimule_mj.record.outputs.write_run_outputs`: the recording is Rerun's, and sim does not
import the layer that draws it.
"""

from __future__ import annotations

TRACE_KEYS = (
    "t",
    "theta_r",
    "theta_r_dot",
    "theta_r_ddot",
    "theta",
    "theta_dot",
    "e",
    "e_dot",
    "s",
    "epsilon",
    "tau",
    "disturbance",
    "tool_force",
    "loop_closure",
    "qpos",
    "tip",
    "tip_r",
    "contour",
    "settling",
    "theta_rotor",
    "theta_load",
    "screw_force",
    "reducer_torque",
)
"""Arrays of traces.npz, one row per control tick (SI units; see docs/metrics.md); ``settling``
(bool, the hold's rows) only for a run with a settled start, and the servo drive's plant-side
arrays (``theta_rotor`` ... ``reducer_torque``) only for a servo run."""
