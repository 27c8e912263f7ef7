"""A run in a recording: its 1 kHz traces, metrics, reference path and tool-tip trail.

Entities (T = on the sim_time timeline, S = static); ``<j>`` is a joint of JOINT_NAMES,
``<m>`` a motor of MOTOR_NAMES (theta_1..3)::

    joints/<j>/command, joints/<j>/actual   T  Scalar, 1 kHz: joint angle (rad)
    joints/<j>/error                        T  Scalar, 1 kHz: tracking error (mrad)
    joints/<j>/torque                       T  Scalar, 1 kHz: drive torque (N m)
    joints/<m>/disturbance                  T  Scalar, 1 kHz: disturbance torque (N m)
    joints/<m>/s, joints/<m>/epsilon        T  Scalar, 1 kHz: sliding variables (not for PID)
    loop_closure                            T  Scalar, 1 kHz: loop-closure residual (nm)
    metrics                                 S  TextDocument (markdown table)
    world/reference_path                    S  LineStrips3D: commanded tool-tip path (m)
    world/tool_tip/position                 T  Points3D: actual tool tip (m), 100 Hz
    world/tool_tip/trail                    T  LineStrips3D: the tool tip so far (m), 20 Hz

A part program's run (its traces hold ``contour``) adds::

    world/tool_tip/contour                  S  LineStrips3D: the tool tip's path (m), 100 Hz,
                                               each piece coloured by its contour error
    tool_tip/contour_error                  T  Scalar, 1 kHz: contour error (µm)
    program                                 T  TextLog: each block's line at its start time,
                                               and the M codes

One entity per series, so that a plot lists exactly the series it draws; each carries its
static SeriesLines (its name, colour and width). The error is in mrad and the loop closure in
nm so that the plots' tick labels read (a span of a few 1e-3 rad or 1e-8 m rounds to "0").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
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
MRAD_PER_RAD = 1e3
NM_PER_M = 1e9
MOTOR_COLOURS = ((77, 166, 255), (255, 99, 71), (80, 200, 120))
"""Colour of theta_1, theta_2, theta_3 where one plot holds the three motors."""
REFERENCE_COLOUR = (46, 204, 113)
TRAIL_COLOUR = (255, 0, 255)


@dataclass(frozen=True)
class Series:
    """One scalar series of a run: an entity, the trace column it holds and its styling.

    Attributes:
        entity: its entity path.
        trace: the trace key (:attr:`trimule_mj.sim.closed_loop.RunResult.traces`).
        column: the trace's column (None: a one-column trace).
        scale: logged value = scale * trace value (unit conversion).
        unit: unit of the logged value.
        name: its legend name.
        colour: RGB.
        width: line width (UI points).
    """

    entity: str
    trace: str
    column: int | None
    scale: float
    unit: str
    name: str
    colour: tuple[int, int, int]
    width: float = 1.5


def _joint_series() -> tuple[Series, ...]:
    out: list[Series] = []
    for i, j in enumerate(JOINT_NAMES):
        base = f"joints/{j}"
        out += [
            # Command drawn wide and pale under the actual angle, which stays readable on it.
            Series(
                f"{base}/command", "theta_r", i, 1.0, "rad", f"{j} command", (170, 170, 170), 4.0
            ),
            Series(f"{base}/actual", "theta", i, 1.0, "rad", f"{j} actual", (31, 119, 180)),
            Series(f"{base}/error", "e", i, MRAD_PER_RAD, "mrad", f"{j} error", (229, 57, 53)),
            Series(f"{base}/torque", "tau", i, 1.0, "N m", f"{j} drive torque", (67, 160, 71)),
        ]
    for i, m in enumerate(MOTOR_NAMES):
        base, colour = f"joints/{m}", MOTOR_COLOURS[i]
        out += [
            Series(
                f"{base}/disturbance",
                "disturbance",
                i,
                1.0,
                "N m",
                f"{m} disturbance",
                (255, 152, 0),
                1.0,
            ),
            Series(f"{base}/s", "s", i, 1.0, "1", f"{m} s", colour),
            Series(f"{base}/epsilon", "epsilon", i, 1.0, "1", f"{m} epsilon", colour),
        ]
    out.append(
        Series(
            "loop_closure", "loop_closure", None, NM_PER_M, "nm", "loop closure", (158, 158, 158)
        )
    )
    return tuple(out)


RUN_SERIES: tuple[Series, ...] = _joint_series()
"""Every scalar series a run recording may hold, one entity each."""
SERIES_BY_ENTITY: dict[str, Series] = {s.entity: s for s in RUN_SERIES}


def series_values(series: Series, traces: Mapping[str, np.ndarray]) -> np.ndarray:
    """The (N,) values a series logs from a run's traces (in :attr:`Series.unit`)."""
    trace = np.asarray(traces[series.trace], dtype=np.float64)
    column = trace if series.column is None else trace[:, series.column]
    return series.scale * column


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
    # The archetype's own arrow type: non-nullable inner fields (the viewer ignores a strip
    # column whose fields are nullable, though the file verifies).
    strip_type = rr.components.LineStrip3DBatch._ARROW_DATATYPE
    point_type = strip_type.value_type
    points_arr = pa.FixedSizeListArray.from_arrays(pa.array(flat, pa.float32()), type=point_type)
    strips = pa.ListArray.from_arrays(pa.array(offsets, pa.int32()), points_arr, type=strip_type)
    return [rr.ComponentColumn(rr.LineStrips3D.descriptor_strips(), _ArrowBatch(strips))]


