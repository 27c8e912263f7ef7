"""Write a trajectory's commands as a CSV table and its path, speed and joint plots as PNGs.

Units: the CSV is SI (m, s, rad); the plots show the path in mm (path frame x'-z') and the
tool speed in mm/s, as the paper's figures do.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from trimule_mj.model.limits import limit_margins
from trimule_mj.names import JOINT_NAMES, MOTOR_NAMES
from trimule_mj.outputs import staged_output
from trimule_mj.parameters import TriMuleParameters
from trimule_mj.path.motion import Trajectory
from trimule_mj.path.program import ProgramTrajectory, Reference

CSV_NAME = "trajectory.csv"
PLOT_NAMES = ("path_xz.png", "speed.png", "joints.png")
PROGRAM_PLOT = "program_xy.png"
"""A program's plot of its tip path in the work frame, in place of ``path_xz.png``."""
BLOCKS_CSV = "blocks.csv"
"""A program's feed plan, one row per block (:meth:`ProgramTrajectory.block_rows`)."""


def csv_header() -> list[str]:
    """Column names of ``trajectory.csv``, units in the names."""
    return (
        ["t_s", "tip_x_m", "tip_y_m", "tip_z_m", "axis_x", "axis_y", "axis_z"]
        + [f"{j}_rad" for j in JOINT_NAMES]
        + [f"{j}_dot_rad_s" for j in JOINT_NAMES]
        + [f"{j}_ddot_rad_s2" for j in JOINT_NAMES]
    )


def margins_text(margins: Mapping[str, float], params: TriMuleParameters) -> str:
    """``trimule path``'s line of joint-limit margins (:func:`write_path_outputs`), each with
    its unit: every margin is an angle in rad (:func:`~trimule_mj.model.limits.limit_margins`),
    a motor's also as the limb length it moves, in mm (its stroke is a limb-length limit)."""
    parts = []
    for name, margin in margins.items():
        text = f"{name} {margin:.4g} rad"
        if name in MOTOR_NAMES:
            text += f" ({1e3 * margin / params.screw_ratio:.4g} mm of limb)"
        parts.append(text)
    return "smallest joint-limit margins: " + ", ".join(parts)


def sample_times(traj: Reference, dt: float) -> np.ndarray:
    """Times from the trajectory's start to its end at step ``dt`` (s), the end time included."""
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    n = int(np.floor(traj.duration / dt + 1e-9))
    t = traj.start_time + dt * np.arange(n + 1)
    if traj.end_time - t[-1] > 1e-9 * max(1.0, traj.duration):
        t = np.append(t, traj.end_time)
    return t


TIP_PATH_CSV = "tip_path.csv"
"""A program's planned tool-tip path at every sample, in the work frame (``trimule path``)."""

TIP_PATH_HEADER = ("t_s", "x_mm", "y_mm", "z_mm", "axis_x", "axis_y", "axis_z", "line")
"""tip_path.csv's columns: time (s); the programmed point, the tip of the tool in effect, in
the work frame (mm); the tool axis there (unit, work frame, from the holder to the tip); the
line of the block the sample is in."""


def write_tip_path_csv(traj: ProgramTrajectory, t: np.ndarray, path: Path) -> None:
    """``tip_path.csv``: the program's planned tool-tip path at times ``t`` (s), so that anyone
    can check a program against its geometry (:data:`TIP_PATH_HEADER`)."""
    point, axis, lines = traj.programmed_path(t)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TIP_PATH_HEADER)
        for k in range(len(t)):
            writer.writerow(
                [
                    repr(float(t[k])),
                    *(repr(float(v)) for v in 1e3 * point[k]),
                    *(repr(float(v)) for v in axis[k]),
                    int(lines[k]),
                ]
            )


