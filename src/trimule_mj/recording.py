"""Rerun recordings (.rrd) of closed-loop runs and torque checks, and the viewer launcher.

Every call into rerun-sdk made by the package lives in this module; the SDK's Python API
changes between minor releases, and the project pins ``rerun-sdk>=0.41,<0.42``. Everything is
logged through an explicit :class:`rerun.RecordingStream` (never the global one), so a process
or a worker process can write several recordings.

Entity tree of a run recording (application id ``trimule-mj``, recording name = run name);
T = on the sim_time timeline, S = static::

    world                                 S  ViewCoordinates (up = -gravity)
    world/robot/<body>                    T  Transform3D: body pose in the world, 100 Hz
    world/robot/<body>/<geom or geom_i>   S  Transform3D (geom in its body) + its shape
    world/robot/world/<geom>              S  the world body's geoms
    world/reference_path                  S  LineStrips3D: commanded tool-tip path
    world/tool_tip/position               T  Points3D: actual tool tip, 100 Hz
    world/tool_tip/trail                  T  LineStrips3D: the tool tip so far, 20 Hz
    joints/<joint>/command|actual|error|tau    T  Scalars, 1 kHz (five joints)
    joints/<motor>/s|epsilon|disturbance       T  Scalars, 1 kHz (theta_1..3)
    loop_closure                          T  Scalars (m), 1 kHz
    metrics                               S  TextDocument (markdown)

``sim_time`` is a duration timeline (simulated seconds since the start of the run). Series
styling (names, colours) is logged once, static, on each scalar entity. A torque recording holds
``torques/<plant>/<motor>/plant`` and ``torques/<plant>/<motor>/<variant>`` (N m, on sim_time =
path time) and ``torques/summary``; with a model, also the robot at its home keyframe.

Both kinds of recording carry the same blueprint (the viewer keeps one blueprint per
application id): a "run" tab (the 3-D view beside per-joint error and torque plots) and a
"torques" tab; each file activates its own tab.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import shutil
import subprocess
import sys
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.error_utils import catch_and_log_exceptions

from trimule_mj.errors import InputError, TriMuleError
from trimule_mj.path import JOINT_NAMES

if TYPE_CHECKING:
    from trimule_mj.torque_check import TorqueCheck

APPLICATION_ID = "trimule-mj"
"""Application id of every recording the package writes."""
TIMELINE = "sim_time"
"""The duration timeline (s of simulated time) every temporal entity is logged on."""
ROBOT_ROOT = "world/robot"
POSE_RATE_HZ = 100.0
"""Default rate of the body poses and the tool-tip point (decimated from the 1 kHz rows)."""
TRAIL_RATE_HZ = 20.0
"""Rate of the growing tool-tip trail (each row holds the whole trail so far)."""
REFERENCE_POINTS = 200
"""Most points of the static reference path computed from the commands."""
VISUAL_GROUP_LIMIT = 3
"""Geoms of groups 0..2 are visual: the ones MuJoCo's own viewer shows by default."""
MOTORS = JOINT_NAMES[:3]
TORQUE_PLANTS = ("locked_wrist", "full")
"""Plants of the torque tab of the blueprint (trimule_mj.torque_check.PLANTS)."""
RRD_MAGIC = b"RRF2"
"""First four bytes of an .rrd file of this SDK."""

_RUN_SERIES: dict[str, tuple[str, str, tuple[int, int, int]]] = {
    # entity leaf: (trace key, legend label with unit, colour)
    "command": ("theta_r", "command (rad)", (150, 150, 150)),
    "actual": ("theta", "actual (rad)", (31, 119, 180)),
    "error": ("e", "error (rad)", (214, 39, 40)),
    "tau": ("tau", "motor torque (N m)", (44, 160, 44)),
}
_MOTOR_SERIES: dict[str, tuple[str, str, tuple[int, int, int]]] = {
    "s": ("s", "sliding variable s", (148, 103, 189)),
    "epsilon": ("epsilon", "epsilon", (255, 127, 14)),
    "disturbance": ("disturbance", "disturbance torque (N m)", (140, 86, 75)),
}
_VARIANT_COLOURS = [(214, 39, 40), (31, 119, 180), (255, 127, 14), (148, 103, 189)]
_GEOM = mujoco.mjtGeom
_DEFAULT_GEOM_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)


# ------------------------------------------------------------------------------------------
# Names, times, small helpers.
# ------------------------------------------------------------------------------------------
def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def body_entity(model: mujoco.MjModel, body: int) -> str:
    """Entity path of a body: ``world/robot/<body name or body_i>``."""
    name = model.body(body).name or f"body_{body}"
    return f"{ROBOT_ROOT}/{_part(name)}"


def geom_entity(model: mujoco.MjModel, geom: int) -> str:
    """Entity path of a geom: ``world/robot/<body>/<geom name or geom_i>``."""
    name = model.geom(geom).name or f"geom_{geom}"
    return f"{body_entity(model, int(model.geom_bodyid[geom]))}/{_part(name)}"