class _ArrowBatch:
    """A prebuilt arrow array of one component (what rr.ComponentColumn partitions)."""

    def __init__(self, array: pa.Array) -> None:
        self._array = array

    def as_arrow_array(self) -> pa.Array:
        return self._array


def run_series(traces: Mapping[str, np.ndarray]) -> list[tuple[Series, np.ndarray]]:
    """(series, values (N,)) of every series of a run that holds a number.

    A series whose values are all NaN (s and epsilon of the PID: no such signal) is left out.
    """
    out = []
    for series in RUN_SERIES:
        values = series_values(series, traces)
        if not np.all(np.isnan(values)):
            out.append((series, values))
    return out


def _log_run_styles(rec: rr.RecordingStream) -> None:
    """The static styling of every entity a run may have (see :func:`_send_run_styles`)."""
    for series in RUN_SERIES:
        log_series_style(rec, series.entity, series.name, series.colour, series.width)
    rec.log(
        "world/tool_tip/position",
        rr.Points3D.from_fields(radii=-4.0, colors=[TRAIL_COLOUR]),
        static=True,
    )
    # The trail wider than the reference (it covers it where the tool has been: the two
    # differ by far less than a line's width) and of another colour.
    rec.log(
        "world/tool_tip/trail",
        rr.LineStrips3D.from_fields(radii=-2.5, colors=[TRAIL_COLOUR]),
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


def log_traces(
    rec: rr.RecordingStream, traces: Mapping[str, np.ndarray]
) -> list[tuple[Series, np.ndarray]]:
    """Every scalar trace of a run at full rate, one send_columns call per series, styled.

    Returns:
        The series logged, with their values (:func:`run_series`).
    """
    times = time_column(traces["t"])
    series = run_series(traces)
    for s, values in series:
        send_scalars(rec, s.entity, times, values)
    _send_run_styles(rec, [s.entity for s, _ in series])
    return series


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
                radii=-1.5,
                colors=[REFERENCE_COLOUR],
                labels="reference",
                show_labels=False,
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


CONTOUR_PERCENTILE = 99.0
"""The contour trail's colour scale runs from 0 to this percentile of the run's contour error
(so that a start transient does not wash the rest out); the scale is in the metrics."""


def contour_colours(contour: np.ndarray) -> tuple[np.ndarray, float]:
    """RGB (n, 3) uint8 of each contour error (m) on matplotlib's viridis from 0 to the
    :data:`CONTOUR_PERCENTILE` percentile, and that top of the scale (µm)."""
    from matplotlib import colormaps

    um = 1e6 * np.asarray(contour, dtype=float)
    top = float(np.percentile(um, CONTOUR_PERCENTILE)) if len(um) else 0.0
    scaled = np.clip(um / top, 0.0, 1.0) if top > 0 else np.zeros_like(um)
    rgba = colormaps["viridis"](scaled)
    return (255 * rgba[:, :3]).astype(np.uint8), top


def log_program(
    rec: rr.RecordingStream,
    t: np.ndarray,
    contour: np.ndarray,
    tip: np.ndarray,
    contour_at: np.ndarray,
    events: Sequence[tuple[float, str]],
) -> float:
    """A part program's run: the 1 kHz ``contour`` error (m) at ticks ``t`` (s) as a scalar in
    µm; the tool tip (K, 3) as a static trail coloured by its contour error ``contour_at`` (K,)
    (m); and ``events``, (time (s), text) of each block's start and each M code, as a TextLog
    (those the run reached).
    Returns the colour scale's top (µm)."""
    colours, top = contour_colours(contour_at)
    if len(tip) > 1:
        pieces = np.stack([tip[:-1], tip[1:]], axis=1).astype(np.float32)
        rec.log(
            "world/tool_tip/contour",
            rr.LineStrips3D(pieces, radii=-2.0, colors=colours[1:]),
            static=True,
        )
    send_scalars(
        rec, "tool_tip/contour_error", time_column(np.asarray(t, dtype=float)), 1e6 * contour
    )
    log_series_style(rec, "tool_tip/contour_error", "contour error", TRAIL_COLOUR)
    end = float(t[-1]) if len(t) else -np.inf
    events = [e for e in events if e[0] <= end]  # the blocks the run reached
    if events:
        times = np.array([e[0] for e in events], dtype=float)
        rec.send_columns(
            "program",
            indexes=[time_column(times)],
            columns=rr.TextLog.columns(text=[e[1] for e in events]),
        )
    return top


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
