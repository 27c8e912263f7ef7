"""The tool tip of a run: the plant's as the ticks recorded it, against the path's.

Machining judges a run by where the tool went, not by the motor angles: the error of the tip
against the reference tip at the same instant, its distance from the reference curve (the
contour error, what the workpiece shows) and the tilt of the tool axis. See docs/metrics.md.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from trimule_mj.path.program import Reference
from trimule_mj.plant.probe import kinematics_of_rows

TIP_SITE = "tool_tip"
"""The plant's tool-tip site; the tool axis is its frame's z axis (spindle towards tip)."""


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
    _, _, site_xpos, site_xmat = kinematics_of_rows(
        model, qpos, [model.site(TIP_SITE).id], bodies=False
    )
    tip = site_xpos[:, 0]
    axis = site_xmat[:, 0, :, 2]
    return tip, axis


def axis_angle(axis: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Angle (rad) between each unit axis (n, 3) and the reference axis (3,) or (n, 3).

    .. math:: \\alpha = \\operatorname{atan2}(\\lVert a \\times t \\rVert, a \\cdot t)
    """
    ref = np.broadcast_to(reference, axis.shape)
    cross = np.linalg.norm(np.cross(axis, ref), axis=1)
    return np.arctan2(cross, np.einsum("ij,ij->i", axis, ref))


def tool_tip_errors(
    tip: np.ndarray,
    axis: np.ndarray,
    t: np.ndarray,
    trajectory: Reference,
    tip_r: np.ndarray | None,
) -> dict[str, np.ndarray]:
    """The per-tick tool-tip errors of a run: ``position`` (distance to the reference tip at
    the same instant, m), ``contour`` (distance of the cutting point, the tip of the tool in
    effect, to the programmed curve, m) and ``tilt`` (angle of the plant's axis from the
    reference axis, rad), each (n,).

    Args:
        tip: (n, 3) plant tool tip (m). axis: (n, 3) plant tool axis. t: (n,) tick times (s).
        trajectory: the reference: ``tool_tip(t)``, ``tool_axes(t)`` and ``contour_distance``.
        tip_r: ``trajectory.tool_tip(t)`` if already sampled (n, 3) (m), else None.
    """
    tip_r = trajectory.tool_tip(t) if tip_r is None else tip_r
    offsets = getattr(trajectory, "tool_offsets", None)  # G43 H: the cutting point's offset
    cutting = tip if offsets is None else tip + offsets(t)[:, None] * axis
    return {
        "position": np.linalg.norm(tip - tip_r, axis=1),
        "contour": trajectory.contour_distance(cutting),
        "tilt": axis_angle(axis, trajectory.tool_axes(t)),
    }


def tool_tip_metrics(errors: dict[str, np.ndarray], window: Any) -> dict[str, float]:
    """{tip_rmse_um, tip_max_um, contour_rmse_um, contour_max_um, axis_rmse_urad} of the
    :func:`tool_tip_errors` over one window (an index array, mask or slice; not empty)."""
    position, contour, tilt = errors["position"], errors["contour"], errors["tilt"]
    return {
        "tip_rmse_um": float(1e6 * np.sqrt(np.mean(position[window] ** 2))),
        "tip_max_um": float(1e6 * np.max(position[window])),
        "contour_rmse_um": float(1e6 * np.sqrt(np.mean(contour[window] ** 2))),
        "contour_max_um": float(1e6 * np.max(contour[window])),
        "axis_rmse_urad": float(1e6 * np.sqrt(np.mean(tilt[window] ** 2))),
    }