def visual_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Indices of the visual geoms (group < VISUAL_GROUP_LIMIT), one scene entity each."""
    return np.flatnonzero(np.asarray(model.geom_group) < VISUAL_GROUP_LIMIT)


def _time_column(t: np.ndarray) -> rr.TimeColumn:
    """A sim_time duration column from seconds, rounded to whole nanoseconds."""
    ns = np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def decimation_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Row indices that sample the evenly spaced times ``t`` at about ``rate_hz``."""
    t = np.asarray(t, dtype=float)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate must be a positive number of Hz, got {rate_hz!r}")
    if len(t) < 2:
        return np.arange(len(t))
    dt = float(np.median(np.diff(t)))
    step = max(1, round(1.0 / (rate_hz * dt))) if dt > 0 else 1
    return np.arange(0, len(t), step)


def _rgba8(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba]


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z) as rerun's (x, y, z, w); any leading shape."""
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


def metrics_markdown(metrics: Mapping[str, Any], title: str) -> str:
    """The metrics of a run as a markdown table (lists per motor: theta_1, theta_2, theta_3)."""
    lines = [f"# {title}", "", "| metric | value |", "|---|---|"]
    lines += [f"| `{k}` | {_fmt(v)} |" for k, v in metrics.items()]
    return "\n".join(lines) + "\n"


def _scalar_style(
    rec: rr.RecordingStream, entity: str, name: str, colour: tuple[int, int, int]
) -> None:
    rec.log(entity, rr.SeriesLines(names=name, colors=[colour], widths=1.5), static=True)


def _send_scalars(
    rec: rr.RecordingStream, entity: str, times: rr.TimeColumn, values: np.ndarray
) -> None:
    """Every sample of one series in one send_columns call (one scalar a row)."""
    batch = rr.components.ScalarBatch(np.ascontiguousarray(values, dtype=np.float64))
    rec.send_columns(
        entity,
        indexes=[times],
        columns=[rr.ComponentColumn(rr.Scalars.descriptor_scalars(), batch)],
    )


def _scalar_series(
    rec: rr.RecordingStream,
    entity: str,
    times: rr.TimeColumn,
    values: np.ndarray,
    name: str,
    colour: tuple[int, int, int],
) -> None:
    """Every sample in one send_columns call, then the static styling."""
    _send_scalars(rec, entity, times, values)
    _scalar_style(rec, entity, name, colour)


# ------------------------------------------------------------------------------------------
# The robot: visual geoms, body poses.
# ------------------------------------------------------------------------------------------
def _geom_colour(model: mujoco.MjModel, g: int) -> list[int]:
    rgba = np.asarray(model.geom_rgba[g], dtype=np.float32)
    mat = int(model.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, _DEFAULT_GEOM_RGBA):
        rgba = np.asarray(model.mat_rgba[mat])
    return _rgba8(rgba)


def _mesh_archetype(model: mujoco.MjModel, mesh: int, colour: list[int]) -> Any:
    v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    return rr.Mesh3D(
        vertex_positions=np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float32),
        triangle_indices=np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32),
        albedo_factor=colour,
    )


def _hfield_archetype(model: mujoco.MjModel, hf: int, colour: list[int]) -> Any:
    nrow, ncol = int(model.hfield_nrow[hf]), int(model.hfield_ncol[hf])
    rx, ry, top, _bottom = (float(x) for x in model.hfield_size[hf])
    adr = int(model.hfield_adr[hf])
    z = np.asarray(model.hfield_data[adr : adr + nrow * ncol]).reshape(nrow, ncol) * top
    xs, ys = np.linspace(-rx, rx, ncol), np.linspace(-ry, ry, nrow)
    gx, gy = np.meshgrid(xs, ys)
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()]).astype(np.float32)
    i = np.arange(nrow - 1)[:, None] * ncol + np.arange(ncol - 1)[None, :]
    i = i.ravel()
    tris = np.vstack(
        [np.column_stack([i, i + 1, i + ncol]), np.column_stack([i + 1, i + ncol + 1, i + ncol])]
    )
    return rr.Mesh3D(
        vertex_positions=verts, triangle_indices=tris.astype(np.uint32), albedo_factor=colour
    )


