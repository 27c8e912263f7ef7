"""Fig. 6: the analytic model's driving torque against the plant's, with the residuals."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from trimule_mj.experiments.figures.common import MOTORS, in_range, mark_tangents, tangent_handle
from trimule_mj.plotting import (
    _finish,
    legend_below,
    new_figure,
)


def torque_figure(
    t: np.ndarray,
    plant: np.ndarray,
    analytic: np.ndarray,
    title: str,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """One plant's torque check (``trimule torques``): plant and analytic driving torque of
    the three motors (N m) against t (s) and their residual on its own scale per motor.
    Saved to ``path`` (PNG) if given; returns the Figure."""
    return torque_comparison_figure({"": (t, plant, analytic)}, (), title, path)


def torque_comparison_figure(
    columns: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    tangent_times: Sequence[float],
    title: str,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """Fig. 6: plant and analytic driving torque of the three motors (N m), and their
    residual on its own scale per motor, one column per plant; tangent points dotted.

    Args:
        columns: {plant label: (t (s), plant torque (n, 3) N m, analytic torque (n, 3) N m)}.
        tangent_times: times (s) to mark; () marks none.
        title: the figure's title.
        path: the PNG; None writes nothing.

    Returns:
        The Figure, its layout fitted.
    """
    fig = new_figure((max(7.0, 6.0 * len(columns)), 11.0))
    axes = fig.subplots(6, len(columns), sharex=True, squeeze=False)
    marked = False
    for j, (label, (t, tau_p, tau_a)) in enumerate(columns.items()):
        t = np.asarray(t, float)
        tangents = in_range(tangent_times, t)
        marked |= bool(tangents)
        for i in range(3):
            ax = axes[i, j]
            ax.plot(t, tau_p[:, i], lw=2.0, color="tab:blue", label="MuJoCo plant")
            ax.plot(t, tau_a[:, i], "--", lw=1.2, color="tab:red", label="analytic model")
            ax.set_ylabel(f"{MOTORS[i]} torque (N m)")
            r = axes[3 + i, j]
            r.plot(
                t,
                tau_p[:, i] - tau_a[:, i],
                lw=0.9,
                color="black",
                label="plant - analytic (own scale per motor)",
            )
            r.set_ylabel(f"{MOTORS[i]} residual (N m)")
        if label:
            axes[0, j].set_title(f"{label} plant")
        for ax in axes[:, j]:
            mark_tangents(ax, tangents)
            ax.grid(alpha=0.3)
        axes[-1, j].set_xlabel("t (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra_h, extra_l = axes[3, 0].get_legend_handles_labels()
    handles, labels = handles + extra_h, labels + extra_l
    if marked:
        handles.append(tangent_handle())
        labels.append("tangent points (curvature jumps)")
    legend_below(fig, handles, labels)
    fig.suptitle(title)
    return _finish(fig, path)
