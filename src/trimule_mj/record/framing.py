"""What the viewer's views are set to from the data: the 3-D camera and the legends' corners.

The 3-D view's default camera (:func:`frame_points`) looks at the bounding sphere of what the
recording draws (every body over the run, the fixed geoms, the tool-tip and reference paths)
across its long horizontal axis, from above and a little along it, far enough that the whole
sphere fits the view. A plot's legend goes in the corner of the plot that its series cross
least (:func:`legend_corner`), so that it covers as little of the data as it can.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import rerun.blueprint as rrb

VIEW_FOV_RAD = math.radians(45.0)
"""Field of view framed: Rerun's eye has 55 deg vertically, less across a portrait view."""
MARGIN = 1.4
"""How much wider than the bounding sphere of the points the camera frames: the points are
body origins and path samples, and the bodies' geoms reach beyond them."""
LEGEND_BOX = 0.35
"""Fraction of the plot's width and height a legend covers at most, for the corner choice."""
CORNERS = (
    rrb.components.Corner2D.LeftTop,
    rrb.components.Corner2D.RightTop,
    rrb.components.Corner2D.LeftBottom,
    rrb.components.Corner2D.RightBottom,
)


@dataclass(frozen=True)
class Frame:
    """A 3-D view's eye: position, look target and up direction (m, world frame)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]

    def controls(self) -> rrb.EyeControls3D:
        """The view's EyeControls3D."""
        return rrb.EyeControls3D(position=self.eye, look_target=self.target, eye_up=self.up)


def up_vector(model: mujoco.MjModel) -> np.ndarray:
    """The world's up direction (unit, = -gravity; z without gravity)."""
    g = np.asarray(model.opt.gravity, dtype=float)
    if not np.any(g):
        return np.array([0.0, 0.0, 1.0])
    axis = int(np.argmax(np.abs(g)))
    up = np.zeros(3)
    up[axis] = -np.sign(g[axis])
    return up


def fixed_geom_points(model: mujoco.MjModel) -> np.ndarray:
    """Points on the bounding spheres of the world body's geoms, planes left out (m)."""
    pts = []
    for g in np.flatnonzero(np.asarray(model.geom_bodyid) == 0):
        if int(model.geom_type[g]) == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        r = float(model.geom_rbound[g])
        pts.append(np.asarray(model.geom_pos[g]) + r * np.vstack([np.eye(3), -np.eye(3)]))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def frame_points(points: np.ndarray, up: np.ndarray) -> Frame:
    """A camera that frames every point of ``points`` (K, 3) (m), ``up`` being up."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.max(np.linalg.norm(pts - centre, axis=1))), 1e-3)
    z = np.asarray(up, dtype=float) / np.linalg.norm(up)
    # Look at the long side of the scene: across its main horizontal axis, a little along it,
    # and from above.
    flat = (pts - centre) - np.outer((pts - centre) @ z, z)
    _, _, vt = np.linalg.svd(flat, full_matrices=False)
    along = vt[0] - (vt[0] @ z) * z
    along /= np.linalg.norm(along)
    across = np.cross(z, along)
    direction = across + 0.45 * along + 1.4 * z
    direction /= np.linalg.norm(direction)
    distance = MARGIN * radius / math.sin(0.5 * VIEW_FOV_RAD)
    eye = centre + distance * direction

    def r(v: np.ndarray) -> tuple[float, float, float]:
        return (round(float(v[0]), 4), round(float(v[1]), 4), round(float(v[2]), 4))

    return Frame(r(eye), r(centre), r(z))


def legend_corner(series: Sequence[np.ndarray]) -> rrb.components.Corner2D:
    """The plot corner the series (each (N,), over the same evenly spaced times) cross least.

    Each series is put on the unit square (time over [0, 1], values over their joint range),
    and the samples inside each corner's LEGEND_BOX x LEGEND_BOX square are counted.
    """
    ys = [np.asarray(s, dtype=float) for s in series if len(s)]
    finite = [y[np.isfinite(y)] for y in ys]
    if not any(len(f) for f in finite):
        return CORNERS[0]
    lo = min(float(f.min()) for f in finite if len(f))
    hi = max(float(f.max()) for f in finite if len(f))
    span = hi - lo if hi > lo else 1.0
    counts = np.zeros(4)
    for y in ys:
        u = np.linspace(0.0, 1.0, len(y))
        v = (y - lo) / span
        left, right = u <= LEGEND_BOX, u >= 1.0 - LEGEND_BOX
        top, bottom = v >= 1.0 - LEGEND_BOX, v <= LEGEND_BOX
        counts += [
            np.sum(left & top),
            np.sum(right & top),
            np.sum(left & bottom),
            np.sum(right & bottom),
        ]
    return CORNERS[int(np.argmin(counts))]
