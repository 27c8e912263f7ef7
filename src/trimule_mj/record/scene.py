"""The robot's static scene: MJCF visual geoms as Rerun archetypes, named after their bodies.

One entity per visual geom (groups 0..2, what MuJoCo's own viewer shows by default) at
``world/robot/<body>/<geom>`` with a static Transform3D (the geom in its body's frame) and its
shape; a geom without a name is ``<body>_<k>``, the k-th geom of its body. ``world`` is
MuJoCo's world body: its geoms (the floor, the fixed base) are ``world/<geom>``, and it holds
the view coordinates (up = -gravity). The bodies' own entities get their poses from
:mod:`trimule_mj.record.poses`. A model's scene is logged once per
process into chunks, keyed by the model's geometry, and re-sent to each recording.
"""

from __future__ import annotations

import hashlib
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from trimule_mj.record.chunks import fresh, logged_chunks, prepared

WORLD = "world"
"""Entity path of the world frame (MuJoCo's world body): view coordinates, fixed geoms."""
ROBOT_ROOT = "world/robot"
"""Entity path under which the moving bodies and their geoms are logged."""
VISUAL_GROUP_LIMIT = 3
"""Geoms of groups 0..2 are visual: the ones MuJoCo's own viewer shows by default."""

PLANE_ALPHA = 64
"""Opacity (of 255) of planes: the tool cuts below the workpiece's surface (the floor plane),
and the paths it follows there must show through it."""

_GEOM = mujoco.mjtGeom
_DEFAULT_GEOM_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def _body_name(model: mujoco.MjModel, body: int) -> str:
    return model.body(body).name or f"body_{body}"


def body_entity(model: mujoco.MjModel, body: int) -> str:
    """Entity path of a body: ``world/robot/<body name or body_i>``; the world body: ``world``."""
    if body == 0:
        return WORLD
    return f"{ROBOT_ROOT}/{_part(_body_name(model, body))}"


def geom_entity(model: mujoco.MjModel, geom: int) -> str:
    """Entity path of a geom: ``<body entity>/<geom name>``; an unnamed one ``<body>_<k>``.

    ``k`` counts the body's geoms from 0 in model order (MuJoCo stores them contiguously,
    from ``body_geomadr``).
    """
    body = int(model.geom_bodyid[geom])
    name = model.geom(geom).name
    if not name:
        name = f"{_body_name(model, body)}_{geom - int(model.body_geomadr[body])}"
    return f"{body_entity(model, body)}/{_part(name)}"


def visual_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Indices of the visual geoms (group < VISUAL_GROUP_LIMIT), one scene entity each."""
    return np.flatnonzero(np.asarray(model.geom_group) < VISUAL_GROUP_LIMIT)


def xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z) as rerun's (x, y, z, w); any leading shape."""
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def _rgba8(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba]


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
    """The rerun archetype of geom ``g`` in its own frame (MuJoCo size conventions).

    Planes are drawn see-through (:data:`PLANE_ALPHA`).
    """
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
        see_through = [*colour[:3], min(colour[3], PLANE_ALPHA)]
        return rr.Boxes3D(half_sizes=[[hx, hy, 1e-4]], colors=[see_through], fill_mode="solid")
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
    their poses from :func:`trimule_mj.record.poses.log_body_poses` (world-body geoms need
    none). Also logs the world's view coordinates (up = -gravity).

    The scene's chunks are built once per process for a model (keyed by the model's geometry,
    so an edited model gets a new scene) and re-sent to each recording, each with a fresh
    chunk id.

    Returns:
        The geom entity paths, in geom order.
    """
    chunks, paths = _scene(model)
    rec.send_chunks(fresh(chunks))
    return list(paths)


_SCENE_ARRAYS = (
    "geom_type geom_size geom_rgba geom_pos geom_quat geom_group geom_bodyid geom_matid "
    "geom_dataid geom_aabb mat_rgba mesh_vertadr mesh_vertnum mesh_faceadr mesh_facenum "
    "mesh_vert mesh_face hfield_nrow hfield_ncol hfield_size hfield_adr hfield_data "
    "name_bodyadr name_geomadr body_geomadr"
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
        return logged_chunks(lambda rec: paths.extend(_log_scene(rec, model))), tuple(paths)

    return prepared(("scene", _model_fingerprint(model)), make)  # type: ignore[no-any-return]


def _log_scene(rec: rr.RecordingStream, model: mujoco.MjModel) -> list[str]:
    rec.log(WORLD, _view_coordinates(model), static=True)
    paths = []
    for g in visual_geom_ids(model):
        g = int(g)
        entity = geom_entity(model, g)
        rec.log(
            entity,
            rr.Transform3D(
                translation=model.geom_pos[g],
                quaternion=rr.Quaternion(xyzw=xyzw(model.geom_quat[g])),
            ),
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
