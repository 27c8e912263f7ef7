"""Rerun recordings (.rrd) of runs and torque checks, and the viewer launcher.

Modules, in the order the data flows through them: :mod:`~trimule_mj.record.chunks` (streams,
the sim_time timeline, chunks prepared once per process), :mod:`~trimule_mj.record.scene` (the
robot's visual geoms), :mod:`~trimule_mj.record.poses` (body poses from ``mj_kinematics``),
:mod:`~trimule_mj.record.series` and :mod:`~trimule_mj.record.run` (a run's traces, metrics and
tool tip), :mod:`~trimule_mj.record.framing` (the 3-D camera and legend corners from the data),
:mod:`~trimule_mj.record.blueprint` (the viewer layouts),
:mod:`~trimule_mj.record.files` (whole recording files), :mod:`~trimule_mj.record.compare`
(several runs in one recording) and :mod:`~trimule_mj.record.viewer`.
"""

from __future__ import annotations

from trimule_mj.record.blueprint import (
    compare_blueprint,
    run_blueprint,
    send_blueprint,
    torque_blueprint,
)
from trimule_mj.record.chunks import (
    APPLICATION_ID,
    APPLICATION_IDS,
    TIMELINE,
    decimation_indices,
    new_recording,
)
from trimule_mj.record.files import recording_file, write_run_recording, write_torque_recording
from trimule_mj.record.poses import POSE_RATE_HZ, body_poses, log_body_poses, log_static_pose
from trimule_mj.record.run import (
    REQUIRED_TRACES,
    RUN_SERIES,
    TRAIL_RATE_HZ,
    Series,
    log_run,
    metrics_markdown,
    run_series,
)
from trimule_mj.record.scene import (
    ROBOT_ROOT,
    WORLD,
    body_entity,
    geom_archetype,
    geom_entity,
    log_robot_scene,
    visual_geom_ids,
)
from trimule_mj.record.viewer import check_recording_file, has_display, view, viewer_command

__all__ = [
    "APPLICATION_ID",
    "APPLICATION_IDS",
    "POSE_RATE_HZ",
    "REQUIRED_TRACES",
    "ROBOT_ROOT",
    "RUN_SERIES",
    "TIMELINE",
    "TRAIL_RATE_HZ",
    "WORLD",
    "Series",
    "compare_blueprint",
    "body_entity",
    "body_poses",
    "check_recording_file",
    "decimation_indices",
    "geom_archetype",
    "geom_entity",
    "has_display",
    "log_body_poses",
    "log_robot_scene",
    "log_run",
    "log_static_pose",
    "metrics_markdown",
    "new_recording",
    "recording_file",
    "run_blueprint",
    "run_series",
    "send_blueprint",
    "torque_blueprint",
    "view",
    "viewer_command",
    "visual_geom_ids",
    "write_run_recording",
    "write_torque_recording",
]
