"""Body poses on the sim_time timeline, from MuJoCo's own forward kinematics.

Each body ``world/robot/<body>`` (not the fixed world body) gets a Transform3D per logged row:
its world pose (xpos, xquat) as ``mujoco.mj_kinematics`` computes it from the row's qpos.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import rerun as rr

from trimule_mj.errors import InputError
from trimule_mj.plant.probe import kinematics_of_rows
from trimule_mj.record.chunks import decimation_indices, time_column
from trimule_mj.record.scene import body_entity, xyzw

POSE_RATE_HZ = 100.0
"""Default rate of the body poses and the tool-tip point (decimated from the 1 kHz rows)."""


def body_poses(
    model: mujoco.MjModel, qpos_rows: np.ndarray, sites: Sequence[int] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World poses of every body and positions of ``sites`` at each row of ``qpos_rows``:
    xpos (K, nbody, 3) (m), xquat (K, nbody, 4) (w, x, y, z), site_xpos (K, len(sites), 3)
    (m), from :func:`trimule_mj.plant.probe.kinematics_of_rows` (the 1,601 rows of a 16 s run
    logged at 100 Hz take 2-3 ms).

    Raises:
        InputError: ``qpos_rows`` is not (K, nq).
    """
    xpos, xquat, site_xpos, _ = kinematics_of_rows(model, qpos_rows, sites)
    return xpos, xquat, site_xpos


def send_body_poses(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    t: np.ndarray,
    xpos: np.ndarray,
    xquat: np.ndarray,
) -> None:
    """Send the poses of :func:`body_poses` at times ``t`` (K,) (s), one call per body."""
    times = time_column(t)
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
                    rr.components.RotationQuatBatch(xyzw(xquat[:, b])),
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
    """Log every body's world pose on sim_time, decimated to ``rate_hz`` (Hz).

    Poses (xpos, xquat) come from ``mujoco.mj_kinematics`` (:func:`body_poses`); one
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
    xpos, xquat, _ = body_poses(model, np.asarray(qpos_rows)[idx])
    send_body_poses(rec, model, t[idx], xpos, xquat)
    return idx


def log_static_pose(rec: rr.RecordingStream, model: mujoco.MjModel, qpos: np.ndarray) -> None:
    """Log every body's pose at one state ``qpos`` (nq,), static (a still robot)."""
    xpos, xquat, _ = body_poses(model, np.asarray(qpos, dtype=float).reshape(1, -1))
    for b in range(1, model.nbody):
        rec.log(
            body_entity(model, b),
            rr.Transform3D(
                translation=xpos[0, b], quaternion=rr.Quaternion(xyzw=xyzw(xquat[0, b]))
            ),
            static=True,
        )
