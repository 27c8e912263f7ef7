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
    joints/angle                          T  Scalars, 1 kHz: command (5), actual (5) (rad)
    joints/error                          T  Scalars, 1 kHz: error (5) (rad)
    joints/torque                         T  Scalars, 1 kHz: tau (5), disturbance (3) (N m)
    joints/sliding                        T  Scalars, 1 kHz: s (3), epsilon (3) (not for PID)
    loop_closure                          T  Scalars (m), 1 kHz
    metrics                               S  TextDocument (markdown)

``sim_time`` is a duration timeline (simulated seconds since the start of the run). Each
``joints/*`` entity holds several series as the instances of one Scalars batch a row (one
chunk, one time column for all): quantity by quantity, each over its joints in order
(JOINT_NAMES, or MOTORS = theta_1..3); :func:`series_layout` gives the (quantity, joint) of each
instance. Series styling (a name and a colour per series) is logged once, static, on each
scalar entity. A torque recording holds
``torques/<plant>/<motor>/plant`` and ``torques/<plant>/<motor>/<variant>`` (N m, on sim_time =
path time) and ``torques/summary``; with a model, also the robot at its home keyframe.

Both kinds of recording carry the same blueprint (the viewer keeps one blueprint per
application id): a "run" tab (the 3-D view beside per-joint error and torque plots, each a
view of ``joints/error`` or ``joints/torque`` whose default ``visible_series`` shows that
joint's series only) and a "torques" tab; each file activates its own tab.

Cost: what does not depend on the run (the scene's static chunks per model, the series
styling, the blueprint) is logged once per process into chunks that are re-sent, with fresh
chunk ids, to each recording; body poses and the tool tip come from one vectorised pass of
MuJoCo's kinematics over all the 100 Hz rows.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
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
from trimule_mj.names import JOINT_NAMES, MOTOR_NAMES, TORQUE_PLANTS, VARIANTS

if TYPE_CHECKING:
    from trimule_mj.sim.torque_check import TorqueCheck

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
MOTORS = MOTOR_NAMES
"""Plants of the torque tab of the blueprint (trimule_mj.sim.torque_check.PLANTS)."""
RRD_MAGIC = b"RRF2"
"""First four bytes of an .rrd file of this SDK."""

_QUANTITIES: dict[str, tuple[str, str, tuple[int, int, int], tuple[str, ...]]] = {
    # quantity: (trace key, legend label with unit, colour, its joints = trace columns)
    "command": ("theta_r", "command (rad)", (150, 150, 150), JOINT_NAMES),
    "actual": ("theta", "actual (rad)", (31, 119, 180), JOINT_NAMES),
    "error": ("e", "error (rad)", (214, 39, 40), JOINT_NAMES),
    "tau": ("tau", "motor torque (N m)", (44, 160, 44), JOINT_NAMES),
    "disturbance": ("disturbance", "disturbance torque (N m)", (140, 86, 75), MOTORS),
    "s": ("s", "sliding variable s", (148, 103, 189), MOTORS),
    "epsilon": ("epsilon", "epsilon", (255, 127, 14), MOTORS),
}
RUN_SCALAR_ENTITIES: dict[str, tuple[str, ...]] = {
    "joints/angle": ("command", "actual"),
    "joints/error": ("error",),
    "joints/torque": ("tau", "disturbance"),
    "joints/sliding": ("s", "epsilon"),
}
"""The run's 1 kHz scalar entities and the quantities each holds, plotted together.

Each entity's Scalars hold, per row, one instance per (quantity, joint): the quantities in
this order, each over its joints (JOINT_NAMES, or MOTORS for disturbance, s and epsilon) in
order; see :func:`series_layout`. Plus ``loop_closure`` (m), one series.
"""


def series_layout(entity: str) -> list[tuple[str, str]]:
    """(quantity, joint) of each instance of a run's scalar entity, in instance order."""
    return [(q, j) for q in RUN_SCALAR_ENTITIES[entity] for j in _QUANTITIES[q][3]]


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
    rec: rr.RecordingStream,
    entity: str,
    names: str | Sequence[str],
    colours: tuple[int, int, int] | Sequence[tuple[int, int, int]],
) -> None:
    """Static SeriesLines of an entity: a name and a colour per series (instance)."""
    names = [names] if isinstance(names, str) else list(names)
    rgb: list[Any] = [colours] * len(names) if isinstance(colours[0], int) else list(colours)
    rec.log(
        entity,
        rr.SeriesLines(names=names, colors=rgb, widths=[1.5] * len(names)),
        static=True,
    )


def _send_scalars(
    rec: rr.RecordingStream, entity: str, times: rr.TimeColumn, values: np.ndarray
) -> None:
    """Every sample of an entity's series in one send_columns call.

    ``values`` (n,) is one series (one scalar a row); (n, k) is k series, the k scalars of a
    row being the instances of its Scalars batch (one chunk, one time and row-id column for all).
    """
    values = np.asarray(values, dtype=np.float64)
    k = 1 if values.ndim == 1 else values.shape[1]
    flat = np.ascontiguousarray(values).reshape(-1)
    offsets = np.arange(0, len(flat) + 1, k, dtype=np.int32)
    column = rr.ComponentColumn(
        rr.Scalars.descriptor_scalars(), rr.components.ScalarBatch(flat), offsets=offsets
    )
    rec.send_columns(entity, indexes=[times], columns=[column])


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

    The scene's chunks are built once per process for a model (keyed by the model's geometry,
    so an edited model gets a new scene) and re-sent to each recording, each with a fresh
    chunk id.

    Returns:
        The geom entity paths, in geom order.
    """
    chunks, paths = _scene(model)
    rec.send_chunks([c.with_entity_path(c.entity_path) for c in chunks])
    return list(paths)


_PREPARED: dict[Any, Any] = {}
"""Chunks prepared once per process: scenes by model fingerprint, blueprints by arguments."""
_PREPARED_LIMIT = 16


def _prepared(key: Any, make: Callable[[], Any]) -> Any:
    if key not in _PREPARED:
        while len(_PREPARED) >= _PREPARED_LIMIT:
            del _PREPARED[next(iter(_PREPARED))]
        _PREPARED[key] = make()
    return _PREPARED[key]


def _logged_chunks(log: Callable[[rr.RecordingStream], None]) -> list[rr.chunk.Chunk]:
    """The chunks that ``log`` logs to a recording (a throwaway one, through a temporary file)."""
    with tempfile.TemporaryDirectory(prefix="trimule-rrd-") as tmp:
        path = Path(tmp) / "prepared.rrd"
        rec = new_recording()
        rec.save(path)
        try:
            with catch_and_log_exceptions(context="trimule_mj.record.recording", strict=True):
                log(rec)
            rec.flush()
        finally:
            rec.disconnect()
        reader = rr.chunk.RrdReader(path)
        chunks = reader.stream(store=reader.recordings()[0]).to_chunks()
    return [c for c in chunks if not c.entity_path.lstrip("/").startswith("__")]


_SCENE_ARRAYS = (
    "geom_type geom_size geom_rgba geom_pos geom_quat geom_group geom_bodyid geom_matid "
    "geom_dataid geom_aabb mat_rgba mesh_vertadr mesh_vertnum mesh_faceadr mesh_facenum "
    "mesh_vert mesh_face hfield_nrow hfield_ncol hfield_size hfield_adr hfield_data "
    "name_bodyadr name_geomadr"
).split()


def _model_fingerprint(model: mujoco.MjModel) -> bytes:
    """A digest of everything :func:`log_robot_scene` reads from the model."""
    digest = hashlib.blake2b(digest_size=16)
    for name in _SCENE_ARRAYS:
        arr = np.ascontiguousarray(getattr(model, name))
        digest.update(f"{name}{arr.dtype}{arr.shape}".encode())
        digest.update(arr.tobytes())
    digest.update(np.asarray(model.opt.gravity, dtype=float).tobytes())
    digest.update(bytes(model.names))
    return digest.digest()


def _scene(model: mujoco.MjModel) -> tuple[list[rr.chunk.Chunk], tuple[str, ...]]:
    """The scene's static chunks and geom entity paths (prepared once per model)."""

    def make() -> tuple[list[rr.chunk.Chunk], tuple[str, ...]]:
        paths: list[str] = []
        return _logged_chunks(lambda rec: paths.extend(_log_scene(rec, model))), tuple(paths)

    return _prepared(("scene", _model_fingerprint(model)), make)  # type: ignore[no-any-return]


def _log_scene(rec: rr.RecordingStream, model: mujoco.MjModel) -> list[str]:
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
    """(xpos (K, nbody, 3), xquat (K, nbody, 4) wxyz, site_xpos (K, nsites, 3)) per row.

    What ``mujoco.mj_kinematics`` computes for each row, done for all rows at once in numpy
    (:func:`_kinematics_vectorised`) when the model allows it, else row by row.
    """
    qpos_rows = np.asarray(qpos_rows, dtype=np.float64)
    if qpos_rows.ndim != 2 or qpos_rows.shape[1] != model.nq:
        raise InputError(f"qpos rows must be (N, {model.nq}), got {qpos_rows.shape}")
    site_ids = np.asarray(list(sites), dtype=int)
    if _vectorisable(model):
        return _kinematics_vectorised(model, qpos_rows, site_ids)
    return _kinematics_loop(model, qpos_rows, site_ids)


def _kinematics_loop(
    model: mujoco.MjModel, qpos_rows: np.ndarray, sites: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_kinematics` by ``mujoco.mj_kinematics`` on a private MjData, row by row."""
    data = mujoco.MjData(model)
    k = len(qpos_rows)
    xpos = np.empty((k, model.nbody, 3))
    xquat = np.empty((k, model.nbody, 4))
    site_xpos = np.empty((k, len(sites), 3))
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


_JNT = mujoco.mjtJoint


def _vectorisable(model: mujoco.MjModel) -> bool:
    """No mocap bodies (their pose lives in MjData), only free/ball/slide/hinge joints."""
    return model.nmocap == 0 and all(
        int(t) in (_JNT.mjJNT_FREE, _JNT.mjJNT_BALL, _JNT.mjJNT_SLIDE, _JNT.mjJNT_HINGE)
        for t in model.jnt_type
    )


def _right_product(b: np.ndarray) -> np.ndarray:
    """M (4, 4) with ``M @ q`` the Hamilton product q b (mju_mulQuat) of wxyz columns q."""
    w, x, y, z = (float(c) for c in b)
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


_PAIRS = np.triu_indices(4)
"""The 10 products q_i q_j (i <= j) of a quaternion's components, as rows i and j."""


def _rotation_form(v: np.ndarray) -> np.ndarray:
    """T (3, 10) with ``T @ pairs(q)`` = v rotated by the unit wxyz quaternion q.

    The rotation matrix of a unit quaternion is a quadratic form in (w, x, y, z); applied to
    a constant v it is linear in the 10 products q_i q_j (:func:`_pairs`), so one matrix
    product rotates v for every row (mju_rotVecQuat, up to rounding).
    """
    a, b, c = (float(x) for x in v)
    t = np.zeros((4, 4, 3))
    t[0, 0], t[1, 1], t[2, 2], t[3, 3] = (a, b, c), (a, -b, -c), (-a, b, -c), (-a, -b, c)
    t[0, 1], t[0, 2], t[0, 3] = (0, -2 * c, 2 * b), (2 * c, 0, -2 * a), (-2 * b, 2 * a, 0)
    t[1, 2], t[1, 3], t[2, 3] = (2 * b, 2 * a, 0), (2 * c, 0, 2 * a), (0, 2 * c, 2 * b)
    return np.ascontiguousarray(t[_PAIRS].T)


def _pairs(q: np.ndarray) -> np.ndarray:
    """Quaternions as columns (4, K) -> their component products q_i q_j, i <= j (10, K)."""
    return q[_PAIRS[0]] * q[_PAIRS[1]]


def _normalise(q: np.ndarray) -> np.ndarray:
    """Quaternion columns (4, K) scaled to unit norm (mju_normalize4: null -> identity)."""
    norm = np.sqrt(np.einsum("ik,ik->k", q, q))
    small = norm < mujoco.mjMINVAL
    if small.any():
        q, norm = q.copy(), norm.copy()
        q[:, small], norm[small] = np.array([[1.0], [0.0], [0.0], [0.0]]), 1.0
    return q / norm


_KINEMATIC_ARRAYS = (
    "body_parentid body_jntadr body_jntnum body_pos body_quat jnt_type jnt_qposadr jnt_axis "
    "jnt_pos qpos0 site_bodyid site_pos"
).split()


def _kinematic_plan(model: mujoco.MjModel) -> list[tuple[Any, ...]]:
    """Per body (from 1): its parent and the constant maps of its tree-walk step (made once).

    ``("free", parent, qpos address)`` or ``("tree", parent, body_pos form, body_quat
    product, joints)`` with each joint ``(type, qpos address, axis form, anchor form, hinge
    product)`` (see :func:`_rotation_form`, :func:`_right_product`).
    """

    def make() -> list[tuple[Any, ...]]:
        plan: list[tuple[Any, ...]] = []
        for b in range(1, model.nbody):
            pid = int(model.body_parentid[b])
            jnt0, njnt = int(model.body_jntadr[b]), int(model.body_jntnum[b])
            if njnt and int(model.jnt_type[jnt0]) == _JNT.mjJNT_FREE:
                plan.append(("free", pid, int(model.jnt_qposadr[jnt0])))
                continue
            joints = []
            for jid in range(jnt0, jnt0 + njnt):
                axis = np.asarray(model.jnt_axis[jid], dtype=float)
                joints.append(
                    (
                        int(model.jnt_type[jid]),
                        int(model.jnt_qposadr[jid]),
                        _rotation_form(axis),
                        _rotation_form(model.jnt_pos[jid]),
                        _right_product(np.concatenate([[0.0], axis])),
                    )
                )
            plan.append(
                (
                    "tree",
                    pid,
                    _rotation_form(model.body_pos[b]),
                    _right_product(model.body_quat[b]),
                    joints,
                )
            )
        return plan

    digest = hashlib.blake2b(digest_size=16)
    for name in _KINEMATIC_ARRAYS:
        digest.update(np.ascontiguousarray(getattr(model, name)).tobytes())
    return _prepared(("kinematics", digest.digest()), make)  # type: ignore[no-any-return]


def _kinematics_vectorised(
    model: mujoco.MjModel, qpos_rows: np.ndarray, sites: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_kinematics` for all rows at once: mj_kinematics' tree walk, body by body.

    Follows MuJoCo's ``mj_kinematics`` (engine_core_smooth.c): a body's frame is its
    parent's composed with body_pos/body_quat, then its joints in order (slide: along the
    axis by q - qpos0; hinge: about the axis through the anchor by q - qpos0; ball: by the
    normalised qpos quaternion; free: the qpos pose itself), the quaternion normalised last.
    Each step is a few numpy operations on all K rows at once (positions (3, K), quaternions
    (4, K); rotations of constant vectors as linear maps of the quaternion's products,
    products with constant quaternions as 4x4 matrices), so the cost hardly grows with K.
    """
    k = len(qpos_rows)
    q_cols = np.ascontiguousarray(qpos_rows.T)
    dq = q_cols - np.asarray(model.qpos0)[:, None]
    pos_of = [np.zeros((3, k))]
    quat_of = [np.zeros((4, k))]
    quat_of[0][0] = 1.0
    pairs_of = [_pairs(quat_of[0])]
    for step in _kinematic_plan(model):
        pid = step[1]
        if step[0] == "free":
            adr = step[2]
            pos = q_cols[adr : adr + 3].copy()
            quat = _normalise(q_cols[adr + 3 : adr + 7])
        else:
            _, _, pos_form, quat_product, joints = step
            pos = pos_of[pid] + pos_form @ pairs_of[pid]
            quat = quat_product @ quat_of[pid]
            pq = _pairs(quat) if joints else None
            for kind, adr, axis_form, anchor_form, hinge_product in joints:
                if kind == _JNT.mjJNT_SLIDE:
                    pos = pos + (axis_form @ pq) * dq[adr]
                    continue
                anchor = anchor_form @ pq + pos
                if kind == _JNT.mjJNT_HINGE:  # q (cos h, sin h axis) = cos h q + sin h q (0, axis)
                    half = 0.5 * dq[adr]
                    quat = np.cos(half) * quat + np.sin(half) * (hinge_product @ quat)
                else:  # ball
                    quat = _quat_products(quat, _normalise(q_cols[adr : adr + 4]))
                pq = _pairs(quat)
                pos = anchor - anchor_form @ pq
            quat = _normalise(quat)
        pos_of.append(pos)
        quat_of.append(quat)
        pairs_of.append(_pairs(quat))
    site_xpos = np.empty((k, len(sites), 3))
    for i, sid in enumerate(sites):
        body = int(model.site_bodyid[sid])
        tip = pos_of[body] + _rotation_form(model.site_pos[sid]) @ pairs_of[body]
        site_xpos[:, i] = tip.T
    xpos = np.ascontiguousarray(np.stack(pos_of).transpose(2, 0, 1))
    xquat = np.ascontiguousarray(np.stack(quat_of).transpose(2, 0, 1))
    return xpos, xquat, site_xpos


def _quat_products(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a b of quaternion columns (4, K) (mju_mulQuat)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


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
    (:func:`trimule_mj.model.kinematics.wrist_frames`, vectorised).

    Raises:
        ConvergenceError: the forward kinematics failed.
    """
    from trimule_mj.errors import ConvergenceError
    from trimule_mj.model.compiled import forward_kinematics_fast, pack_parameters
    from trimule_mj.parameters import TRIMULE as P

    theta_r = np.asarray(theta_r, dtype=np.float64).reshape(-1, 5)
    pvec = pack_parameters(P)
    r = P.workspace_centre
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
        _scalar_style(rec, entity, names, colours)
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
        for chunk in _logged_chunks(_log_run_styles):
            by_entity.setdefault(chunk.entity_path.lstrip("/"), []).append(chunk)
        return by_entity

    styles = _prepared(("run styles",), make)
    rec.send_chunks([c.with_entity_path(c.entity_path) for e in entities for c in styles[e]])


def _log_traces(rec: rr.RecordingStream, traces: Mapping[str, np.ndarray]) -> None:
    times = _time_column(traces["t"])
    series = _run_series(traces)
    for entity, values in series:
        _send_scalars(rec, entity, times, values)
    _send_run_styles(rec, [entity for entity, _ in series])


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
    sub = decimation_indices(t, trail_rate_hz)  # row k holds the whole trail up to its time
    rec.send_columns(
        "world/tool_tip/trail", indexes=[_time_column(t[sub])], columns=_growing_strips(tip[sub])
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


def _joint_view(name: str, entity: str, joint: str) -> rrb.TimeSeriesView:
    """A plot of one joint's series of a run's scalar entity, its other series hidden.

    A view default, ``visible_series`` true at the joint's instances (:func:`series_layout`),
    picks them (the entity logs no visible_series of its own); the hidden series stay in
    the legend, where a click shows them.
    """
    visible = [j == joint for _, j in series_layout(entity)]
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=[f"+ /{entity}"],
        defaults=[rr.SeriesLines(visible_series=visible)],
    )


def _run_layout() -> rrb.Container:
    errors = [_joint_view(f"{j} error", "joints/error", j) for j in JOINT_NAMES]
    torques = [_joint_view(f"{j} torque", "joints/torque", j) for j in JOINT_NAMES]
    sliding = [
        _series_view("s, epsilon", ["joints/sliding"]),
        _series_view("loop closure", ["loop_closure"]),
    ]
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial3DView(name="TriMule", origin="/world", contents=["+ /world/**"]),
            rrb.TextDocumentView(name="metrics", origin="/metrics"),
            row_shares=[3, 1],
        ),
        rrb.Vertical(*errors, name="tracking error"),
        rrb.Tabs(
            rrb.Vertical(*torques, name="torque"),
            _series_view("command / actual", ["joints/angle"]),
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
    variants: Sequence[str] = VARIANTS,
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


def _blueprint_chunks(
    active: str, plants: Sequence[str], variants: Sequence[str]
) -> list[rr.chunk.Chunk]:
    """The chunks of :func:`blueprint` (built once per process for its arguments).

    The SDK consumes a blueprint's in-memory storage when it sends it, so what is kept is
    the blueprint's chunks, read back from a blueprint file written once.
    """

    def make() -> list[rr.chunk.Chunk]:
        with tempfile.TemporaryDirectory(prefix="trimule-rbl-") as tmp:
            path = Path(tmp) / "trimule.rbl"
            blueprint(active, plants, variants).save(APPLICATION_ID, path)
            reader = rr.chunk.RrdReader(path)
            return reader.stream(store=reader.blueprints()[0]).to_chunks()

    key = ("blueprint", active, tuple(plants), tuple(variants))
    return _prepared(key, make)  # type: ignore[no-any-return]


def _blueprint_stream() -> rr.RecordingStream:
    """A new blueprint stream of the application (what ``rec.send_blueprint`` logs into).

    Its SDK threads start in the background: create it well before :func:`send_blueprint`
    uses it, and its in-memory sink is attached without waiting for them.
    """
    return rr.RecordingStream._from_native(
        rr.bindings.new_blueprint(
            application_id=APPLICATION_ID,
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )


def send_blueprint(
    rec: rr.RecordingStream,
    active: str = "run",
    plants: Sequence[str] = TORQUE_PLANTS,
    variants: Sequence[str] = VARIANTS,
    *,
    stream: rr.RecordingStream | None = None,
) -> None:
    """Send :func:`blueprint` to ``rec``, active and default (as ``rec.send_blueprint`` does).

    Its chunks are prepared once per process (:func:`_blueprint_chunks`) and streamed, with
    fresh chunk ids, into ``stream`` (a fresh :func:`_blueprint_stream`, used once, by
    default), whose in-memory storage is then sent to ``rec``.
    """
    chunks = _blueprint_chunks(active, plants, variants)
    stream = _blueprint_stream() if stream is None else stream
    storage = stream.memory_recording().storage
    stream.send_chunks([c.with_entity_path(c.entity_path) for c in chunks])
    rr.bindings.send_blueprint(storage, True, True, recording=rec.to_native())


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
        with catch_and_log_exceptions(context="trimule_mj.record.recording", strict=True):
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
        traces, metrics: of a :class:`trimule_mj.sim.closed_loop.RunResult`.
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
        bp_stream = _blueprint_stream()  # its threads start while the rest is logged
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
        send_blueprint(rec, "run", stream=bp_stream)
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
        bp_stream = _blueprint_stream()  # its threads start while the rest is logged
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
        send_blueprint(rec, "torques", plants, variants, stream=bp_stream)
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
            every row has the same number of numbers (one scalar a row gives (n,), k scalars
            a row (n, k)), else a list of rows.
        static: {component: value of the last static row}.
    """

    path: str
    sim_time: np.ndarray
    sim_time_ns: np.ndarray
    values: dict[str, Any] = field(default_factory=dict)
    static: dict[str, Any] = field(default_factory=dict)

    @property
    def scalars(self) -> np.ndarray:
        """The Scalars:scalars values: (n,) for one series, (n, k) for k (see series_layout)."""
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


def chunk_ids(path: str | os.PathLike[str]) -> list[str]:
    """The ids of the chunks of an .rrd's recording (not its blueprint), in file order."""
    reader = rr.chunk.RrdReader(check_recording_file(path))
    stores = reader.recordings()
    return [c.id for c in reader.stream(store=stores[0])] if stores else []


def read_blueprint(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """The first blueprint an .rrd holds: per blueprint entity, its components' last values.

    Entity paths without the leading "/" (``view/<id>``, ``view/<id>/ViewContents``,
    ``view/<id>/defaults``, ``container/<id>``, ...); empty if the file holds no blueprint.

    Raises:
        InputError: the file is missing, unreadable or not an .rrd.
    """
    path = check_recording_file(path)
    reader = rr.chunk.RrdReader(path)
    stores = reader.blueprints()
    out: dict[str, dict[str, Any]] = {}
    if not stores:
        return out
    for chunk in reader.stream(store=stores[0]):
        batch = chunk.to_record_batch()
        skip = set(chunk.timeline_names)
        for i, f in enumerate(batch.schema):
            if f.name in skip or f.name.startswith("rerun.controls"):
                continue
            vals = _column_values(batch.column(i))
            if len(vals):
                out.setdefault(chunk.entity_path.lstrip("/"), {})[f.name] = vals[-1]
    return out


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
