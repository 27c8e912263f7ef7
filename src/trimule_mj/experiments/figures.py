"""Matplotlib figures (Agg canvas, no display): torque check, tracking errors, disturbance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

MOTORS = ("motor 1", "motor 2", "motor 3")


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)


def _three_motor_figure(
    plot, ylabels: list[str], title: str, path: Path, legend: bool = True, height: float = 7
) -> None:
    """Three stacked axes sharing t (s), one per motor; ``plot(i, ax)`` draws motor i."""
    fig = Figure(figsize=(8, height), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        plot(i, ax)
        ax.set_ylabel(ylabels[i])
        ax.grid(alpha=0.3)
    if legend:
        axes[0].legend(loc="best")
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    _save(fig, path)


def torque_figure(t: np.ndarray, plant: np.ndarray, analytic: np.ndarray, title: str,
                  path: Path) -> None:  # fmt: skip
    """Fig. 6 style: analytic against plant driving torque of the three motors (N m)."""

    def plot(i: int, ax) -> None:
        ax.plot(t, plant[:, i], label="MuJoCo plant", lw=2.0, color="tab:blue")
        ax.plot(t, analytic[:, i], "--", label="analytic model", lw=1.2, color="tab:red")

    _three_motor_figure(plot, [f"{m} torque (N m)" for m in MOTORS], title, path)


def error_figure(runs: dict[str, dict[str, np.ndarray]], title: str, path: Path) -> None:
    """Tracking errors e_1..e_3 (rad) of several runs on shared axes (Figs. 8, 9)."""

    def plot(i: int, ax) -> None:
        for name, tr in runs.items():
            ax.plot(tr["t"], tr["e"][:, i], lw=0.8, label=name)

    _three_motor_figure(plot, [f"e{i + 1} (rad)" for i in range(3)], title, path)


def disturbance_figure(t: np.ndarray, torque: np.ndarray, title: str, path: Path) -> None:
    """The imposed motor disturbance torques (N m) (Fig. 7)."""
    labels = [f"{m} (N m)" for m in MOTORS]
    _three_motor_figure(lambda i, ax: ax.plot(t, torque[:, i], lw=0.5), labels, title, path,
                        legend=False, height=6)  # fmt: skip
