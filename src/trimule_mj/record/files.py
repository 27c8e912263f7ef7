"""Recording files: a run's .rrd and the torque check's .rrd, each complete or absent.

Entity tree of a run recording (application id ``trimule-mj-run``, recording name = run
name); T = on the sim_time timeline (simulated seconds since the start of the run), S = static::

    world                                 S  ViewCoordinates (up = -gravity); the world body
    world/<geom>                          S  the world body's geoms (floor, fixed base)
    world/robot/<body>                    T  Transform3D: body pose in the world, 100 Hz
    world/robot/<body>/<geom or body_k>   S  Transform3D (geom in its body) + its shape
    world/reference_path                  S  LineStrips3D: commanded tool-tip path
    world/tool_tip/position               T  Points3D: actual tool tip, 100 Hz
    world/tool_tip/trail                  T  LineStrips3D: the tool tip so far, 20 Hz
    joints/<joint>/<series>, loop_closure, metrics   (see :mod:`trimule_mj.record.run`)

A torque recording (application id ``trimule-mj-torques``) holds
``torques/<plant>/<motor>/plant``, ``torques/<plant>/<motor>/<variant>`` and
``torques/<plant>/<motor>/residual/<variant>`` (analytic - plant) (N m, on sim_time = path
time) and ``torques/summary``; with a model, also the robot at its home keyframe. Each
carries its blueprint (:mod:`trimule_mj.record.blueprint`).

Every call into rerun-sdk made by the package lives in :mod:`trimule_mj.record`; the SDK's
Python API changes between minor releases, and the project pins ``rerun-sdk>=0.41,<0.42``.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from trimule_mj.names import MOTOR_NAMES
from trimule_mj.record.blueprint import (
    Corners,
    blueprint_stream,
    run_plots,
    send_blueprint,
    torque_plots,
)
from trimule_mj.record.chunks import decimation_indices, new_recording, strict, time_column
from trimule_mj.record.framing import (
    Frame,
    fixed_geom_points,
    frame_points,
    legend_corner,
    up_vector,
)
from trimule_mj.record.poses import POSE_RATE_HZ, body_poses, log_static_pose, send_body_poses
from trimule_mj.record.run import (
    TRAIL_RATE_HZ,
    check_traces,
    log_metrics,
    log_program,
    log_reference,
    log_tool_tip,
    log_traces,
    tool_tip_site,
)
from trimule_mj.record.scene import log_robot_scene
from trimule_mj.record.series import send_series

if TYPE_CHECKING:
    from trimule_mj.sim.torque_check import TorqueCheck

_VARIANT_COLOURS = [(229, 57, 53), (30, 136, 229), (255, 152, 0), (142, 36, 170)]
PLANT_COLOUR = (150, 150, 150)
"""The plant's torque: mid grey (readable on the light and the dark theme), drawn wide."""
PLANT_WIDTH = 4.5


def corners_for(
    plots: Sequence[tuple[str, Sequence[str]]], values: Mapping[str, np.ndarray]
) -> Corners:
    """Legend corners of the plots that draw more than one of the series in ``values``."""
    out = []
    for name, entities in plots:
        drawn = [values[e] for e in entities if e in values]
        if len(drawn) > 1:
            out.append((name, legend_corner(drawn)))
    return tuple(out)


def scene_frame(model: mujoco.MjModel, *point_sets: np.ndarray) -> Frame:
    """The camera framing the fixed geoms and every point of ``point_sets`` (each (..., 3), m)."""
    pts = [fixed_geom_points(model)] + [
        np.asarray(p, dtype=float).reshape(-1, 3) for p in point_sets
    ]
    return frame_points(np.concatenate(pts), up_vector(model))