def write_path_outputs(
    traj: Reference, out_dir: str | os.PathLike[str], dt: float = 0.001
) -> dict[str, Any]:
    """Sample ``traj`` every ``dt`` seconds and write the CSV and the three plots into ``out_dir``.

    Everything is written into a temporary directory inside ``out_dir`` first and moved into
    place only once all files are complete, so a failure leaves no partial output (files of
    the same names already in ``out_dir`` are replaced only on success).

    Args:
        traj: the trajectory.
        out_dir: output directory, created if missing.
        dt: sampling step (s).

    Returns:
        Summary: ``length_mm``, ``duration_s``, ``samples``, ``max_speed_mm_s``,
        ``joint_limit_margins`` (smallest joint-limit margin per joint, by name, rad), and ``files``
        (absolute paths written).

    Raises:
        WorkspaceError, SingularityError: from the joint commands; nothing is written.
    """
    t = sample_times(traj, dt)
    tip, _, _ = traj.cartesian(t)
    theta, theta_dot, theta_ddot = traj.sample(t)
    speed = traj.speed(t)
    margins = limit_margins(theta, traj.params)

    out = Path(out_dir)
    program = isinstance(traj, ProgramTrajectory)
    plots = (PROGRAM_PLOT, *PLOT_NAMES[1:]) if program else PLOT_NAMES
    names = (CSV_NAME, *plots, *((BLOCKS_CSV, TIP_PATH_CSV) if program else ()))
    with staged_output(out) as tmp:
        table = np.column_stack([t, tip, traj.tool_axes(t), theta, theta_dot, theta_ddot])
        with open(tmp / CSV_NAME, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(csv_header())
            writer.writerows(table.tolist())  # repr floats: full precision
        if isinstance(traj, ProgramTrajectory):
            program_figure(traj, tmp / PROGRAM_PLOT)
            write_blocks_csv(traj, tmp / BLOCKS_CSV)
            write_tip_path_csv(traj, t, tmp / TIP_PATH_CSV)
        elif isinstance(traj, Trajectory):
            _plot_path(traj, tmp / PLOT_NAMES[0])
        else:
            tip_figure(traj, t, tip, tmp / PLOT_NAMES[0])
        _plot_speed(traj, t, speed, tmp / PLOT_NAMES[1])
        _plot_joints(t, theta, theta_dot, tmp / PLOT_NAMES[2])
    return {
        "length_mm": 1e3 * traj.length,
        "duration_s": traj.duration,
        "samples": int(t.size),
        "max_speed_mm_s": 1e3 * float(speed.max()),
        "joint_limit_margins": {
            name: float(m) for name, m in zip(JOINT_NAMES, margins, strict=True)
        },
        "files": [str((out / name).resolve()) for name in names],
        **({"program_log": program_log(traj)} if isinstance(traj, ProgramTrajectory) else {}),
    }


def write_blocks_csv(traj: ProgramTrajectory, file: Path) -> None:
    """``blocks.csv``: the feed plan, one row per block, units in the header."""
    rows = traj.block_rows()
    with open(file, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def program_log(traj: ProgramTrajectory) -> list[str]:
    """What ``trimule path`` prints of a program: its notes (the initial positioning, blocks
    that move nothing) and its M codes with the time each comes at (s)."""
    cutting = [r for r in traj.block_rows() if r["code"] != "G0" and r["kind"] == "tip"]
    lines = [
        f"{len(traj.blocks)} blocks, cycle time {traj.duration:.3f} s"
        + (
            f"; cutting feed reached {max(r['peak_per_min'] for r in cutting):.0f} mm/min of "
            f"the programmed {max(r['feed_per_min'] for r in cutting):.0f}"
            if cutting
            else ""
        ),
        *traj.program.notes,
    ]
    for event in traj.events:
        k = min(event.block_index, len(traj.blocks))
        at = float(traj.key_times[k])
        value = "" if event.value is None else f" S{event.value:g}"
        n = f" (N{event.n})" if event.n is not None else ""
        lines.append(f"line {event.line}{n}: {event.code}{value} at t = {at:.3f} s")
    return lines


def program_figure(
    traj: ProgramTrajectory,
    file: Path | None = None,
    tip: np.ndarray | None = None,
    contour: np.ndarray | None = None,
    title: str | None = None,
) -> Figure:
    """A program's tip path in its work frame (X, Y in mm), G0 blocks dashed; given the plant's
    tool tip (n, 3) (B4-xyz, m) and its contour error (n,) (m), the plant's path drawn over it
    coloured by the error (µm). Written to ``file`` if given; returns the Figure."""
    fig = _new((6.5, 5.5))
    ax = fig.add_subplot()
    for block in traj.blocks:
        sigma = np.linspace(0.0, block.length, 64 if block.kind == "tip" else 2)
        p = 1e3 * block.evaluate(sigma)[0]
        style = {"ls": "--", "lw": 0.8, "color": "0.6"} if block.code == "G0" else {"lw": 1.0}
        ax.plot(p[:, 0], p[:, 1], **({"color": "0.25"} | style))
    if tip is not None and contour is not None:
        work = 1e3 * traj.work.to_work(tip)
        um = 1e6 * np.asarray(contour)
        top = float(np.percentile(um, 99.0))  # as the recording's trail: a spike washes out less
        dots = ax.scatter(
            work[:, 0], work[:, 1], c=um, s=2.0, cmap="viridis", vmin=0.0, vmax=top, zorder=3
        )
        fig.colorbar(dots, ax=ax, label="contour error (µm; top: 99th percentile)", extend="max")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X (mm, work frame)")
    ax.set_ylabel("Y (mm, work frame)")
    ax.set_title(
        title
        or f"{traj.name}: {len(traj.blocks)} blocks, {1e3 * traj.length:.1f} mm, "
        f"{traj.duration:.2f} s"
    )
    ax.grid(True, alpha=0.3)
    return _finish(fig, file)


PLOT_DPI = 120
"""Resolution of the path plots (dots per inch)."""


def _finish(fig: Figure, file: Path | None) -> Figure:
    from trimule_mj.plotting import fit_layout, save_figure

    fit_layout(fig)
    if file is not None:
        save_figure(fig, file)
    return fig


def _new(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, dpi=PLOT_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def path_figure(traj: Trajectory, file: Path | None = None) -> Figure:
    """``path_xz.png``: the path in its frame (x', z' in mm), key points with their times (s);
    written to ``file`` if given. Returns the Figure, its layout fitted."""
    fig = _new((6.0, 5.0))
    ax = fig.add_subplot()
    pts = 1e3 * traj.path.points()
    ax.plot(pts[:, 0], pts[:, 1], lw=1.5)
    keys = 1e3 * traj.path.key_points
    ax.plot(keys[:, 0], keys[:, 1], "o", color="k", ms=4)
    for name, (x, z), tk in zip(traj.key_point_names, keys, traj.key_times, strict=True):
        ax.annotate(
            f"{name}\n{tk:.2f} s", (x, z), textcoords="offset points", xytext=(6, 6), fontsize=8
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x' (mm)")
    ax.set_ylabel("z' (mm)")
    ax.set_title(f"{traj.name} in the path frame, length {1e3 * traj.length:.3f} mm")
    ax.grid(True, alpha=0.3)
    return _finish(fig, file)


def tip_figure(traj: Reference, t: np.ndarray, tip: np.ndarray, file: Path | None = None) -> Figure:
    """``path_xz.png`` of a path given in joint space (an excitation): the tool tip (``tip``
    in m, drawn in mm) in the base frame's x-z plane, its start marked; written to ``file`` if
    given. Returns the Figure, its layout fitted."""
    fig = _new((6.0, 5.0))
    ax = fig.add_subplot()
    pts = 1e3 * tip
    ax.plot(pts[:, 0], pts[:, 2], lw=1.0)
    ax.plot(pts[:1, 0], pts[:1, 2], "o", color="k", ms=4)
    ax.annotate(
        f"start, {t[0]:.2f} s",
        (pts[0, 0], pts[0, 2]),
        xytext=(6, 6),
        textcoords="offset points",
        fontsize=8,
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"{traj.name}: tool tip in the base x-z plane, {1e3 * traj.length:.1f} mm")
    ax.grid(True, alpha=0.3)
    return _finish(fig, file)


def speed_figure(
    traj: Reference, t: np.ndarray, speed: np.ndarray, file: Path | None = None
) -> Figure:
    """``speed.png``: the tool speed (``speed`` in m/s, drawn in mm/s) against ``t`` (s), the
    key times dashed; written to ``file`` if given. Returns the Figure, its layout fitted."""
    fig = _new((7.0, 3.5))
    ax = fig.add_subplot()
    ax.plot(t, 1e3 * speed)
    for tk in traj.key_times[1:-1]:
        ax.axvline(tk, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tool speed (mm/s)")
    ax.set_title(f"{traj.name}: tool speed")
    ax.grid(True, alpha=0.3)
    return _finish(fig, file)


def joints_figure(
    t: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray, file: Path | None = None
) -> Figure:
    """``joints.png``: every joint's command (rad) and rate command (rad/s) against ``t`` (s);
    written to ``file`` if given. Returns the Figure, its layout fitted."""
    fig = _new((9.0, 10.0))
    axes = fig.subplots(len(JOINT_NAMES), 2, sharex=True)
    for j, name in enumerate(JOINT_NAMES):
        axes[j, 0].plot(t, theta[:, j])
        axes[j, 0].set_ylabel(f"{name} (rad)")
        axes[j, 1].plot(t, theta_dot[:, j], color="C1")
        axes[j, 1].set_ylabel(f"{name} rate (rad/s)")
        for ax in axes[j]:
            ax.grid(True, alpha=0.3)
    axes[0, 0].set_title("joint command")
    axes[0, 1].set_title("joint rate command")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle("Joint commands along the path: angle (left) and rate (right) of each joint")
    return _finish(fig, file)


def _plot_path(traj: Trajectory, file: Path) -> None:
    path_figure(traj, file)


def _plot_speed(traj: Reference, t: np.ndarray, speed: np.ndarray, file: Path) -> None:
    speed_figure(traj, t, speed, file)


def _plot_joints(t: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray, file: Path) -> None:
    joints_figure(t, theta, theta_dot, file)
