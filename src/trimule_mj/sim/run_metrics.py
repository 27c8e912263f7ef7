"""The metrics of a closed-loop run, computed from its traces (metrics.json).

What each metric is, its unit, window and reduction, is declared once in
:mod:`trimule_mj.sim.metrics` (:data:`~trimule_mj.sim.metrics.METRICS`); this module computes
their values from a run's traces: :func:`compute_metrics`, the vibration residue
(:func:`vibration`), the chattering index, the motors' torque and speed checks and the
acceptance verdict.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from trimule_mj.sim.blocks import block_metrics
from trimule_mj.sim.metrics import (
    CHATTER_SKIP,
    CONTROL_DT,
    OVER_SUFFIXES,
    STEADY_AFTER,
    VIBRATION_WINDOW_S,
)

if TYPE_CHECKING:
    import mujoco

    from trimule_mj.path.program import Reference

__all__ = ["chattering_index", "compute_metrics", "motor_metrics", "vibration"]


def vibration(x: np.ndarray, dt: float = CONTROL_DT) -> np.ndarray:
    """(n, m) ticks -> (n - w + 1, m): ``x`` minus its centred moving average over
    :data:`VIBRATION_WINDOW_S` (w ticks, odd), rows where the whole window fits; the signal's
    units. An (n, m) with n < w gives (0, m)."""
    w = int(round(VIBRATION_WINDOW_S / dt)) | 1
    x = np.asarray(x, dtype=float)
    if len(x) < w:
        return np.zeros((0, x.shape[1]))
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    mean = (c[w:] - c[:-w]) / w
    return x[w // 2 : len(x) - w // 2] - mean


def chattering_index(
    tau: np.ndarray, t: np.ndarray, skip: float = CHATTER_SKIP
) -> np.ndarray | None:
    """Total variation of each motor torque per second after ``skip`` seconds (N m/s), or
    None when fewer than two ticks lie at t >= ``skip`` (a run too short for it: the index
    is undefined, not 0; :data:`CHATTERING_UNDEFINED` says why).

    .. math:: \\chi_i = \\frac{1}{t_{end} - t_0}\\sum_k |\\tau_{i,k+1} - \\tau_{i,k}|
    """
    keep = t >= skip
    if keep.sum() < 2:
        return None
    span = t[keep][-1] - t[keep][0]
    return np.sum(np.abs(np.diff(tau[keep], axis=0)), axis=0) / span


CHATTERING_UNDEFINED = (
    f"the run leaves fewer than two control ticks after the first {CHATTER_SKIP} s, "
    "which the chattering index skips"
)
"""Why a run's chattering index is undefined (``metrics["undefined"]["chattering"]``)."""
STEADY_UNDEFINED = f"the run is shorter than the {STEADY_AFTER} s they leave out"
"""Why a run's ``*_steady`` metrics are undefined (``metrics["undefined"]["steady metrics"]``)."""


