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
from trimule_mj.record.chunks import decimation_indices, time_column
from trimule_mj.record.scene import body_entity, xyzw

POSE_RATE_HZ = 100.0
"""Default rate of the body poses and the tool-tip point (decimated from the 1 kHz rows)."""


def body_poses(
    model: mujoco.MjModel, qpos_rows: np.ndarray, sites: Sequence[int] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World poses of every body and positions of ``sites`` at each row of ``qpos_rows``.

    ``mujoco.mj_kinematics`` on a scratch MjData, row by row (about 1.5 us a row for the
    TriMule, copies included: the 1,601 rows of a 16 s run logged at 100 Hz take 2-3 ms).

    Args:
        model: the compiled model.
        qpos_rows: (K, nq) joint positions (m, rad; quaternions for free and ball joints).
        sites: ids of the sites whose positions to return.

    Returns:
        xpos (K, nbody, 3) (m), xquat (K, nbody, 4) (w, x, y, z), site_xpos (K, len(sites), 3)
        (m), all in the world frame.

    Raises:
        InputError: ``qpos_rows`` is not (K, nq).
    """
    qpos_rows = np.asarray(qpos_rows, dtype=np.float64)
    if qpos_rows.ndim != 2 or qpos_rows.shape[1] != model.nq:
        raise InputError(f"qpos rows must be (N, {model.nq}), got {qpos_rows.shape}")
    site_ids = np.asarray(list(sites), dtype=int)
    data = mujoco.MjData(model)
    # Each row's results are kept as bytes: a C buffer's tobytes() is the cheapest copy there
    # is from Python (a numpy slice assignment per row costs over twice as much), and the
    # views of MjData are fetched once (each attribute access builds a new numpy view).
    d_qpos, d_xpos, d_xquat, d_site = data.qpos, data.xpos, data.xquat, data.site_xpos
    pos_rows: list[bytes] = []
    quat_rows: list[bytes] = []
    site_rows: list[bytes] = []
    keep_pos, keep_quat, keep_site = pos_rows.append, quat_rows.append, site_rows.append
    pos_bytes, quat_bytes, site_bytes = d_xpos.tobytes, d_xquat.tobytes, d_site.tobytes
    want_sites = len(site_ids) > 0
    kinematics = mujoco.mj_kinematics
    for q in qpos_rows:
        d_qpos[:] = q
        kinematics(model, data)
        keep_pos(pos_bytes())
        keep_quat(quat_bytes())
        if want_sites:
            keep_site(site_bytes())
    k = len(qpos_rows)
    xpos = np.frombuffer(bytearray().join(pos_rows)).reshape(k, model.nbody, 3)
    xquat = np.frombuffer(bytearray().join(quat_rows)).reshape(k, model.nbody, 4)
    if want_sites:
        all_sites = np.frombuffer(bytearray().join(site_rows)).reshape(k, model.nsite, 3)
        site_xpos = all_sites[:, site_ids]
    else:
        site_xpos = np.empty((k, 0, 3))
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
