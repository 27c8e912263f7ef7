"""The metrics of a closed-loop run (metrics.json), computed from its traces."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from trimule_mj.path.program import Reference

CONTROL_DT = 0.001
"""Control period (s): 1 kHz."""
CHATTER_SKIP = 0.5
"""The chattering index ignores the first CHATTER_SKIP seconds (s) of the run."""
STEADY_AFTER = CHATTER_SKIP
"""Motion time (s) after which the ``*_steady`` metrics judge a run: past every law's start
transient (PID's peaks in the first 30 ms, MSMC's wrist settles by 20 ms), the window the
chattering index also uses (docs/metrics.md)."""

VIBRATION_WINDOW_S = 0.02
"""The vibration metrics (``tip_vibration_um``, ``screw_ripple_N``) measure what is left of a
signal after its centred moving average over this window is taken away (s; rounded up to an odd
21 ticks): the average passes the path's own motion and loads (below 5 Hz, where it keeps 98 %)
and has its first null at 48 Hz, so the rest is what the loop excites above a few tens of Hz
(docs/metrics.md)."""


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


RUN_METRICS = (
    ("rmse_rad", "motor"),
    ("rmse_rad_all", ""),
    ("max_abs_err_rad", "motor"),
    ("wrist_rmse_rad", "wrist"),
    ("chattering", "motor"),
    ("loop_closure_max_m", ""),
    ("sim_time_s", ""),
    ("wall_time_s", ""),
    ("realtime_factor", ""),
    ("stepping_wall_s", ""),
    ("setup_wall_s", ""),
    ("startup_s", ""),
)
"""The numbers every closed-loop run's metrics.json holds, in table order, each with what its
list runs over: "motor" (the three active motors), "wrist" (the C and A hinges) or "" (one
number). Units in the key's suffix (rad, m, s; chattering N m/s; realtime_factor none). A
run too short for ``chattering`` leaves it out, its reason in ``metrics["undefined"]``."""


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


BLOCK_COLUMNS = (
    ("line", ""),
    ("n", ""),
    ("code", ""),
    ("feed", "feed_unit"),
    ("peak_feed", "feed_unit"),
    ("feed_unit", ""),
    ("t_start_s", "s"),
    ("t_end_s", "s"),
    ("ticks", ""),
    ("contour_rmse_um", "µm"),
    ("contour_max_um", "µm"),
    ("tip_rmse_um", "µm"),
    ("axis_max_urad", "µrad"),
)
"""The columns of a part program's per-block table (``metrics["blocks"]``, blocks.csv)."""


def block_metrics(
    trajectory: Reference, t: np.ndarray, errors: dict[str, np.ndarray]
) -> list[dict[str, Any]] | None:
    """Per block of a part program, its tool-tip errors over the ticks whose reference lies in
    it (t in [block start, next block start); the hold before t = 0 belongs to none), or None
    for a reference without blocks. Units in the keys (:data:`BLOCK_COLUMNS`); a block shorter
    than a tick has ``ticks`` 0 and no error entries."""
    from trimule_mj.path.program import ProgramTrajectory
    from trimule_mj.sim.tooltip import tool_tip_metrics

    if not isinstance(trajectory, ProgramTrajectory):
        return None
    starts = trajectory.key_times
    which = np.searchsorted(starts, t, side="right") - 1
    rows: list[dict[str, Any]] = []
    plan = trajectory.block_rows()
    for k, block in enumerate(trajectory.blocks):
        window = np.flatnonzero(which == k)
        row: dict[str, Any] = {
            "line": block.line,
            "n": block.n,
            "code": block.code,
            "feed": plan[k]["feed_per_min"],
            "peak_feed": plan[k]["peak_per_min"],
            "feed_unit": plan[k]["unit"],
            "t_start_s": float(starts[k]),
            "t_end_s": float(starts[k + 1]),
            "ticks": int(len(window)),
        }
        if len(window):
            over = tool_tip_metrics(errors, window)
            row["contour_rmse_um"] = over["contour_rmse_um"]
            row["contour_max_um"] = over["contour_max_um"]
            row["tip_rmse_um"] = over["tip_rmse_um"]
            row["axis_max_urad"] = float(1e6 * np.max(errors["tilt"][window]))
        rows.append(row)
    return rows


def worst_blocks(blocks: list[dict[str, Any]], n: int = 5) -> list[dict[str, Any]]:
    """The ``n`` cutting blocks (G1-G3; a G0 cuts no metal) with the largest contour RMSE,
    worst first, among those the run reached (every reached block if none cuts)."""
    ticked = [b for b in blocks if b["ticks"] > 0]
    cutting = [b for b in ticked if b["code"] != "G0"] or ticked
    return sorted(cutting, key=lambda b: -b["contour_rmse_um"])[:n]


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
    steady = t >= STEADY_AFTER
    if model is not None and trajectory is not None and "qpos" in traces:
        from trimule_mj.sim.tooltip import plant_tool_tip, tool_tip_errors, tool_tip_metrics

        tip, axis = plant_tool_tip(model, traces["qpos"]) if tip_axis is None else tip_axis
        tip_r = trajectory.tool_tip(t) if tip_r is None else tip_r
        errors = tool_tip_errors(tip, axis, t, trajectory, tip_r)
        metrics.update(tool_tip_metrics(errors, slice(None)))
        if steady.any():
            steady_metrics = tool_tip_metrics(errors, steady)
            metrics.update({f"{key}_steady": value for key, value in steady_metrics.items()})
        blocks = block_metrics(trajectory, t, errors)
        if blocks is not None:
            metrics["blocks"] = blocks
        traces["tip"], traces["tip_r"] = tip, tip_r
        traces["contour"] = errors["contour"]
        if steady.any():
            shake = vibration(tip[steady] - tip_r[steady])
            if len(shake):
                metrics["tip_vibration_um"] = float(
                    1e6 * np.sqrt(np.mean(np.sum(shake**2, axis=1)))
                )
    if "screw_force" in traces and steady.any():
        ripple = vibration(traces["screw_force"][steady])
        if len(ripple):
            metrics["screw_ripple_N"] = np.sqrt(np.mean(ripple**2, axis=0)).tolist()
    if steady.any():
        metrics["rmse_rad_all_steady"] = float(np.sqrt(np.mean(e[steady, :3] ** 2)))
        metrics["max_abs_err_rad_steady"] = np.max(np.abs(e[steady, :3]), axis=0).tolist()
    else:
        undefined["steady metrics"] = STEADY_UNDEFINED
    if undefined:
        metrics["undefined"] = undefined
    return metrics
