"""What the report's figures share: the windows and thresholds of their computed captions, the
motion's rows of a trace, running RMS, tangent marks, and the columns (nominal, cad, servo) a
figure has."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from trimule_mj.experiments.case_study import (
    FIG8_RUNS,
    FIG9_RUNS,
    Case,
)

MOTORS = ("motor 1", "motor 2", "motor 3")


DIS1_WORDS = "dis1: N(0, 0.02), a variance of 0.02 N^2 m^2"
"""How every title names the dis1 noise: the paper's N(0, 0.02) is a variance."""


LABEL = {"pid": "PID", "smc": "SMC", "msmc": "MSMC"}


WRIST_WORDS = {"locked_wrist": "wrist locked", "full": "wrist moving"}
"""How titles name the torque check's wrist modes (:data:`trimule_mj.names.TORQUE_PLANTS`)."""


RMS_WINDOW_S = 0.05
"""Fig. 8's running-RMS window (s): 50 control ticks at 1 kHz, centred on each tick."""


STEP_WINDOW_S = 0.02
"""Fig. 9's steps: the mean of e over this window (s) after a tick minus that before it."""


STEP_FACTOR = 10.0
"""A step of Fig. 9 changes the windowed mean by more than this many times its median change
over the run ..."""


STEP_RANGE_SHARE = 0.1
"""... and by more than this share of the panel's range (of the windowed mean)."""


STEP_SPACING_S = 0.1
"""Steps closer than this (s) are one step (the largest counts)."""


TANGENT_TOLERANCE_S = 0.03
"""A step within this time (s) of a tangent point is at the tangent point."""


PATTERN_GAP_S = 0.03


PATTERN_SPAN_S = 0.1
"""The switching pattern before a step is read over [t - SPAN, t - GAP] (s), after it over
[t + GAP, t + SPAN]: the share of ticks at which sgn(s) flips."""


PATTERN_CHANGE = 0.15
"""A step changes the switching pattern when that share differs by this much across it."""


ONE_SIDED_WINDOW_S = 0.05


ONE_SIDED_FLIPS = 0.2
"""Fig. 9 shades where sgn(s) flips on fewer than this share of the ticks of a centred
ONE_SIDED_WINDOW_S window (s): s stays on one side of the sliding surface."""


def motion_rows(tr: Mapping[str, np.ndarray]) -> np.ndarray:
    """The rows of a run's traces that belong to the motion: t >= 0 and not a settling hold
    (a settled start keeps its hold at negative times, marked by ``settling``)."""
    t = np.asarray(tr["t"], float)
    rows = t >= 0.0
    if "settling" in tr:
        rows &= ~np.asarray(tr["settling"], bool)
    return rows


def has_hold(traces: Mapping[str, Mapping[str, np.ndarray]]) -> bool:
    return any(not motion_rows(tr).all() for tr in traces.values())


def time_label(traces: Mapping[str, Mapping[str, np.ndarray]]) -> str:
    if has_hold(traces):
        return "motion time t (s; the settling hold before t = 0 not drawn)"
    return "t (s)"


def ticks(t: np.ndarray, window: float) -> int:
    dt = float(np.median(np.diff(t))) if t.size > 1 else window
    return max(1, round(window / dt))


def running_rms(e: np.ndarray, t: np.ndarray, window: float = RMS_WINDOW_S) -> np.ndarray:
    """The running RMS of ``e`` (any unit; rows are ticks at times ``t`` in s) over a window of
    ``window`` seconds centred on each tick (shorter at the ends), in the unit of ``e``."""
    e = np.asarray(e, float)
    n = ticks(np.asarray(t, float), window)
    kernel = np.ones(n)
    count = np.convolve(np.ones(e.shape[0]), kernel, mode="same")

    def one(col: np.ndarray) -> np.ndarray:
        return np.sqrt(np.convolve(col**2, kernel, mode="same") / count)

    if e.ndim == 1:
        return one(e)
    return np.column_stack([one(e[:, i]) for i in range(e.shape[1])])


def in_range(times: Sequence[float], t: np.ndarray) -> list[float]:
    if t.size == 0:
        return []
    return [float(x) for x in times if t[0] <= x <= t[-1]]


def mark_tangents(ax: Axes, tangent_times: Sequence[float]) -> None:
    for t in tangent_times:
        ax.axvline(t, color="grey", lw=0.8, ls=":")


def tangent_handle() -> Line2D:
    return Line2D([], [], color="grey", lw=0.8, ls=":")


def sci(x: float) -> str:
    return f"{x:.2e}"


FIGURE_COLUMNS = {"nominal": Case(), "cad": Case("cad"), "servo": Case(drive="servo")}
"""The figures' columns by label: the two plants on the ideal drive, and the nominal plant on
the servo drive (each from rest)."""


COLUMN_WORDS = {"nominal": "nominal plant", "cad": "cad plant", "servo": "servo drive"}


def figure_columns(names: Iterable[str]) -> list[str]:
    """The labels of :data:`FIGURE_COLUMNS` whose runs are among ``names`` (run names)."""
    have = set(names)
    return [k for k, case in FIGURE_COLUMNS.items() if case.run("msmc", "dis1") in have]


def run_on(name: str, plant: str) -> str:
    """The run ``name`` (``msmc-dis1``) in the figure column ``plant``
    (:data:`FIGURE_COLUMNS`)."""
    controller, disturbance = name.split("-")
    return FIGURE_COLUMNS[plant].run(controller, disturbance)


def column_suffix(plant: str) -> str:
    return "" if plant == "nominal" else f"_{plant}"


def fig8_traces(
    traces: Mapping[str, Mapping[str, np.ndarray]], plant: str
) -> dict[str, Mapping[str, np.ndarray]]:
    """Fig. 8's runs on ``plant``, {law label: traces}, from {run name: traces}."""
    return {LABEL[n.split("-")[0]]: traces[run_on(n, plant)] for n in FIG8_RUNS}


def fig9_traces(
    traces: Mapping[str, Mapping[str, np.ndarray]], plant: str
) -> dict[str, Mapping[str, np.ndarray]]:
    """Fig. 9's runs on ``plant``, {disturbance: traces}, from {run name: traces}."""
    return {n.split("-")[1]: traces[run_on(n, plant)] for n in FIG9_RUNS}
