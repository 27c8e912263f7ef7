"""The tool tip of a run: the plant's from its recorded joint positions, against the path's.

Machining judges a run by where the tool went, not by the motor angles: the error of the tip
against the reference tip at the same instant, its distance from the reference curve (the
contour error, what the workpiece shows) and the tilt of the tool axis. See docs/metrics.md.
"""

from __future__ import annotations

import weakref

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from trimule_mj.path.motion import Trajectory
from trimule_mj.plant.probe import kinematics_of_rows

TIP_SITE = "tool_tip"
"""The plant's tool-tip site; the tool axis is its frame's z axis (spindle towards tip)."""
CONTOUR_STEP = 1.0e-4
"""Time step of the reference polyline for the contour error (s): a tenth of the control
period, so its chords sit within round-off of the curve at the path's speeds."""
CONTOUR_CANDIDATES = 4
"""Nearest polyline vertices whose adjacent segments are searched for the closest point."""


def plant_tool_tip(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool-tip position (m) and tool axis (unit) of each recorded plant state.

    MuJoCo's own forward kinematics of every row of ``qpos``
    (:func:`trimule_mj.plant.probe.kinematics_of_rows`), read at the site :data:`TIP_SITE`.

    Args:
        model: the plant model the states belong to.
        qpos: (n, nq) joint positions (m, rad).

    Returns:
        (tip, axis): (n, 3) positions in the world frame (m) and (n, 3) unit tool axes.
    """
    _, _, site_xpos, site_xmat = kinematics_of_rows(model, qpos, [model.site(TIP_SITE).id],
                                                    bodies=False)  # fmt: skip
    tip = site_xpos[:, 0]
    axis = site_xmat[:, 0, :, 2]
    return tip, axis


def reference_polyline(trajectory: Trajectory, step: float = CONTOUR_STEP) -> np.ndarray:
    """The reference tool-tip curve sampled every ``step`` seconds over the whole path (m)."""
    n = int(np.ceil(trajectory.duration / step)) + 1
    t = np.linspace(trajectory.start_time, trajectory.end_time, n)
    return trajectory.tool_tip(t)


_POLYLINES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _cached_polyline(trajectory: Trajectory) -> tuple[np.ndarray, cKDTree]:
    """The trajectory's reference polyline and its k-d tree, built once per trajectory."""
    if trajectory not in _POLYLINES:
        polyline = reference_polyline(trajectory)
        _POLYLINES[trajectory] = (polyline, cKDTree(polyline))
    return _POLYLINES[trajectory]


def distance_to_polyline(
    points: np.ndarray, polyline: np.ndarray, tree: cKDTree | None = None
) -> np.ndarray:
    """Distance (m) of each point to the polyline through ``polyline``'s vertices.

    The closest point is searched on the segments next to the :data:`CONTOUR_CANDIDATES`
    nearest vertices (a k-d tree over the vertices).

    Args:
        points: (n, 3) points (m). polyline: (m, 3) vertices in order, m >= 2 (m).
        tree: a k-d tree over ``polyline`` (built here if None).
    """
    tree = cKDTree(polyline) if tree is None else tree
    k = min(CONTOUR_CANDIDATES, len(polyline))
    _, nearest = tree.query(points, k=k)
    nearest = np.asarray(nearest).reshape(len(points), k)
    best = np.full(len(points), np.inf)
    last = len(polyline) - 2
    for column in range(k):
        for shift in (-1, 0):
            seg = np.clip(nearest[:, column] + shift, 0, last)
            a, b = polyline[seg], polyline[seg + 1]
            ab = b - a
            length2 = np.einsum("ij,ij->i", ab, ab)
            u = np.einsum("ij,ij->i", points - a, ab) / np.where(length2 > 0, length2, 1.0)
            foot = a + np.clip(u, 0.0, 1.0)[:, None] * ab
            best = np.minimum(best, np.linalg.norm(points - foot, axis=1))
    return best


def axis_angle(axis: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Angle (rad) between each unit axis (n, 3) and the reference axis (3,) or (n, 3).

    .. math:: \\alpha = \\operatorname{atan2}(\\lVert a \\times t \\rVert, a \\cdot t)
    """
    ref = np.broadcast_to(reference, axis.shape)
    cross = np.linalg.norm(np.cross(axis, ref), axis=1)
    return np.arctan2(cross, np.einsum("ij,ij->i", axis, ref))


def tool_tip_metrics(tip: np.ndarray, axis: np.ndarray, t: np.ndarray,
                     trajectory: Trajectory) -> tuple[dict[str, float], np.ndarray]:  # fmt: skip
    """The tool-tip metrics of a run (µm, µrad) and the reference tip (n, 3) (m).

    Args:
        tip: (n, 3) plant tool tip (m). axis: (n, 3) plant tool axis. t: (n,) tick times (s).
        trajectory: the reference: ``tool_tip(t)`` and ``tool_axis``.

    Returns:
        ({tip_rmse_um, tip_max_um, contour_rmse_um, contour_max_um, axis_rmse_urad}, tip_r).
    """
    tip_r = trajectory.tool_tip(t)
    position = np.linalg.norm(tip - tip_r, axis=1)
    contour = distance_to_polyline(tip, *_cached_polyline(trajectory))
    tilt = axis_angle(axis, trajectory.tool_axis)
    metrics = {
        "tip_rmse_um": float(1e6 * np.sqrt(np.mean(position**2))),
        "tip_max_um": float(1e6 * np.max(position)),
        "contour_rmse_um": float(1e6 * np.sqrt(np.mean(contour**2))),
        "contour_max_um": float(1e6 * np.max(contour)),
        "axis_rmse_urad": float(1e6 * np.sqrt(np.mean(tilt**2))),
    }
    return metrics, tip_r