@contextmanager
def recording_file(
    path: str | os.PathLike[str], name: str, bp: rrb.Blueprint | None = None, kind: str = "run"
) -> Iterator[rr.RecordingStream]:
    """A recording streamed to ``path``; the file appears, complete, only on success.

    Inside, the SDK runs in strict mode: a logging error raises (and no file is left) instead
    of becoming a warning and a silently incomplete recording.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.partial.rrd")
    rec = new_recording(kind)
    rec.save(tmp)
    ok = False
    try:
        with strict():
            rec.send_recording_name(name)
            if bp is not None:
                rec.send_blueprint(bp, make_active=True, make_default=True)
            yield rec
        rec.flush()
        ok = True
    finally:
        rec.disconnect()  # closes the file sink (writes the footer)
        if ok:
            os.replace(tmp, path)
        else:
            tmp.unlink(missing_ok=True)


def write_run_recording(
    path: str | os.PathLike[str],
    traces: Mapping[str, np.ndarray],
    metrics: Mapping[str, Any],
    model: mujoco.MjModel,
    name: str,
    *,
    reference_tip: np.ndarray | None = None,
    rate_hz: float = POSE_RATE_HZ,
    program_events: Sequence[tuple[float, str]] | None = None,
) -> Path:
    """Write a run's .rrd: the robot, its body poses, traces, tool-tip path, metrics, blueprint.

    Args:
        path: the .rrd file to write (its directory is created).
        traces, metrics: of a :class:`trimule_mj.sim.closed_loop.RunResult`.
        model: the plant the run simulated (its visual geoms are the scene).
        name: the run's name (the recording name).
        reference_tip: the commanded tool-tip path (M, 3) (m), e.g.
            ``trajectory.tool_tip(traces["t"][::40])``; None logs no reference path.
        rate_hz: rate (Hz) of the body poses and the tool-tip point.
        program_events: a part program's (time (s), text) of each block start and M code;
            given (and ``traces["contour"]``), the run's program entities
            (:func:`~trimule_mj.record.run.log_program`) and the blueprint's "program" tab.

    Raises:
        InputError: traces missing, of mismatched lengths or not of this model.
    """
    check_traces(traces, model)
    t = np.asarray(traces["t"], dtype=float)
    with recording_file(path, name) as rec:
        bp_stream = blueprint_stream("run")  # its threads start while the rest is logged
        # The big 1 kHz chunks first: the SDK encodes them in its own threads meanwhile.
        series = log_traces(rec, traces)
        idx = decimation_indices(t, rate_hz)
        sites = tool_tip_site(model)
        xpos, xquat, tip = body_poses(model, np.asarray(traces["qpos"])[idx], sites)
        send_body_poses(rec, model, t[idx], xpos, xquat)
        if sites:
            log_tool_tip(rec, t[idx], tip[:, 0], TRAIL_RATE_HZ)
        program = program_events is not None and "contour" in traces
        if program:
            contour = np.asarray(traces["contour"], dtype=float)
            top = log_program(
                rec,
                t,
                contour,
                tip[:, 0] if sites else np.zeros((0, 3)),
                contour[idx],
                program_events or (),
            )
            metrics = {**metrics, "contour_colour_scale_um": top}
        log_robot_scene(rec, model)
        log_reference(rec, reference_tip)
        log_metrics(rec, metrics, name)
        values = {s.entity: v for s, v in series}
        sliding = "joints/theta_1/s" in values
        plots = [p for group in run_plots(sliding).values() for p in group]
        tips = tip if sites else np.zeros((0, 3))
        ref = np.zeros((0, 3)) if reference_tip is None else reference_tip
        frame = scene_frame(model, xpos[:, 1:], tips, ref)
        corners = corners_for(plots, values)
        send_blueprint(rec, "run", frame, corners, sliding, program, stream=bp_stream)
    return Path(path)


def write_torque_recording(
    path: str | os.PathLike[str],
    check: TorqueCheck,
    model: mujoco.MjModel | None = None,
    *,
    name: str = "torque-check",
) -> Path:
    """Write the Fig. 6 torque check as .rrd: plant against analytic torque per motor.

    Entities ``torques/<plant>/<motor>/plant`` and ``.../<variant>`` (N m) on sim_time (the
    path time of the samples), ``torques/summary`` (markdown of :meth:`TorqueCheck.summary`);
    with ``model``, the robot standing at its first keyframe (or qpos0).
    """
    plants = list(check.plant)
    variants = list(dict.fromkeys(v for _, v in check.analytic))
    values: dict[str, np.ndarray] = {}
    with recording_file(path, name, kind="torques") as rec:
        bp_stream = blueprint_stream("torques")  # its threads start while the rest is logged
        times = time_column(np.asarray(check.t, dtype=float))
        for plant, tau_plant in check.plant.items():
            for i, motor in enumerate(MOTOR_NAMES):
                base = f"torques/{plant}/{motor}"
                # The analytic torques are drawn thin and coloured over the plant's wide grey.
                values[f"{base}/plant"] = tau_plant[:, i]
                send_series(
                    rec,
                    f"{base}/plant",
                    times,
                    tau_plant[:, i],
                    f"{motor} plant (MuJoCo)",
                    PLANT_COLOUR,
                    PLANT_WIDTH,
                )
                for k, variant in enumerate(variants):
                    if (plant, variant) not in check.analytic:
                        continue
                    tau = check.analytic[(plant, variant)][:, i]
                    colour = _VARIANT_COLOURS[k % len(_VARIANT_COLOURS)]
                    values[f"{base}/{variant}"] = tau
                    values[f"{base}/residual/{variant}"] = tau - tau_plant[:, i]
                    send_series(
                        rec,
                        f"{base}/{variant}",
                        times,
                        tau,
                        f"{motor} analytic ({variant})",
                        colour,
                    )
                    send_series(
                        rec,
                        f"{base}/residual/{variant}",
                        times,
                        tau - tau_plant[:, i],
                        f"{motor} {variant} - plant",
                        colour,
                    )
        rec.log(
            "torques/summary",
            rr.TextDocument(_summary_markdown(check.summary()), media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
        frame = None
        if model is not None:
            log_robot_scene(rec, model)
            qpos = model.key_qpos[0] if model.nkey else model.qpos0
            log_static_pose(rec, model, qpos)
            xpos, _, _ = body_poses(model, np.asarray(qpos, dtype=float).reshape(1, -1))
            frame = scene_frame(model, xpos[0, 1:])
        plots = [
            p for by_motor in torque_plots(plants, variants) for pair in by_motor for p in pair
        ]
        corners = corners_for(plots, values)
        send_blueprint(
            rec, "torques", tuple(plants), tuple(variants), frame, corners, stream=bp_stream
        )
    return Path(path)


def _summary_markdown(summary: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """The summary as a narrow table: a row per plant, variant and motor, four numbers each."""
    lines = [
        "# Torque check",
        "",
        "Analytic model against the plant (MuJoCo), per motor.",
        "",
        "| plant | model | motor | rms diff (N m) | max diff (N m) | peak (N m) | rel rms |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for plant, by_variant in summary.items():
        for variant, m in by_variant.items():
            for i, motor in enumerate(MOTOR_NAMES):
                cells = [
                    m[k][i] for k in ("rms_diff_Nm", "max_abs_diff_Nm", "peak_torque_Nm", "rel_rms")
                ]
                lines.append(
                    f"| {plant} | {variant} | {motor} | "
                    + " | ".join(f"{float(c):.3g}" for c in cells)
                    + " |"
                )
    return "\n".join(lines) + "\n"
