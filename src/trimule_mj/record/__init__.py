"""Rerun recordings (.rrd) of runs and torque checks, and the viewer launcher.

Modules, in the order the data flows through them: :mod:`~trimule_mj.record.chunks` (streams,
the sim_time timeline, chunks prepared once per process), :mod:`~trimule_mj.record.scene` (the
robot's visual geoms), :mod:`~trimule_mj.record.poses` (body poses from ``mj_kinematics``),
:mod:`~trimule_mj.record.series` and :mod:`~trimule_mj.record.run` (a run's traces, metrics and
tool tip), :mod:`~trimule_mj.record.framing` (the 3-D camera and legend corners from the data),
:mod:`~trimule_mj.record.blueprint` (the viewer layouts),
:mod:`~trimule_mj.record.files` (whole recording files), :mod:`~trimule_mj.record.compare`
(several runs in one recording) and :mod:`~trimule_mj.record.viewer`.

The names load on first use (module ``__getattr__``), so that a module of this layer that does
not draw (:mod:`~trimule_mj.record.outputs`, a run's folder) loads rerun-sdk only when a
recording is written.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trimule_mj.lazy import lazy_face, module_of

if TYPE_CHECKING:
    from trimule_mj.record.blueprint import compare_blueprint as compare_blueprint
    from trimule_mj.record.blueprint import run_blueprint as run_blueprint
    from trimule_mj.record.blueprint import send_blueprint as send_blueprint
    from trimule_mj.record.blueprint import torque_blueprint as torque_blueprint
    from trimule_mj.record.chunks import APPLICATION_ID as APPLICATION_ID
    from trimule_mj.record.chunks import APPLICATION_IDS as APPLICATION_IDS
    from trimule_mj.record.chunks import TIMELINE as TIMELINE
    from trimule_mj.record.chunks import decimation_indices as decimation_indices
    from trimule_mj.record.chunks import new_recording as new_recording
    from trimule_mj.record.files import recording_file as recording_file
    from trimule_mj.record.files import write_run_recording as write_run_recording
    from trimule_mj.record.files import write_torque_recording as write_torque_recording
    from trimule_mj.record.poses import POSE_RATE_HZ as POSE_RATE_HZ
    from trimule_mj.record.poses import body_poses as body_poses
    from trimule_mj.record.poses import log_body_poses as log_body_poses
    from trimule_mj.record.poses import log_static_pose as log_static_pose
    from trimule_mj.record.run import REQUIRED_TRACES as REQUIRED_TRACES
    from trimule_mj.record.run import RUN_SERIES as RUN_SERIES
    from trimule_mj.record.run import TRAIL_RATE_HZ as TRAIL_RATE_HZ
    from trimule_mj.record.run import Series as Series
    from trimule_mj.record.run import log_run as log_run
    from trimule_mj.record.run import metrics_markdown as metrics_markdown
    from trimule_mj.record.run import run_series as run_series
    from trimule_mj.record.scene import ROBOT_ROOT as ROBOT_ROOT
    from trimule_mj.record.scene import WORLD as WORLD
    from trimule_mj.record.scene import body_entity as body_entity
    from trimule_mj.record.scene import geom_archetype as geom_archetype
    from trimule_mj.record.scene import geom_entity as geom_entity
    from trimule_mj.record.scene import log_robot_scene as log_robot_scene
    from trimule_mj.record.scene import visual_geom_ids as visual_geom_ids
    from trimule_mj.record.viewer import check_recording_file as check_recording_file
    from trimule_mj.record.viewer import has_display as has_display
    from trimule_mj.record.viewer import view as view
    from trimule_mj.record.viewer import viewer_command as viewer_command

_LAZY = {
    "trimule_mj.record.blueprint": (
        "compare_blueprint",
        "run_blueprint",
        "send_blueprint",
        "torque_blueprint",
    ),
    "trimule_mj.record.chunks": (
        "APPLICATION_ID",
        "APPLICATION_IDS",
        "TIMELINE",
        "decimation_indices",
        "new_recording",
    ),
    "trimule_mj.record.files": (
        "recording_file",
        "write_run_recording",
        "write_torque_recording",
    ),
    "trimule_mj.record.poses": (
        "POSE_RATE_HZ",
        "body_poses",
        "log_body_poses",
        "log_static_pose",
    ),
    "trimule_mj.record.run": (
        "REQUIRED_TRACES",
        "RUN_SERIES",
        "TRAIL_RATE_HZ",
        "Series",
        "log_run",
        "metrics_markdown",
        "run_series",
    ),
    "trimule_mj.record.scene": (
        "ROBOT_ROOT",
        "WORLD",
        "body_entity",
        "geom_archetype",
        "geom_entity",
        "log_robot_scene",
        "visual_geom_ids",
    ),
    "trimule_mj.record.viewer": (
        "check_recording_file",
        "has_display",
        "view",
        "viewer_command",
    ),
}
# A public name's object, imported from its module on first use.
_MODULE_OF = module_of(_LAZY)
__getattr__, __dir__ = lazy_face("trimule_mj.record", _MODULE_OF, globals())


__all__ = sorted(_MODULE_OF)
