"""A run in a recording: its 1 kHz traces, metrics, reference path and tool-tip trail.

Entities (T = on the sim_time timeline, S = static)::

    joints/angle                T  Scalars, 1 kHz: command (5), actual (5) (rad)
    joints/error                T  Scalars, 1 kHz: error (5) (rad)
    joints/torque               T  Scalars, 1 kHz: tau (5), disturbance (3) (N m)
    joints/sliding              T  Scalars, 1 kHz: s (3), epsilon (3) (not for PID)
    loop_closure                T  Scalars (m), 1 kHz
    metrics                     S  TextDocument (markdown)
    world/reference_path        S  LineStrips3D: commanded tool-tip path (m)
    world/tool_tip/position     T  Points3D: actual tool tip (m), 100 Hz
    world/tool_tip/trail        T  LineStrips3D: the tool tip so far (m), 20 Hz

Each ``joints/*`` entity holds several series as the instances of one Scalars batch a row (one
chunk, one time column for all): quantity by quantity, each over its joints in order
(JOINT_NAMES, or MOTOR_NAMES = theta_1..3); :func:`series_layout` gives the (quantity, joint)
of each instance. Series styling (a name and a colour per series) is logged once, static, on
each scalar entity.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr

from trimule_mj.errors import InputError
from trimule_mj.names import JOINT_NAMES, MOTOR_NAMES
from trimule_mj.record.chunks import decimation_indices, fresh, logged_chunks, prepared, time_column
from trimule_mj.record.poses import POSE_RATE_HZ, body_poses
from trimule_mj.record.series import format_value, log_series_style, send_scalars

TRAIL_RATE_HZ = 20.0
"""Rate of the growing tool-tip trail (each row holds the whole trail so far)."""

_QUANTITIES: dict[str, tuple[str, str, tuple[int, int, int], tuple[str, ...]]] = {
    # quantity: (trace key, legend label with unit, colour, its joints = trace columns)
    "command": ("theta_r", "command (rad)", (150, 150, 150), JOINT_NAMES),
    "actual": ("theta", "actual (rad)", (31, 119, 180), JOINT_NAMES),
    "error": ("e", "error (rad)", (214, 39, 40), JOINT_NAMES),
    "tau": ("tau", "motor torque (N m)", (44, 160, 44), JOINT_NAMES),
    "disturbance": ("disturbance", "disturbance torque (N m)", (140, 86, 75), MOTOR_NAMES),
    "s": ("s", "sliding variable s", (148, 103, 189), MOTOR_NAMES),
    "epsilon": ("epsilon", "epsilon", (255, 127, 14), MOTOR_NAMES),
}
RUN_SCALAR_ENTITIES: dict[str, tuple[str, ...]] = {
    "joints/angle": ("command", "actual"),
    "joints/error": ("error",),
    "joints/torque": ("tau", "disturbance"),
    "joints/sliding": ("s", "epsilon"),
}
"""The run's 1 kHz scalar entities and the quantities each holds, plotted together.

Each entity's Scalars hold, per row, one instance per (quantity, joint): the quantities in
this order, each over its joints (JOINT_NAMES, or MOTOR_NAMES for disturbance, s and epsilon)
in order; see :func:`series_layout`. Plus ``loop_closure`` (m), one series.
"""


def series_layout(entity: str) -> list[tuple[str, str]]:
    """(quantity, joint) of each instance of a run's scalar entity, in instance order."""
    return [(q, j) for q in RUN_SCALAR_ENTITIES[entity] for j in _QUANTITIES[q][3]]


def metrics_markdown(metrics: Mapping[str, Any], title: str) -> str:
    """The metrics of a run as a markdown table (lists per motor: theta_1, theta_2, theta_3)."""
    lines = [f"# {title}", "", "| metric | value |", "|---|---|"]
    lines += [f"| `{k}` | {format_value(v)} |" for k, v in metrics.items()]
    return "\n".join(lines) + "\n"


REQUIRED_TRACES = (
    "t",
    "theta_r",
    "theta",
    "e",
    "tau",
    "s",
    "epsilon",
    "disturbance",
    "loop_closure",
    "qpos",
)
"""Trace keys a run recording needs (:attr:`trimule_mj.sim.closed_loop.RunResult.traces`)."""