def geom_archetype(model: mujoco.MjModel, g: int) -> Any:
    """The rerun archetype of geom ``g`` in its own frame (MuJoCo size conventions)."""
    kind = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=float)
    colour = _geom_colour(model, g)
    if kind == _GEOM.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(radii=[size[0]], colors=[colour], fill_mode="solid")
    if kind == _GEOM.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size[:3]], colors=[colour], fill_mode="solid")
    if kind == _GEOM.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size[:3]], colors=[colour], fill_mode="solid")
    if kind == _GEOM.mjGEOM_CYLINDER:  # size = (radius, half-length), axis z, centred
        return rr.Cylinders3D(
            lengths=[2 * size[1]], radii=[size[0]], colors=[colour], fill_mode="solid"
        )
    if kind == _GEOM.mjGEOM_CAPSULE:  # rerun's capsule runs from z = 0 to z = length
        return rr.Capsules3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[colour],
            fill_mode="solid",
        )
    if kind == _GEOM.mjGEOM_PLANE:  # size 0 means infinite: draw 5 m
        hx, hy = (float(s) if s > 0 else 5.0 for s in size[:2])
        return rr.Boxes3D(half_sizes=[[hx, hy, 1e-4]], colors=[colour], fill_mode="solid")
    if kind == _GEOM.mjGEOM_MESH and model.geom_dataid[g] >= 0:
        return _mesh_archetype(model, int(model.geom_dataid[g]), colour)
    if kind == _GEOM.mjGEOM_HFIELD and model.geom_dataid[g] >= 0:
        return _hfield_archetype(model, int(model.geom_dataid[g]), colour)
    # Anything else (SDF plugins, ...): its bounding box, as a wireframe.
    aabb = np.asarray(model.geom_aabb[g], dtype=float)
    return rr.Boxes3D(centers=[aabb[:3]], half_sizes=[aabb[3:]], colors=[colour])


def log_robot_scene(rec: rr.RecordingStream, model: mujoco.MjModel) -> list[str]:
    """Log the robot's visual geoms, static, read from the compiled model.

    One entity per visual geom (:func:`visual_geom_ids`) at :func:`geom_entity`, with a static
    Transform3D (geom pos/quat in its body's frame) and its shape; the bodies' own entities get
    their poses from :func:`log_body_poses` (world-body geoms need none). Also logs the world's
    view coordinates (up = -gravity).

    Returns:
        The geom entity paths, in geom order.
    """
    rec.log("world", _view_coordinates(model), static=True)
    paths = []
    for g in visual_geom_ids(model):
        g = int(g)
        entity = geom_entity(model, g)
        rec.log(
            entity,
            rr.Transform3D(translation=model.geom_pos[g], quaternion=_xyzw(model.geom_quat[g])),
            geom_archetype(model, g),
            static=True,
        )
        paths.append(entity)
    return paths


def _view_coordinates(model: mujoco.MjModel) -> Any:
    g = np.asarray(model.opt.gravity, dtype=float)
    if not np.any(g):
        return rr.ViewCoordinates.RIGHT_HAND_Z_UP
    axis = int(np.argmax(np.abs(g)))
    up = g[axis] < 0
    vc = rr.ViewCoordinates
    return [
        (vc.RIGHT_HAND_X_UP, vc.RIGHT_HAND_X_DOWN),
        (vc.RIGHT_HAND_Y_UP, vc.RIGHT_HAND_Y_DOWN),
        (vc.RIGHT_HAND_Z_UP, vc.RIGHT_HAND_Z_DOWN),
    ][axis][0 if up else 1]