def compute_metrics(
    traces: dict[str, np.ndarray],
    spec: Any,
    wall: float,
    model: mujoco.MjModel | None = None,
    trajectory: Reference | None = None,
    tip_axis: tuple[np.ndarray, np.ndarray] | None = None,
    tip_r: np.ndarray | None = None,
) -> dict[str, Any]:
    """The metrics of metrics.json from a run's traces (rad, N m/s, m, s; µm, µrad).

    Given the plant ``model`` and the reference ``trajectory`` (and a ``qpos`` trace), the
    tool-tip metrics are added (:func:`trimule_mj.sim.tooltip.tool_tip_metrics`: tip_rmse_um,
    tip_max_um, contour_rmse_um, contour_max_um, axis_rmse_urad) and ``traces`` gains ``tip``
    and ``tip_r``, the plant's and the reference tool tip (n, 3) (m).

    Args:
        traces: the run's traces (t, e, tau, loop_closure at least; qpos for the tool tip).
        spec: the run's :class:`~trimule_mj.sim.closed_loop.RunSpec` (names, seed, variant).
        wall: the run's wall time (s).
        model: the plant model the qpos trace belongs to; None: no tool-tip metrics.
        trajectory: the run's reference; None: no tool-tip metrics.
        tip_axis: the plant's tool tip (n, 3) (m) and tool axis (n, 3) as the run recorded
            them at every tick; None: computed from the qpos trace
            (:func:`trimule_mj.sim.tooltip.plant_tool_tip`, the same kinematics).
        tip_r: the reference tool tip at the ticks (n, 3) (m), as sampled with the reference;
            None: ``trajectory.tool_tip(t)``.
    """
    e = traces["e"]
    t = traces["t"]
    sim_time = float(len(t) * CONTROL_DT)
    undefined: dict[str, str] = {}
    chattering = chattering_index(traces["tau"][:, :3], t)
    if chattering is None:  # absent, with its reason: never a 0 that reads as smooth
        undefined["chattering"] = CHATTERING_UNDEFINED
    metrics: dict[str, Any] = {
        "controller": spec.controller,
        "disturbance": spec.disturbance,
        "seed": spec.seed,
        "variant": spec.variant,
        "plant": spec.plant,
        "settle_s": float(getattr(spec, "settle", 0.0)),
        "drive": "ideal" if getattr(spec, "drive", None) is None else spec.drive.name,
        "rmse_rad": np.sqrt(np.mean(e[:, :3] ** 2, axis=0)).tolist(),
        "rmse_rad_all": float(np.sqrt(np.mean(e[:, :3] ** 2))),
        "max_abs_err_rad": np.max(np.abs(e[:, :3]), axis=0).tolist(),
        "wrist_rmse_rad": np.sqrt(np.mean(e[:, 3:] ** 2, axis=0)).tolist(),
        **({} if chattering is None else {"chattering": chattering.tolist()}),
        "loop_closure_max_m": float(np.max(traces["loop_closure"])),
        "sim_time_s": sim_time,
        "wall_time_s": float(wall),
        "realtime_factor": float(sim_time / wall),
    }
    metrics.update(motor_metrics(traces, getattr(spec, "drive", None)))
    steady = t >= STEADY_AFTER
    if model is not None and trajectory is not None and "qpos" in traces:
        metrics.update(_tool_tip_entries(traces, model, trajectory, tip_axis, tip_r, steady))
    if "screw_force" in traces and steady.any():
        ripple = vibration(traces["screw_force"][steady])
        if len(ripple):
            metrics["screw_ripple_N"] = np.sqrt(np.mean(ripple**2, axis=0)).tolist()
    if getattr(spec, "drive", None) is not None:
        verdict(metrics, undefined)
    if steady.any():
        metrics["rmse_rad_all_steady"] = float(np.sqrt(np.mean(e[steady, :3] ** 2)))
        metrics["max_abs_err_rad_steady"] = np.max(np.abs(e[steady, :3]), axis=0).tolist()
    else:
        undefined["steady metrics"] = STEADY_UNDEFINED
    if undefined:
        metrics["undefined"] = undefined
    return metrics


ACCEPTANCE_UNDEFINED = "the run lacks {}, which an acceptance limit of its case bounds"
"""Why a servo run has no verdict (``metrics["undefined"]["accepted"]``)."""


def verdict(metrics: dict[str, Any], undefined: dict[str, str]) -> None:
    """Add a servo run's verdict against the acceptance limits to ``metrics`` (``accepted``,
    ``acceptance_failures``; :func:`trimule_mj.sim.acceptance.acceptance`), or, for a run that
    lacks a limited metric, the reason to ``undefined``."""
    from trimule_mj.sim.acceptance import acceptance, unjudged

    missing = unjudged(metrics)
    if missing:
        undefined["accepted"] = ACCEPTANCE_UNDEFINED.format(", ".join(missing))
        return
    ok, failures = acceptance(metrics)
    metrics["accepted"] = ok
    metrics["acceptance_failures"] = "; ".join(failures)