def check_traces(traces: Mapping[str, np.ndarray], model: mujoco.MjModel) -> int:
    """The number of rows of a run's traces.

    Raises:
        InputError: a trace missing, of another length than ``t``, or qpos not of ``model``.
    """
    missing = [k for k in REQUIRED_TRACES if k not in traces]
    if missing:
        raise InputError(f"traces lack {', '.join(missing)}")
    n = len(traces["t"])
    bad = [k for k in REQUIRED_TRACES if len(traces[k]) != n]
    if bad:
        raise InputError(f"traces {', '.join(bad)} do not have {n} rows like t")
    if np.shape(traces["qpos"])[1:] != (model.nq,):
        raise InputError(f"qpos is {np.shape(traces['qpos'])}, the model has nq = {model.nq}")
    return n


def _growing_strips(points: np.ndarray) -> list[rr.ComponentColumn]:
    """LineStrips3D column whose row k is one strip through points[0..k] (built in arrow)."""
    n = len(points)
    rows = np.arange(n)
    # Row k repeats points[0..k]: the index array 0, 0 1, 0 1 2, ...
    take = np.arange(n * (n + 1) // 2) - np.repeat(np.cumsum(rows), rows + 1)
    flat = np.asarray(points, dtype=np.float32)[take].ravel()
    offsets = np.concatenate([[0], np.cumsum(rows + 1)]).astype(np.int32)
    strips = pa.ListArray.from_arrays(
        pa.array(offsets, pa.int32()),
        pa.FixedSizeListArray.from_arrays(pa.array(flat, pa.float32()), 3),
    )
    return [rr.ComponentColumn(rr.LineStrips3D.descriptor_strips(), _ArrowBatch(strips))]


class _ArrowBatch:
    """A prebuilt arrow array of one component (what rr.ComponentColumn partitions)."""

    def __init__(self, array: pa.Array) -> None:
        self._array = array

    def as_arrow_array(self) -> pa.Array:
        return self._array


def _run_series_specs() -> list[tuple[str, list[str], list[tuple[int, int, int]]]]:
    """(entity, legend names, colours) of every scalar entity a run may have."""
    out = []
    for entity in RUN_SCALAR_ENTITIES:
        names, colours = [], []
        for quantity, joint in series_layout(entity):
            _, label, colour, _ = _QUANTITIES[quantity]
            names.append(f"{joint} {label}")
            colours.append(colour)
        out.append((entity, names, colours))
    out.append(("loop_closure", ["loop closure (m)"], [(127, 127, 127)]))
    return out


def _run_series(traces: Mapping[str, np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """(entity, values (N, k), or (N,) for the loop closure) of every scalar entity of a run.

    An entity whose values are all NaN (s and epsilon of the PID: no such signal) is left out.
    """
    out = []
    for entity, quantities in RUN_SCALAR_ENTITIES.items():
        columns = []
        for quantity in quantities:
            key, _, _, joints = _QUANTITIES[quantity]
            columns.append(np.asarray(traces[key], dtype=np.float64)[:, : len(joints)])
        values = np.concatenate(columns, axis=1) if len(columns) > 1 else columns[0]
        if not np.all(np.isnan(values)):
            out.append((entity, values))
    out.append(("loop_closure", np.asarray(traces["loop_closure"], dtype=np.float64)))
    return out


def _log_run_styles(rec: rr.RecordingStream) -> None:
    """The static styling of every entity a run may have (see :func:`_send_run_styles`)."""
    for entity, names, colours in _run_series_specs():
        log_series_style(rec, entity, names, colours)
    rec.log(
        "world/tool_tip/position",
        rr.Points3D.from_fields(radii=0.004, colors=[(255, 0, 255)]),
        static=True,
    )
    rec.log(
        "world/tool_tip/trail",
        rr.LineStrips3D.from_fields(radii=0.0008, colors=[(255, 0, 255)]),
        static=True,
    )


def _send_run_styles(rec: rr.RecordingStream, entities: Sequence[str]) -> None:
    """Send the static styling of ``entities`` (chunks of :func:`_log_run_styles`, made once)."""

    def make() -> dict[str, list[rr.chunk.Chunk]]:
        by_entity: dict[str, list[rr.chunk.Chunk]] = {}
        for chunk in logged_chunks(_log_run_styles):
            by_entity.setdefault(chunk.entity_path.lstrip("/"), []).append(chunk)
        return by_entity

    styles = prepared(("run styles",), make)
    rec.send_chunks(fresh(c for e in entities for c in styles[e]))


def log_traces(rec: rr.RecordingStream, traces: Mapping[str, np.ndarray]) -> None:
    """Every scalar trace of a run at full rate, one send_columns call per entity, styled."""
    times = time_column(traces["t"])
    series = _run_series(traces)
    for entity, values in series:
        send_scalars(rec, entity, times, values)
    _send_run_styles(rec, [entity for entity, _ in series])


def log_metrics(rec: rr.RecordingStream, metrics: Mapping[str, Any], name: str) -> None:
    """The run's metrics as a static markdown TextDocument, titled by the run's ``name``."""
    title = f"Run {name}" if name else "Run metrics"
    rec.log(
        "metrics",
        rr.TextDocument(metrics_markdown(metrics, title), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def log_reference(rec: rr.RecordingStream, reference_tip: np.ndarray | None) -> None:
    """The commanded tool-tip path (M, 3) (m) as a static line strip (none if None or M < 2)."""
    if reference_tip is not None and len(reference_tip) > 1:
        rec.log(
            "world/reference_path",
            rr.LineStrips3D(
                [np.asarray(reference_tip, dtype=np.float32)],
                radii=0.0008,
                colors=[(46, 204, 113)],
                labels="reference",
            ),
            static=True,
        )


def tool_tip_site(model: mujoco.MjModel) -> list[int]:
    """The id of the model's ``tool_tip`` site, as a list (empty if it has none)."""
    names = {model.site(i).name for i in range(model.nsite)}
    return [model.site("tool_tip").id] if "tool_tip" in names else []


def log_tool_tip(
    rec: rr.RecordingStream, t: np.ndarray, tip: np.ndarray, trail_rate_hz: float
) -> None:
    """The tool tip (K, 3) at times t (K,): a point at each time and a growing trail."""
    if not len(t):
        return
    rec.send_columns(
        "world/tool_tip/position",
        indexes=[time_column(t)],
        columns=[
            rr.ComponentColumn(
                rr.Points3D.descriptor_positions(), rr.components.Position3DBatch(tip)
            )
        ],
    )
    sub = decimation_indices(t, trail_rate_hz)  # row k holds the whole trail up to its time
    rec.send_columns(
        "world/tool_tip/trail", indexes=[time_column(t[sub])], columns=_growing_strips(tip[sub])
    )
    _send_run_styles(rec, ["world/tool_tip/position", "world/tool_tip/trail"])


def log_run(
    rec: rr.RecordingStream,
    result_traces: Mapping[str, np.ndarray],
    metrics: Mapping[str, Any],
    model: mujoco.MjModel,
    reference_tip: np.ndarray | None = None,
    *,
    name: str = "",
    rate_hz: float = POSE_RATE_HZ,
    trail_rate_hz: float = TRAIL_RATE_HZ,
) -> None:
    """Log a run's traces, tool-tip path and metrics (not the scene or the body poses).

    Every scalar trace at its full (1 kHz) resolution, one send_columns call per entity, its
    styling static; the actual tool tip (the model's ``tool_tip`` site, mj_kinematics) at
    ``rate_hz`` as a point and at ``trail_rate_hz`` as a growing trail; the reference path as
    a static line strip; the metrics as a markdown TextDocument.

    Args:
        result_traces: :attr:`trimule_mj.sim.closed_loop.RunResult.traces` (1 kHz rows).
        metrics: the run's metrics.
        model: the plant of the run.
        reference_tip: (M, 3) commanded tool-tip path (m), e.g. ``trajectory.tool_tip(t)``
            at some of the run's times; None logs no reference path.
        name: the run's name (title of the metrics).
        rate_hz, trail_rate_hz: rates (Hz) of the tool-tip point and of the trail.

    Raises:
        InputError: traces missing, of mismatched lengths or not of this model.
    """
    check_traces(result_traces, model)
    log_traces(rec, result_traces)
    log_metrics(rec, metrics, name)
    log_reference(rec, reference_tip)
    sites = tool_tip_site(model)
    if sites:
        t = np.asarray(result_traces["t"], dtype=float)
        idx = decimation_indices(t, rate_hz)
        _, _, tip = body_poses(model, np.asarray(result_traces["qpos"])[idx], sites)
        log_tool_tip(rec, t[idx], tip[:, 0], trail_rate_hz)