def _kinematics(
    model: mujoco.MjModel, qpos_rows: np.ndarray, sites: Sequence[int] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(xpos (K, nbody, 3), xquat (K, nbody, 4) wxyz, site_xpos (K, nsites, 3)) per row."""
    data = mujoco.MjData(model)
    qpos_rows = np.asarray(qpos_rows, dtype=np.float64)
    if qpos_rows.ndim != 2 or qpos_rows.shape[1] != model.nq:
        raise InputError(f"qpos rows must be (N, {model.nq}), got {qpos_rows.shape}")
    k = len(qpos_rows)
    xpos = np.empty((k, model.nbody, 3))
    xquat = np.empty((k, model.nbody, 4))
    site_xpos = np.empty((k, len(sites), 3))
    sites = np.asarray(list(sites), dtype=int)
    # The MjData views are fetched once: each attribute access builds a new numpy view.
    d_qpos, d_xpos, d_xquat, d_site = data.qpos, data.xpos, data.xquat, data.site_xpos
    kinematics = mujoco.mj_kinematics
    for i in range(k):
        d_qpos[:] = qpos_rows[i]
        kinematics(model, data)
        xpos[i] = d_xpos
        xquat[i] = d_xquat
        if len(sites):
            site_xpos[i] = d_site[sites]
    return xpos, xquat, site_xpos


def _send_body_poses(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    t: np.ndarray,
    xpos: np.ndarray,
    xquat: np.ndarray,
) -> None:
    times = _time_column(t)
    for b in range(1, model.nbody):
        rec.send_columns(
            body_entity(model, b),
            indexes=[times],
            columns=[
                rr.ComponentColumn(
                    rr.Transform3D.descriptor_translation(),
                    rr.components.Translation3DBatch(xpos[:, b]),
                ),
                rr.ComponentColumn(
                    rr.Transform3D.descriptor_quaternion(),
                    rr.components.RotationQuatBatch(_xyzw(xquat[:, b])),
                ),
            ],
        )


def log_body_poses(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    qpos_rows: np.ndarray,
    t: np.ndarray,
    rate_hz: float = POSE_RATE_HZ,
) -> np.ndarray:
    """Log every body's world pose on sim_time, decimated to ``rate_hz``.

    Poses (xpos, xquat) come from ``mujoco.mj_kinematics`` on a private MjData; one
    send_columns call per body (the world body is fixed and gets none).

    Args:
        qpos_rows: (N, nq) plant states, one per row of ``t``.
        t: (N,) times (s), evenly spaced.

    Returns:
        The row indices that were logged.
    """
    t = np.asarray(t, dtype=float)
    if len(qpos_rows) != len(t):
        raise InputError(f"{len(qpos_rows)} qpos rows for {len(t)} times")
    idx = decimation_indices(t, rate_hz)
    xpos, xquat, _ = _kinematics(model, np.asarray(qpos_rows)[idx])
    _send_body_poses(rec, model, t[idx], xpos, xquat)
    return idx


def log_static_pose(rec: rr.RecordingStream, model: mujoco.MjModel, qpos: np.ndarray) -> None:
    """Log every body's pose at one state, static (a still robot)."""
    xpos, xquat, _ = _kinematics(model, np.asarray(qpos, dtype=float).reshape(1, -1))
    for b in range(1, model.nbody):
        rec.log(
            body_entity(model, b),
            rr.Transform3D(translation=xpos[0, b], quaternion=_xyzw(xquat[0, b])),
            static=True,
        )


# ------------------------------------------------------------------------------------------
# A run.
# ------------------------------------------------------------------------------------------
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


def _check_traces(traces: Mapping[str, np.ndarray], model: mujoco.MjModel) -> int:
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


def reference_tool_tip(theta_r: np.ndarray) -> np.ndarray:
    """Commanded tool-tip positions (K, 3) (m) from joint commands (K, 5), analytic FK.

    The package's parameters (``trimule_mj.parameters.TRIMULE``): the compiled forward
    kinematics of the parallel module, warm-started sample to sample, then the wrist
    (:func:`trimule_mj.kinematics.wrist_frames`, vectorised).

    Raises:
        ConvergenceError: the forward kinematics failed.
    """
    from trimule_mj.errors import ConvergenceError
    from trimule_mj.fastmodel import forward_kinematics_fast, pack_parameters
    from trimule_mj.parameters import TRIMULE as P

    theta_r = np.asarray(theta_r, dtype=np.float64).reshape(-1, 5)
    pvec = pack_parameters(P)
    r = np.array([0.0, 0.0, P.q4_mid])
    r_A = np.empty((len(theta_r), 3))
    lengths = np.ascontiguousarray(theta_r[:, :3] / P.screw_ratio)
    for k in range(len(theta_r)):
        r, status = forward_kinematics_fast(lengths[k], r, pvec)
        if status < 0:
            raise ConvergenceError(f"forward kinematics failed at command {theta_r[k].tolist()}")
        r_A[k] = r
    # Platform orientation R = Rx(alpha) Ry(beta) with R e_z = r_A / |r_A| (passive limb).
    w = r_A / np.linalg.norm(r_A, axis=1, keepdims=True)
    alpha, beta = np.arctan2(-w[:, 1], w[:, 2]), np.arcsin(np.clip(w[:, 0], -1.0, 1.0))
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    zero, one = np.zeros_like(ca), np.ones_like(ca)
    Rx = np.stack([one, zero, zero, zero, ca, -sa, zero, sa, ca], axis=1).reshape(-1, 3, 3)
    Ry = np.stack([cb, zero, sb, zero, one, zero, -sb, zero, cb], axis=1).reshape(-1, 3, 3)
    R = Rx @ Ry
    # Tool axis t = R Rz(theta_C) Rx(theta_A) e_z; tip = r_A + l4 R e_z + tool_length t.
    c, a = theta_r[:, 3], theta_r[:, 4]
    local = np.stack([np.sin(c) * np.sin(a), -np.cos(c) * np.sin(a), np.cos(a)], axis=1)
    tool_axis = np.einsum("kij,kj->ki", R, local)
    return r_A + P.l4 * R[:, :, 2] + P.tool_length * tool_axis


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


def _run_series(traces: Mapping[str, np.ndarray]) -> list[tuple[str, np.ndarray, str, Any]]:
    """(entity, values, legend name, colour) of every scalar series of a run."""
    out = []
    for j, joint in enumerate(JOINT_NAMES):
        series = dict(_RUN_SERIES)
        if j < len(MOTORS):
            series.update(_MOTOR_SERIES)
        for leaf, (key, label, colour) in series.items():
            values = np.asarray(traces[key], dtype=np.float64)[:, j]
            if np.all(np.isnan(values)):  # s, epsilon of the PID: no such signal
                continue
            out.append((f"joints/{joint}/{leaf}", values, f"{joint} {label}", colour))
    out.append(
        (
            "loop_closure",
            np.asarray(traces["loop_closure"], dtype=np.float64),
            "loop closure (m)",
            (127, 127, 127),
        )
    )
    return out


def _log_traces(rec: rr.RecordingStream, traces: Mapping[str, np.ndarray]) -> None:
    times = _time_column(traces["t"])
    series = _run_series(traces)
    for entity, values, _, _ in series:
        _send_scalars(rec, entity, times, values)
    for entity, _, name, colour in series:
        _scalar_style(rec, entity, name, colour)


def _log_metrics(rec: rr.RecordingStream, metrics: Mapping[str, Any], name: str) -> None:
    title = f"Run {name}" if name else "Run metrics"
    rec.log(
        "metrics",
        rr.TextDocument(metrics_markdown(metrics, title), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def _log_reference(
    rec: rr.RecordingStream, traces: Mapping[str, np.ndarray], reference_tip: np.ndarray | None
) -> None:
    n = len(traces["t"])
    if reference_tip is None and n:
        idx = np.unique(np.linspace(0, n - 1, min(n, REFERENCE_POINTS)).round().astype(int))
        try:
            reference_tip = reference_tool_tip(np.asarray(traces["theta_r"])[idx])
        except TriMuleError:
            return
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


def _tool_tip_site(model: mujoco.MjModel) -> list[int]:
    names = {model.site(i).name for i in range(model.nsite)}
    return [model.site("tool_tip").id] if "tool_tip" in names else []


def _log_tool_tip(
    rec: rr.RecordingStream, t: np.ndarray, tip: np.ndarray, trail_rate_hz: float
) -> None:
    """The tool tip (K, 3) at times t (K,): a point at each time and a growing trail."""
    if not len(t):
        return
    rec.send_columns(
        "world/tool_tip/position",
        indexes=[_time_column(t)],
        columns=[
            rr.ComponentColumn(
                rr.Points3D.descriptor_positions(), rr.components.Position3DBatch(tip)
            )
        ],
    )
    rec.log(
        "world/tool_tip/position",
        rr.Points3D.from_fields(radii=0.004, colors=[(255, 0, 255)]),
        static=True,
    )
    sub = decimation_indices(t, trail_rate_hz)  # row k holds the whole trail up to its time
    rec.send_columns(
        "world/tool_tip/trail", indexes=[_time_column(t[sub])], columns=_growing_strips(tip[sub])
    )
    rec.log(
        "world/tool_tip/trail",
        rr.LineStrips3D.from_fields(radii=0.0008, colors=[(255, 0, 255)]),
        static=True,
    )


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
        result_traces: :attr:`trimule_mj.simulation.RunResult.traces` (1 kHz rows).
        metrics: the run's metrics.
        model: the plant of the run.
        reference_tip: (M, 3) commanded tool-tip path (m), e.g. ``trajectory.tool_tip(t)``;
            None computes it from ``theta_r`` (:func:`reference_tool_tip`, at most
            REFERENCE_POINTS points).
        name: the run's name (title of the metrics).
    """
    _check_traces(result_traces, model)
    _log_traces(rec, result_traces)
    _log_metrics(rec, metrics, name)
    _log_reference(rec, result_traces, reference_tip)
    sites = _tool_tip_site(model)
    if sites:
        t = np.asarray(result_traces["t"], dtype=float)
        idx = decimation_indices(t, rate_hz)
        _, _, tip = _kinematics(model, np.asarray(result_traces["qpos"])[idx], sites)
        _log_tool_tip(rec, t[idx], tip[:, 0], trail_rate_hz)


# ------------------------------------------------------------------------------------------
# Blueprint.
# ------------------------------------------------------------------------------------------
def _series_view(name: str, paths: Sequence[str]) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin="/", contents=[f"+ /{p}" for p in paths])


def _run_layout() -> rrb.Container:
    errors = [_series_view(f"{j} error", [f"joints/{j}/error"]) for j in JOINT_NAMES]
    torques = [
        _series_view(
            f"{j} torque",
            [f"joints/{j}/tau"] + ([f"joints/{j}/disturbance"] if j in MOTORS else []),
        )
        for j in JOINT_NAMES
    ]
    tracking = [
        _series_view(f"{j}", [f"joints/{j}/command", f"joints/{j}/actual"]) for j in JOINT_NAMES
    ]
    sliding = [
        _series_view(f"{j} s, epsilon", [f"joints/{j}/s", f"joints/{j}/epsilon"]) for j in MOTORS
    ]
    sliding.append(_series_view("loop closure", ["loop_closure"]))
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial3DView(name="TriMule", origin="/world", contents=["+ /world/**"]),
            rrb.TextDocumentView(name="metrics", origin="/metrics"),
            row_shares=[3, 1],
        ),
        rrb.Vertical(*errors, name="tracking error"),
        rrb.Tabs(
            rrb.Vertical(*torques, name="torque"),
            rrb.Vertical(*tracking, name="command / actual"),
            rrb.Vertical(*sliding, name="sliding mode"),
            active_tab=0,
        ),
        column_shares=[2, 1, 1],
        name="run",
    )


def _torque_layout(plants: Sequence[str], variants: Sequence[str]) -> rrb.Container:
    rows = [
        rrb.Horizontal(
            *[
                _series_view(
                    f"{plant}: {motor}",
                    [f"torques/{plant}/{motor}/plant"]
                    + [f"torques/{plant}/{motor}/{v}" for v in variants],
                )
                for motor in MOTORS
            ],
            name=plant,
        )
        for plant in plants
    ]
    return rrb.Horizontal(
        rrb.Vertical(*rows, name="driving torque"),
        rrb.Vertical(
            rrb.Spatial3DView(name="TriMule", origin="/world", contents=["+ /world/**"]),
            rrb.TextDocumentView(name="summary", origin="/torques/summary"),
        ),
        column_shares=[3, 1],
        name="torques",
    )


def blueprint(
    active: str = "run",
    plants: Sequence[str] = TORQUE_PLANTS,
    variants: Sequence[str] = ("exact", "paper"),
) -> rrb.Blueprint:
    """The package's blueprint: tabs "run" and "torques"; ``active`` is the one shown."""
    tabs = rrb.Tabs(
        _run_layout(), _torque_layout(plants, variants), active_tab=0 if active == "run" else 1
    )
    return rrb.Blueprint(
        tabs,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded"),
        collapse_panels=False,
    )


# ------------------------------------------------------------------------------------------
# Files.
# ------------------------------------------------------------------------------------------
def new_recording() -> rr.RecordingStream:
    """A fresh RecordingStream of application ``trimule-mj`` with its own random recording id.

    Explicit ids: the SDK's default id is shared by a process and its children.
    """
    return rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())


@contextmanager
def recording_file(
    path: str | os.PathLike[str], name: str, bp: rrb.Blueprint | None = None
) -> Iterator[rr.RecordingStream]:
    """A recording streamed to ``path``; the file appears, complete, only on success.

    Inside, the SDK runs in strict mode: a logging error raises (and no file is left) instead
    of becoming a warning and a silently incomplete recording.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.partial.rrd")
    rec = new_recording()
    rec.save(tmp)
    ok = False
    try:
        with catch_and_log_exceptions(context="trimule_mj.recording", strict=True):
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
) -> Path:
    """Write a run's .rrd: the robot, its body poses, traces, tool-tip path, metrics, blueprint.

    Args:
        path: the .rrd file to write (its directory is created).
        traces, metrics: of a :class:`trimule_mj.simulation.RunResult`.
        model: the plant the run simulated (its visual geoms are the scene).
        name: the run's name (the recording name).
        reference_tip: the commanded tool-tip path (M, 3) (m); None computes it.
        rate_hz: rate of the body poses and the tool-tip point.

    Raises:
        InputError: traces missing, of mismatched lengths or not of this model.
    """
    _check_traces(traces, model)
    t = np.asarray(traces["t"], dtype=float)
    with recording_file(path, name) as rec:
        # The big 1 kHz chunks first: the SDK encodes them in its own threads meanwhile.
        _log_traces(rec, traces)
        idx = decimation_indices(t, rate_hz)
        sites = _tool_tip_site(model)
        xpos, xquat, tip = _kinematics(model, np.asarray(traces["qpos"])[idx], sites)
        _send_body_poses(rec, model, t[idx], xpos, xquat)
        if sites:
            _log_tool_tip(rec, t[idx], tip[:, 0], TRAIL_RATE_HZ)
        log_robot_scene(rec, model)
        _log_reference(rec, traces, reference_tip)
        _log_metrics(rec, metrics, name)
        rec.send_blueprint(blueprint("run"), make_active=True, make_default=True)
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
    with recording_file(path, name) as rec:
        times = _time_column(np.asarray(check.t, dtype=float))
        for plant, tau_plant in check.plant.items():
            for i, motor in enumerate(MOTORS):
                base = f"torques/{plant}/{motor}"
                _scalar_series(
                    rec,
                    f"{base}/plant",
                    times,
                    tau_plant[:, i],
                    f"{motor} plant (MuJoCo)",
                    (40, 40, 40),
                )
                for k, variant in enumerate(variants):
                    if (plant, variant) in check.analytic:
                        _scalar_series(
                            rec,
                            f"{base}/{variant}",
                            times,
                            check.analytic[(plant, variant)][:, i],
                            f"{motor} analytic ({variant})",
                            _VARIANT_COLOURS[k % len(_VARIANT_COLOURS)],
                        )
        rec.log(
            "torques/summary",
            rr.TextDocument(_summary_markdown(check.summary()), media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
        if model is not None:
            log_robot_scene(rec, model)
            qpos = model.key_qpos[0] if model.nkey else model.qpos0
            log_static_pose(rec, model, qpos)
        rec.send_blueprint(
            blueprint("torques", plants, variants), make_active=True, make_default=True
        )
    return Path(path)


def _summary_markdown(summary: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    lines = [
        "# Torque check: analytic model against the plant",
        "",
        "Per motor theta_1, theta_2, theta_3.",
        "",
        "| plant | variant | rms diff (N m) | max abs diff (N m) | peak (N m) | rel rms |",
        "|---|---|---|---|---|---|",
    ]
    for plant, by_variant in summary.items():
        for variant, m in by_variant.items():
            lines.append(
                f"| {plant} | {variant} | {_fmt(m['rms_diff_Nm'])} | "
                f"{_fmt(m['max_abs_diff_Nm'])} | {_fmt(m['peak_torque_Nm'])} | "
                f"{_fmt(m['rel_rms'])} |"
            )
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------
# Reading back (the SDK's chunk reader).
# ------------------------------------------------------------------------------------------
@dataclass
class EntityData:
    """What one entity holds.

    Attributes:
        path: entity path as the SDK writes it, without the leading "/".
        sim_time: (n,) sim_time of the temporal rows (s), sorted; empty if only static.
        sim_time_ns: the same in integer nanoseconds.
        values: {component ("Scalars:scalars", ...): temporal values}: an (n, ...) array when
            every row has the same number of numbers (one scalar a row gives (n,)), else a
            list of rows.
        static: {component: value of the last static row}.
    """

    path: str
    sim_time: np.ndarray
    sim_time_ns: np.ndarray
    values: dict[str, Any] = field(default_factory=dict)
    static: dict[str, Any] = field(default_factory=dict)

    @property
    def scalars(self) -> np.ndarray:
        """The Scalars:scalars values (n,)."""
        return self.values["Scalars:scalars"]


@dataclass
class RecordingData:
    """A recording read from an .rrd file: its properties and its entities by path."""

    path: Path
    application_id: str
    recording_id: str
    name: str | None
    entities: dict[str, EntityData]
    blueprints: int

    def __getitem__(self, entity: str) -> EntityData:
        return self.entities[entity.lstrip("/")]

    def __contains__(self, entity: object) -> bool:
        return isinstance(entity, str) and entity.lstrip("/") in self.entities

    def __iter__(self) -> Iterator[str]:
        return iter(self.entities)

    def __len__(self) -> int:
        return len(self.entities)

    def under(self, prefix: str) -> dict[str, EntityData]:
        """The entities at or below ``prefix``."""
        prefix = prefix.strip("/")
        return {p: e for p, e in self.entities.items() if p == prefix or p.startswith(prefix + "/")}


def _inner_numpy(arr: pa.Array) -> np.ndarray | None:
    """A flat arrow array of numbers (or fixed-size lists of them) as numpy, else None."""
    shape: list[int] = []
    while pa.types.is_fixed_size_list(arr.type):
        if arr.null_count:
            return None
        shape.append(arr.type.list_size)
        arr = arr.flatten()
    if (
        not (
            pa.types.is_integer(arr.type)
            or pa.types.is_floating(arr.type)
            or pa.types.is_boolean(arr.type)
        )
        or arr.null_count
    ):
        return None
    flat = arr.to_numpy(zero_copy_only=False)
    size = int(np.prod(shape)) if shape else 1
    return flat.reshape((len(flat) // size, *shape)) if shape else flat


def _column_values(arr: pa.Array) -> Any:
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if (pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type)) and not arr.null_count:
        lengths = np.diff(np.asarray(arr.offsets))
        inner = _inner_numpy(arr.flatten())
        if inner is not None and len(lengths) and np.all(lengths == lengths[0]):
            out = inner.reshape((len(arr), int(lengths[0]), *inner.shape[1:]))
            return out[:, 0] if lengths[0] == 1 else out
        if inner is not None:
            return list(np.split(inner, np.cumsum(lengths)[:-1]))
    rows = arr.to_pylist()
    if rows and all(isinstance(r, list) and len(r) == 1 for r in rows):
        return [r[0] for r in rows]
    return rows


def _concat(parts: list[Any]) -> Any:
    if all(isinstance(p, np.ndarray) for p in parts):
        try:
            return np.concatenate(parts)
        except ValueError:
            pass
    out: list[Any] = []
    for p in parts:
        out.extend(list(p))
    return out


def _take(values: Any, order: np.ndarray) -> Any:
    if isinstance(values, np.ndarray):
        return values[order]
    return [values[i] for i in order]


def read_recording(path: str | os.PathLike[str]) -> RecordingData:
    """Read an .rrd back with the SDK's reader (``rerun.chunk.RrdReader``).

    Returns:
        Per entity path: its sim_time and values of the temporal rows, its static values;
        and the recording's application id, recording id and name.

    Raises:
        InputError: the file is missing, unreadable or not an .rrd holding a recording.
    """
    path = check_recording_file(path)
    reader = rr.chunk.RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise InputError(f"{path} holds no recording")
    store = stores[0]
    temporal: dict[str, list[tuple[np.ndarray, dict[str, Any]]]] = {}
    static: dict[str, dict[str, Any]] = {}
    name = None
    for chunk in reader.stream(store=store):
        entity = chunk.entity_path.lstrip("/")
        batch = chunk.to_record_batch()
        timelines = set(chunk.timeline_names)
        comps = {
            f.name: batch.column(i)
            for i, f in enumerate(batch.schema)
            if f.name not in timelines and not f.name.startswith("rerun.controls")
        }
        if chunk.is_static:
            for comp, arr in comps.items():
                vals = _column_values(arr)
                static.setdefault(entity, {})[comp] = vals[-1] if len(vals) else None
                if entity == "__properties" and comp == "RecordingInfo:name" and len(vals):
                    name = vals[-1]
            continue
        if TIMELINE not in timelines:
            continue
        times = np.asarray(batch.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False))
        temporal.setdefault(entity, []).append(
            (times, {c: _column_values(a) for c, a in comps.items()})
        )
    entities: dict[str, EntityData] = {}
    for entity in sorted(set(temporal) | set(static)):
        if entity.startswith("__"):
            continue
        parts = temporal.get(entity, [])
        ns = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, np.int64)
        order = np.argsort(ns, kind="stable")
        values: dict[str, Any] = {}
        comp_names = dict.fromkeys(c for _, comps in parts for c in comps)
        for comp in comp_names:
            if all(comp in comps for _, comps in parts):
                values[comp] = _take(_concat([comps[comp] for _, comps in parts]), order)
        entities[entity] = EntityData(
            entity, ns[order] / 1e9, ns[order], values, static.get(entity, {})
        )
    return RecordingData(
        path, store.application_id, store.recording_id, name, entities, len(reader.blueprints())
    )


# ------------------------------------------------------------------------------------------
# The viewer.
# ------------------------------------------------------------------------------------------
def _read_head(path: Path, n: int) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(n)


def check_recording_file(path: str | os.PathLike[str]) -> Path:
    """``path`` if it is a readable .rrd file (it starts with the RRD magic).

    Raises:
        InputError: naming the file, if it is missing, not a file, unreadable or not an .rrd.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"recording not found: {p}")
    if not p.is_file():
        raise InputError(f"not a recording file: {p} is a directory or special file")
    try:
        head = _read_head(p, len(RRD_MAGIC))
    except OSError as exc:
        raise InputError(f"cannot read recording {p}: {exc.strerror or exc}") from None
    if head != RRD_MAGIC:
        raise InputError(f"not a Rerun .rrd recording: {p} (it does not start with {RRD_MAGIC!r})")
    return p


def _in_ci(env: Mapping[str, str]) -> bool:
    return env.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether a native viewer window can open: not CI, and on Linux an X11/Wayland display."""
    env = os.environ if env is None else env
    if _in_ci(env):
        return False
    if sys.platform.startswith(("linux", "freebsd", "openbsd")):
        return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return True


def viewer_command(paths: Sequence[str | os.PathLike[str]], web: bool = False) -> list[str]:
    """The command that opens ``paths`` in the rerun-sdk's viewer (``--web-viewer``: browser)."""
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    base = [exe] if Path(exe).is_file() else [sys.executable, "-m", "rerun"]
    return [*base, *(["--web-viewer"] if web else []), *(str(Path(p).resolve()) for p in paths)]


def view(paths: Sequence[str | os.PathLike[str]], web: bool = False) -> int:
    """``trimule view``: open the recordings at once in the Rerun viewer (one process).

    All files load into one viewer, as recordings of the application ``trimule-mj``: they
    share its blueprint and the ``sim_time`` timeline. ``web`` serves the web viewer instead
    (``rerun --web-viewer``). Without a display (CI, or no DISPLAY / WAYLAND_DISPLAY) and
    without ``web``, nothing is launched: the command to run is printed instead. In CI
    nothing is launched either way.

    Returns:
        The viewer's exit code, or 0 when nothing was launched.

    Raises:
        InputError: no files, or a file that is missing, unreadable or not an .rrd.
    """
    if not paths:
        raise InputError("no recordings to view")
    files = [check_recording_file(p) for p in paths]
    cmd = viewer_command(files, web)
    ci = _in_ci(os.environ)
    if ci or (not web and not has_display()):
        names = " ".join(shlex.quote(str(f.resolve())) for f in files)
        why = "CI" if ci else "DISPLAY and WAYLAND_DISPLAY are unset"
        print(
            f"trimule view: no display ({why}); not starting the Rerun viewer.\n"
            f"To open the recordings on a machine with a display (rerun-sdk 0.41 installed):\n"
            f"    rerun {names}\n"
            f"or, here, serve them to a web browser:\n"
            f"    {shlex.join(viewer_command(files, web=True))}\n"
            f"    (same as: trimule view --web {names})"
        )
        return 0
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 130
    except OSError as exc:
        raise InputError(f"cannot start the Rerun viewer ({shlex.join(cmd)}): {exc}") from None