def motor_metrics(traces: Mapping[str, np.ndarray], drive: Any = None) -> dict[str, Any]:
    """The motor checks of a run's (motion) traces: each drive's RMS and peak torque (N m) of
    ``tau`` and top speed (rad/s; the per-tick difference of ``theta_rotor``, a servo plant's
    true rotor angles, else of ``theta``), and with a servo ``drive``'s motor table
    (:meth:`~trimule_mj.plant.drive.ServoDrive.motor_values`) the RMS over rated and the
    drives over rated or over speed, named by :data:`OVER_SUFFIXES` ``["drive"]``."""
    tau = np.asarray(traces["tau"], dtype=float)
    rms = np.sqrt(np.mean(tau**2, axis=0))
    out: dict[str, Any] = {
        "torque_rms_Nm": rms.tolist(),
        "torque_peak_Nm": np.max(np.abs(tau), axis=0).tolist(),
    }
    angle = traces.get("theta_rotor", traces.get("theta"))
    top = None
    if angle is not None and len(angle) > 1:  # a run's traces have them (a bare trace may not)
        top = np.max(np.abs(np.diff(np.asarray(angle, dtype=float), axis=0)), axis=0)
        top /= CONTROL_DT
        out["speed_max_rad_s"] = top.tolist()
    if drive is None:
        return out
    names = OVER_SUFFIXES["drive"]
    rated = np.asarray(drive.motor_values("rated_torque"))
    out["torque_rms_ratio"] = (rms / rated).tolist()
    peak = np.asarray(drive.motor_values("peak_torque"))
    out["torque_peak_ratio"] = (np.asarray(out["torque_peak_Nm"]) / peak).tolist()
    out["over_rated"] = " ".join(n for n, x in zip(names, rms > rated, strict=True) if x)
    if top is not None:
        fastest = np.asarray(drive.motor_values("max_speed"))
        out["over_speed"] = " ".join(n for n, x in zip(names, top > fastest, strict=True) if x)
    return out


def _tool_tip_entries(
    traces: dict[str, np.ndarray],
    model: mujoco.MjModel,
    trajectory: Reference,
    tip_axis: tuple[np.ndarray, np.ndarray] | None,
    tip_r: np.ndarray | None,
    steady: np.ndarray,
) -> dict[str, Any]:
    """The tool-tip metrics (whole run, steady window), a program's blocks and the tip's
    vibration, in metrics.json's order (:func:`compute_metrics`' arguments); ``traces`` gains
    ``tip``, ``tip_r`` and ``contour``."""
    from trimule_mj.sim.tooltip import plant_tool_tip, tool_tip_errors, tool_tip_metrics

    t = traces["t"]
    out: dict[str, Any] = {}
    tip, axis = plant_tool_tip(model, traces["qpos"]) if tip_axis is None else tip_axis
    tip_r = trajectory.tool_tip(t) if tip_r is None else tip_r
    errors = tool_tip_errors(tip, axis, t, trajectory, tip_r)
    out.update(tool_tip_metrics(errors, slice(None)))
    if steady.any():
        steady_metrics = tool_tip_metrics(errors, steady)
        out.update({f"{key}_steady": value for key, value in steady_metrics.items()})
    blocks = block_metrics(trajectory, t, errors)
    if blocks is not None:
        from trimule_mj.path.program import ProgramTrajectory

        assert isinstance(trajectory, ProgramTrajectory)
        out["planned_deviation_um"] = 1e6 * trajectory.planned_deviation()
        out["blocks"] = blocks
    traces["tip"], traces["tip_r"] = tip, tip_r
    traces["contour"] = errors["contour"]
    if steady.any():
        shake = vibration(tip[steady] - tip_r[steady])
        if len(shake):
            out["tip_vibration_um"] = float(1e6 * np.sqrt(np.mean(np.sum(shake**2, axis=1))))
    return out
