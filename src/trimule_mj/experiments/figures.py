"""Matplotlib figures of ``trimule reproduce`` (Agg canvas, no display), from plain data.

Every figure sets the nominal and the cad plant side by side, keeps its legend off the data
(below the axes) and names its units. Each builder returns its :class:`Figure` with its layout
fitted (:func:`trimule_mj.plotting.fit_layout`: legends and titles inside the canvas) and saves
it only when given a path (:func:`trimule_mj.plotting.save_figure`), so a test can inspect
what is written. The captions' comparative statements are computed from the same data the
figures draw (:func:`fig8_caption`, :func:`fig9_caption`, :func:`figure_captions`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from trimule_mj.experiments.case_study import (
    FIG8_RUNS,
    FIG9_RUNS,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    RUNS,
    SEED,
    TRANSIENT_S,
    Case,
    run_name,
)
from trimule_mj.plotting import (
    _finish,
    legend_below,
    new_figure,
    save_figure,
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


# ----------------------------------------------------------------------------- data helpers


def _motion(tr: Mapping[str, np.ndarray]) -> np.ndarray:
    """The rows of a run's traces that belong to the motion: t >= 0 and not a settling hold
    (a settled start keeps its hold at negative times, marked by ``settling``)."""
    t = np.asarray(tr["t"], float)
    rows = t >= 0.0
    if "settling" in tr:
        rows &= ~np.asarray(tr["settling"], bool)
    return rows


def _has_hold(traces: Mapping[str, Mapping[str, np.ndarray]]) -> bool:
    return any(not _motion(tr).all() for tr in traces.values())


def _time_label(traces: Mapping[str, Mapping[str, np.ndarray]]) -> str:
    if _has_hold(traces):
        return "motion time t (s; the settling hold before t = 0 not drawn)"
    return "t (s)"


def _ticks(t: np.ndarray, window: float) -> int:
    dt = float(np.median(np.diff(t))) if t.size > 1 else window
    return max(1, round(window / dt))


def running_rms(e: np.ndarray, t: np.ndarray, window: float = RMS_WINDOW_S) -> np.ndarray:
    """The running RMS of ``e`` (any unit; rows are ticks at times ``t`` in s) over a window of
    ``window`` seconds centred on each tick (shorter at the ends), in the unit of ``e``."""
    e = np.asarray(e, float)
    n = _ticks(np.asarray(t, float), window)
    kernel = np.ones(n)
    count = np.convolve(np.ones(e.shape[0]), kernel, mode="same")

    def one(col: np.ndarray) -> np.ndarray:
        return np.sqrt(np.convolve(col**2, kernel, mode="same") / count)

    if e.ndim == 1:
        return one(e)
    return np.column_stack([one(e[:, i]) for i in range(e.shape[1])])


def _in_range(times: Sequence[float], t: np.ndarray) -> list[float]:
    if t.size == 0:
        return []
    return [float(x) for x in times if t[0] <= x <= t[-1]]


def _mark_tangents(ax: Axes, tangent_times: Sequence[float]) -> None:
    for t in tangent_times:
        ax.axvline(t, color="grey", lw=0.8, ls=":")


def _tangent_handle() -> Line2D:
    return Line2D([], [], color="grey", lw=0.8, ls=":")


def _sci(x: float) -> str:
    return f"{x:.2e}"


# ----------------------------------------------------------------------------- Fig. 6, torques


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
        tangents = _in_range(tangent_times, t)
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
            _mark_tangents(ax, tangents)
            ax.grid(alpha=0.3)
        axes[-1, j].set_xlabel("t (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra_h, extra_l = axes[3, 0].get_legend_handles_labels()
    handles, labels = handles + extra_h, labels + extra_l
    if marked:
        handles.append(_tangent_handle())
        labels.append("tangent points (curvature jumps)")
    legend_below(fig, handles, labels)
    fig.suptitle(title)
    return _finish(fig, path)


# ----------------------------------------------------------------------------- Fig. 7


def disturbance_figure(
    t: np.ndarray, torque: np.ndarray, path: str | os.PathLike[str] | None = None
) -> Figure:
    """Fig. 7: the imposed motor disturbance torques (N m) of seed 0 against t (s); saved to
    ``path`` if given."""
    t = np.asarray(t, float)
    rows = t >= 0.0  # a settling hold's draw is not the figure's
    fig = new_figure((9.0, 6.0))
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t[rows], torque[rows, i], lw=0.4)
        ax.set_ylabel(f"{MOTORS[i]} (N m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Fig. 7: imposed motor disturbance torque, {DIS1_WORDS}, seed {SEED}")
    return _finish(fig, path)


# ----------------------------------------------------------------------------- Fig. 8


def _law_rms(tr: Mapping[str, np.ndarray], transient: float) -> tuple[float, np.ndarray]:
    """RMS (rad) over the three motors and per motor of the motion rows t >= transient."""
    rows = _motion(tr) & (np.asarray(tr["t"], float) >= transient)
    e = np.asarray(tr["e"], float)[rows, :3]
    if e.shape[0] == 0:
        return float("nan"), np.full(3, np.nan)
    return float(np.sqrt(np.mean(e**2))), np.sqrt(np.mean(e**2, axis=0))


def error_figure(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    title: str,
    path: str | os.PathLike[str] | None = None,
    transient: float = TRANSIENT_S,
    window: float = RMS_WINDOW_S,
) -> Figure:
    """Fig. 8: tracking errors e1..e3 (rad) of several runs, one column per run after the
    start transient (t >= ``transient`` s) on one shared y scale, each with the raw error
    faint and its running RMS over ``window`` s (as a +/- envelope) bold; a last column sets
    the running RMS of every run over the whole run on a log scale (the start transient).

    Args:
        traces: {law label: traces} (``t`` s, ``e`` (n, 5) rad; ``settling`` optional).
        title: the figure's title.
        path: the PNG; None writes nothing.
        transient: where the per-run columns start (s).
        window: the running-RMS window (s).

    Returns:
        The Figure, its layout fitted.
    """
    laws = list(traces)
    n = len(laws)
    ms = f"{1e3 * window:g} ms"
    fig = new_figure((3.3 * n + 4.2, 8.5))
    axes = fig.subplots(3, n + 1, squeeze=False, width_ratios=[1.0] * n + [1.25])
    first = axes[0, 0]
    for i in range(3):
        for j in range(n):
            if (i, j) != (0, 0):
                axes[i, j].sharex(first)
                axes[i, j].sharey(first)
        if i:
            axes[i, n].sharex(axes[0, n])
            axes[i, n].sharey(axes[0, n])
    env_handle = raw_handle = None
    whole_handles = []
    for j, law in enumerate(laws):
        tr = traces[law]
        rows = _motion(tr)
        t = np.asarray(tr["t"], float)[rows]
        e = np.asarray(tr["e"], float)[rows, :3]
        rms = running_rms(e, t, window)
        late = t >= transient
        _, per_motor = _law_rms(tr, transient)
        color = f"C{j}"
        for i in range(3):
            ax = axes[i, j]
            raw_handle = ax.plot(t[late], e[late, i], lw=0.4, color=color, alpha=0.3)[0]
            env_handle = ax.plot(t[late], rms[late, i], lw=1.6, color="black")[0]
            ax.plot(t[late], -rms[late, i], lw=1.6, color="black")
            if np.isfinite(per_motor[i]):
                ax.text(
                    0.02,
                    0.97,
                    f"RMS {_sci(per_motor[i])} rad",
                    transform=ax.transAxes,
                    va="top",
                    fontsize=8,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
                )
            ax.grid(alpha=0.3)
            whole = axes[i, n]
            positive = np.where(rms[:, i] > 0.0, rms[:, i], np.nan)
            line = whole.plot(t, positive, lw=1.1, color=color)[0]
            if i == 0:
                whole_handles.append(line)
        axes[0, j].set_title(f"{law}, t >= {transient:g} s")
    for i in range(3):
        axes[i, 0].set_ylabel(f"e{i + 1} (rad)")
        whole = axes[i, n]
        whole.set_yscale("log")
        whole.axvline(transient, color="grey", lw=0.8, ls="--")
        whole.set_ylabel(f"running RMS of e{i + 1} (rad)")
        whole.grid(alpha=0.3, which="both")
    axes[0, n].set_title(f"whole run, {ms} running RMS")
    xlabel = _time_label(traces)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    handles: list[Artist] = []
    labels: list[str] = []
    if raw_handle is not None and env_handle is not None:
        handles += [
            Line2D([], [], lw=1.0, color="grey", alpha=0.5),
            Line2D([], [], lw=1.6, color="black"),
        ]
        labels += ["raw error (faint)", f"+/- running RMS, {ms} window (bold)"]
    handles += whole_handles
    labels += [f"{law} running RMS ({ms})" for law in laws]
    handles.append(Line2D([], [], color="grey", lw=0.8, ls="--"))
    labels.append(f"t = {transient:g} s: end of the start transient")
    legend_below(fig, handles, labels)
    fig.suptitle(title)
    return _finish(fig, path)


def fig8_caption(
    traces: Mapping[str, Mapping[str, np.ndarray]], transient: float = TRANSIENT_S
) -> str:
    """Fig. 8's comparative sentence, computed from the data the figure draws: which law's
    error band after the start transient is the narrowest and which the widest (RMS over
    the three motors, rad), motor by motor if that differs, and the start transient's peak.

    Args:
        traces: {law label: traces}, as :func:`error_figure` takes them (``t`` s, ``e`` rad).
        transient: where the after-transient window starts (s).
    """
    laws = list(traces)
    rms = {law: _law_rms(traces[law], transient) for law in laws}
    total = {law: r[0] for law, r in rms.items() if np.isfinite(r[0])}
    if not total:
        return f"The runs end before t = {transient:g} s: no error band after the transient."
    order = sorted(total, key=lambda law: total[law])
    listed = ", ".join(f"{law} {_sci(total[law])} rad" for law in order)
    if len(order) == 1:
        text = (
            f"After the start transient (t >= {transient:g} s) the RMS of {order[0]}'s error "
            f"over the three motors is {_sci(total[order[0]])} rad."
        )
    else:
        text = (
            f"After the start transient (t >= {transient:g} s) {order[0]}'s band is the "
            f"narrowest and {order[-1]}'s the widest (RMS over the three motors: {listed})"
        )
        per_motor = [{law: float(rms[law][1][i]) for law in order} for i in range(3)]
        widest = [max(m, key=m.__getitem__) for m in per_motor]
        narrowest = [min(m, key=m.__getitem__) for m in per_motor]
        parts = []
        if any(w != order[-1] for w in widest):
            parts.append(
                "the widest motor by motor is "
                + ", ".join(f"{w} (e{i + 1})" for i, w in enumerate(widest))
            )
        if any(w != order[0] for w in narrowest):
            parts.append(
                "the narrowest " + ", ".join(f"{w} (e{i + 1})" for i, w in enumerate(narrowest))
            )
        text += ("; " + " and ".join(parts) if parts else "") + "."
    peaks = {}
    for law in laws:
        tr = traces[law]
        rows = _motion(tr) & (np.asarray(tr["t"], float) < transient)
        e = np.asarray(tr["e"], float)[rows, :3]
        if e.size:
            peaks[law] = float(np.max(np.abs(e)))
    if peaks:
        top = max(peaks, key=lambda law: peaks[law])
        others = ", ".join(f"{_sci(peaks[law])} ({law})" for law in peaks if law != top)
        text += (
            f" Before t = {transient:g} s the largest |e| is {top}'s, {_sci(peaks[top])} rad"
            + (f", against {others}" if others else "")
            + "."
        )
    return text


# ----------------------------------------------------------------------------- Fig. 9


def _flips(s: np.ndarray) -> np.ndarray:
    """Per tick and motor: whether sgn(s) differs from the tick before (False at the first)."""
    out = np.zeros(s.shape, bool)
    out[1:] = np.sign(s[1:]) != np.sign(s[:-1])
    return out


def one_sided(tr: Mapping[str, np.ndarray]) -> np.ndarray | None:
    """Per motion tick and motor (n, 3): whether sgn(s) flips on fewer than
    :data:`ONE_SIDED_FLIPS` of the ticks of a centred :data:`ONE_SIDED_WINDOW_S` window (s
    stays on one side of the sliding surface: no chattering); None without ``s``."""
    if "s" not in tr:
        return None
    rows = _motion(tr)
    t = np.asarray(tr["t"], float)[rows]
    flips = _flips(np.asarray(tr["s"], float)[rows, :3]).astype(float)
    n = _ticks(t, ONE_SIDED_WINDOW_S)
    kernel = np.ones(n)
    count = np.convolve(np.ones(t.size), kernel, mode="same")
    share = np.column_stack(
        [np.convolve(flips[:, i], kernel, mode="same") / count for i in range(3)]
    )
    return share < ONE_SIDED_FLIPS


def _spans(t: np.ndarray, mask: np.ndarray, shortest: float) -> list[tuple[float, float]]:
    """Time spans (s) where ``mask`` holds for at least ``shortest`` s."""
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if t[b - 1] - t[a] >= shortest:
            out.append((float(t[a]), float(t[b - 1])))
    return out


def fig9_steps(
    tr: Mapping[str, np.ndarray], tangent_times: Sequence[float], skip: float = TRANSIENT_S
) -> dict[str, Any]:
    """The steps of one Fig. 9 panel column (one run's e1..e3) after the start transient,
    measured.

    Only motion rows with t >= ``skip`` count (the start transient is no step). The step
    signal of motor i at a tick is the mean of e_i over the :data:`STEP_WINDOW_S` after it
    minus that before it (rad); a step is a local maximum of its magnitude above
    :data:`STEP_FACTOR` times its median and :data:`STEP_RANGE_SHARE` of the range of the
    windowed mean, :data:`STEP_SPACING_S` apart.

    Args:
        tr: a run's traces (``t`` s, ``e`` (n, >=3) rad; ``s`` (n, >=3) rad/s optional).
        tangent_times: the path's tangent points (s).
        skip: the start transient left out (s).

    Returns:
        ``steps``: [{motor (1-3), t (s), jump (rad), ratio (to the median change),
        at_tangent, flips_before, flips_after (share of ticks at which sgn(s) flips, None
        without ``s``), pattern_change}], by time;
        ``typical_change_rad`` and ``typical_tick_rad`` (3,): the median |step signal| and
        median |e(k+1) - e(k)| per motor;
        ``tangents``: [{t, jump (rad, the largest |step signal| within
        :data:`TANGENT_TOLERANCE_S` over the motors, signed), ratio, tick_ratio}] for the
        tangent points inside the run;
        ``flips_share`` (3,) over the run; ``mean_abs_e_one_sided`` and
        ``mean_abs_e_elsewhere`` (rad, over the three motors; None when there is no such
        tick or no ``s``).
    """
    rows = _motion(tr) & (np.asarray(tr["t"], float) >= skip)
    t = np.asarray(tr["t"], float)[rows]
    e = np.asarray(tr["e"], float)[rows, :3]
    s = np.asarray(tr["s"], float)[rows, :3] if "s" in tr else None
    flips = None if s is None else _flips(s)
    n = _ticks(t, STEP_WINDOW_S)
    count = t.size
    steps: list[dict[str, Any]] = []
    typical = np.full(3, np.nan)
    tick = np.full(3, np.nan)
    signals = []
    tangents_in = _in_range(tangent_times, t)
    for i in range(3):
        d = np.zeros(count)
        if count > 2 * n:
            c = np.concatenate([[0.0], np.cumsum(e[:, i])])
            idx = np.arange(n, count - n + 1)
            d[idx] = (c[idx + n] - c[idx]) / n - (c[idx] - c[idx - n]) / n
        signals.append(d)
        a = np.abs(d)
        inner = a[n : count - n] if count > 2 * n else a
        typical[i] = float(np.median(inner)) if inner.size else 0.0
        tick[i] = float(np.median(np.abs(np.diff(e[:, i])))) if count > 1 else 0.0
        mean = np.convolve(e[:, i], np.ones(n) / n, mode="valid") if count >= n else e[:, i]
        threshold = max(STEP_FACTOR * typical[i], STEP_RANGE_SHARE * float(np.ptp(mean)))
        if threshold <= 0.0:
            continue
        spacing = STEP_SPACING_S
        chosen: list[int] = []
        for candidate in np.argsort(a)[::-1]:
            if a[candidate] <= threshold:
                break
            if all(abs(t[candidate] - t[m]) >= spacing for m in chosen):
                chosen.append(int(candidate))
        for k in chosen:
            before = after = None
            if flips is not None:
                b = flips[(t >= t[k] - PATTERN_SPAN_S) & (t <= t[k] - PATTERN_GAP_S), i]
                f = flips[(t >= t[k] + PATTERN_GAP_S) & (t <= t[k] + PATTERN_SPAN_S), i]
                before = float(b.mean()) if b.size else None
                after = float(f.mean()) if f.size else None
            steps.append(
                {
                    "motor": i + 1,
                    "t": float(t[k]),
                    "jump": float(d[k]),
                    "ratio": float(a[k] / typical[i]) if typical[i] > 0 else float("inf"),
                    "at_tangent": any(abs(t[k] - x) <= TANGENT_TOLERANCE_S for x in tangents_in),
                    "flips_before": before,
                    "flips_after": after,
                    "pattern_change": before is not None
                    and after is not None
                    and abs(after - before) >= PATTERN_CHANGE,
                }
            )
    steps.sort(key=lambda st: (st["t"], st["motor"]))
    tangents = []
    for x in tangents_in:
        near = np.abs(t - x) <= TANGENT_TOLERANCE_S
        best = {"t": x, "jump": 0.0, "ratio": 0.0, "tick_ratio": 0.0}
        for i in range(3):
            a = np.abs(signals[i]) * near
            j = int(np.argmax(a))
            if a[j] > abs(best["jump"]):
                best["jump"] = float(signals[i][j])
                best["ratio"] = float(a[j] / typical[i]) if typical[i] > 0 else float("inf")
                best["tick_ratio"] = float(a[j] / tick[i]) if tick[i] > 0 else float("inf")
        tangents.append(best)
    out: dict[str, Any] = {
        "steps": steps,
        "typical_change_rad": typical.tolist(),
        "typical_tick_rad": tick.tolist(),
        "tangents": tangents,
        "flips_share": None if flips is None else flips[1:].mean(axis=0).tolist(),
        "mean_abs_e_one_sided": None,
        "mean_abs_e_elsewhere": None,
    }
    mask = one_sided(tr)
    if mask is not None:
        mask = mask[np.asarray(tr["t"], float)[_motion(tr)] >= skip]
        if mask.any():
            out["mean_abs_e_one_sided"] = float(np.mean(np.abs(e[mask])))
        if (~mask).any():
            out["mean_abs_e_elsewhere"] = float(np.mean(np.abs(e[~mask])))
    return out


def _times(n: int) -> str:
    return "once" if n == 1 else "twice" if n == 2 else f"{n} times"


def fig9_caption(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    tangent_times: Sequence[float],
    case: str = "dis0",
    skip: float = TRANSIENT_S,
) -> str:
    """Fig. 9's sentences on the steps of the ``case`` panels (dis0 by default) after the
    start transient, computed by :func:`fig9_steps` from the data the figure draws: how many
    steps, how many at a tangent point (and the jump of the error's windowed mean across each
    tangent point against its typical change), and how many change MSMC's switching pattern.

    Args:
        traces: {case: traces}, as :func:`case_figure` takes them.
        tangent_times: the path's tangent points (s).
        case: the column the sentences are about.
        skip: the start transient left out (s).
    """
    tr = traces[case]
    m = fig9_steps(tr, tangent_times, skip)
    steps = m["steps"]
    ms = f"{1e3 * STEP_WINDOW_S:g} ms"
    t = np.asarray(tr["t"], float)[_motion(tr)]
    where = f"On the {case} panels after the start transient (t >= {skip:g} s) the {ms} mean"
    rule = f"{STEP_FACTOR:g} times its median change and a tenth of its panel's range"
    if not steps:
        text = f"{where} of e1..e3 does not step (no change above {rule})."
    else:
        largest = max(steps, key=lambda st: abs(st["jump"]))
        text = (
            f"{where} of e1..e3 steps {_times(len(steps))} (by more than {rule}; the largest "
            f"{_sci(abs(largest['jump']))} rad, e{largest['motor']} at {largest['t']:.2f} s)."
        )
    tangents = m["tangents"]
    if not tangents:
        if t.size:
            text += f" No tangent point falls within the run (t <= {t[-1]:.3g} s)."
    else:
        at = sum(st["at_tangent"] for st in steps)
        jumps = ", ".join(_sci(abs(x["jump"])) for x in tangents)
        times = ", ".join(f"{x['t']:.4g}" for x in tangents)
        top = max(tangents, key=lambda x: x["ratio"])
        lead = f" {at} of the steps fall" if at != 1 else " 1 of the steps falls"
        text += (
            (lead if steps else " No step falls")
            + f" within {1e3 * TANGENT_TOLERANCE_S:g} ms of a tangent point (dotted), where "
            f"the curvature jumps: across t = {times} s the mean jumps by {jumps} rad, at most "
            f"{top['ratio']:.0f} times its median change and {top['tick_ratio']:.1f} times "
            "its median tick-to-tick change."
        )
    if not steps or m["flips_share"] is None:
        return text
    changed = [st for st in steps if st["pattern_change"]]
    if changed:
        levels: list[float] = []
        for v in sorted(v for st in changed for v in (st["flips_before"], st["flips_after"])):
            if not levels or v - levels[-1] > 0.05:
                levels.append(v)
        away = [st for st in steps if not st["at_tangent"]]
        changed_away = sum(not st["at_tangent"] for st in changed)
        text += (
            f" {len(changed)} of the {len(steps)} steps"
            + (
                f" ({changed_away} of the {len(away)} away from a tangent point)"
                if tangents
                else ""
            )
            + " change MSMC's switching pattern: the share of ticks at which sgn(s) flips goes "
            "between "
            + ", ".join(f"{v:.2g}" for v in levels)
            + " across them (0: s stays on one side of the sliding surface, 1: it flips "
            "every tick)."
        )
    else:
        share = ", ".join(f"{v:.2f}" for v in m["flips_share"])
        text += (
            " No step changes MSMC's switching pattern (sgn(s) flips on a share "
            f"{share} of the ticks, e1..e3)."
        )
    one, rest = m["mean_abs_e_one_sided"], m["mean_abs_e_elsewhere"]
    if one is not None and rest is not None:
        text += (
            f" Where sgn(s) stays constant for {1e3 * ONE_SIDED_WINDOW_S:g} ms or more "
            f"(shaded) |e| averages {_sci(one)} rad, elsewhere {_sci(rest)} rad."
        )
    return text


def case_figure(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    title: str,
    path: str | os.PathLike[str] | None = None,
    tangent_times: Sequence[float] = (),
) -> Figure:
    """Fig. 9: one column per case, one row per motor, e (rad) against t (s) on each panel's
    own scale (the cases differ by orders of magnitude: on a shared scale dis0 would be a
    flat line); the path's tangent points dotted, and shaded where sgn(s) stays constant
    (:func:`one_sided`: no chattering), when the traces hold ``s``.

    Args:
        traces: {case label: traces} (``t`` s, ``e`` rad; ``s``, ``settling`` optional).
        title: the figure's title.
        path: the PNG; None writes nothing.
        tangent_times: times (s) to mark; () marks none.

    Returns:
        The Figure, its layout fitted.
    """
    fig = new_figure((12.0, 7.5))
    axes = fig.subplots(3, len(traces), sharex=True, squeeze=False)
    marked = shaded = False
    for j, (label, tr) in enumerate(traces.items()):
        rows = _motion(tr)
        t = np.asarray(tr["t"], float)[rows]
        e = np.asarray(tr["e"], float)[rows, :3]
        tangents = _in_range(tangent_times, t)
        marked |= bool(tangents)
        mask = one_sided(tr)
        for i in range(3):
            ax = axes[i, j]
            if mask is not None:
                for a, b in _spans(t, mask[:, i], ONE_SIDED_WINDOW_S):
                    ax.axvspan(a, b, color="0.88", lw=0, zorder=0)
                    shaded = True
            ax.plot(t, e[:, i], lw=0.5, color=f"C{j}")
            _mark_tangents(ax, tangents)
            ax.grid(alpha=0.3)
        axes[0, j].set_title(label)
        axes[-1, j].set_xlabel(_time_label(traces))
    for i in range(3):
        axes[i, 0].set_ylabel(f"e{i + 1} (rad)")
    handles: list[Artist] = []
    labels: list[str] = []
    if marked:
        handles.append(_tangent_handle())
        labels.append("tangent points (curvature jumps)")
    if shaded:
        handles.append(Patch(color="0.88", lw=0))
        labels.append(f"sgn(s) constant over {1e3 * ONE_SIDED_WINDOW_S:g} ms (no chattering)")
    if handles:
        legend_below(fig, handles, labels)
    fig.suptitle(title)
    return _finish(fig, path)


# ----------------------------------------------------------------------------- RMSE bars


def _disturbance_words(disturbance: str) -> str:
    from trimule_mj.plant.disturbance import MOTOR_DAMPING

    return {
        "dis0": "dis0: no disturbance",
        "dis1": DIS1_WORDS,
        "dis2": f"dis2: dis1 + unmodelled motor damping {MOTOR_DAMPING:g} N m s/rad",
    }.get(disturbance, disturbance)


def rmse_bar_figure(
    statistics: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """RMSE over the three motors per paper case and plant (rad, log axis): seed mean with its
    95 % interval, the paper's two values marked; saved to ``path`` if given."""
    names = [run_name(c, d) for c, d in RUNS]
    fig = new_figure((10.0, 5.5))
    ax = fig.subplots()
    x = np.arange(len(names))
    columns = figure_columns(statistics)
    width = 0.8 / len(columns)
    for j, plant in enumerate(columns):
        stats = [statistics[_on(n, plant)]["rmse_rad_all"] for n in names]
        mean = np.array([s["mean"] for s in stats])
        lo = np.array([s["ci95"][0] for s in stats])
        hi = np.array([s["ci95"][1] for s in stats])
        ax.bar(
            x + (j - (len(columns) - 1) / 2) * width,
            mean,
            width,
            yerr=[mean - lo, hi - mean],
            capsize=3,
            label=COLUMN_WORDS[plant],
        )
    for name, value in (("smc-dis1", PAPER_SMC_RMSE_RAD), ("msmc-dis1", PAPER_MSMC_RMSE_RAD)):
        k = names.index(name)
        ax.hlines(
            value,
            k - 0.45,
            k + 0.45,
            colors="black",
            linestyles="--",
            lw=1.5,
            label="paper (dis1)" if name == "smc-dis1" else "_nolegend_",
        )
    ax.set_yscale("log")
    ax.set_xticks(x, names)
    ax.set_xlabel("run (controller-disturbance)")
    ax.set_ylabel("RMSE over the three motors (rad), seed mean")
    disturbances = sorted({d for _, d in RUNS})
    fig.suptitle(
        "Tracking RMSE per run, seed mean and 95 % interval over seeds ("
        + "; ".join(_disturbance_words(d) for d in disturbances)
        + ")"
    )
    ax.grid(alpha=0.3, axis="y", which="both")
    handles, labels = ax.get_legend_handles_labels()
    legend_below(fig, handles, labels)
    return _finish(fig, path)


# ----------------------------------------------------------------------------- the set


FIGURE_COLUMNS = {"nominal": Case(), "cad": Case("cad"), "servo": Case(drive="servo")}
"""The figures' columns by label: the two plants on the ideal drive, and the nominal plant on
the servo drive (each from rest)."""
COLUMN_WORDS = {"nominal": "nominal plant", "cad": "cad plant", "servo": "servo drive"}


def figure_columns(names: Iterable[str]) -> list[str]:
    """The labels of :data:`FIGURE_COLUMNS` whose runs are among ``names`` (run names)."""
    have = set(names)
    return [k for k, case in FIGURE_COLUMNS.items() if case.run("msmc", "dis1") in have]


def _on(name: str, plant: str) -> str:
    """The run ``name`` (``msmc-dis1``) in the figure column ``plant``
    (:data:`FIGURE_COLUMNS`)."""
    controller, disturbance = name.split("-")
    return FIGURE_COLUMNS[plant].run(controller, disturbance)


def _suffix(plant: str) -> str:
    return "" if plant == "nominal" else f"_{plant}"


def fig8_traces(
    traces: Mapping[str, Mapping[str, np.ndarray]], plant: str
) -> dict[str, Mapping[str, np.ndarray]]:
    """Fig. 8's runs on ``plant``, {law label: traces}, from {run name: traces}."""
    return {LABEL[n.split("-")[0]]: traces[_on(n, plant)] for n in FIG8_RUNS}


def fig9_traces(
    traces: Mapping[str, Mapping[str, np.ndarray]], plant: str
) -> dict[str, Mapping[str, np.ndarray]]:
    """Fig. 9's runs on ``plant``, {disturbance: traces}, from {run name: traces}."""
    return {n.split("-")[1]: traces[_on(n, plant)] for n in FIG9_RUNS}


def figure_captions(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    tangent_times: Sequence[float],
    transient: float = TRANSIENT_S,
) -> dict[str, str]:
    """The computed sentences of Figs. 8 and 9 per plant, keyed as :func:`write_figures`'
    files (``fig8 nominal``, ``fig9 cad``, ...), from the same {run name: seed-0 traces} and
    tangent times (s) :func:`write_figures` draws."""
    out: dict[str, str] = {}
    for plant in figure_columns(traces):
        out[f"fig8 {plant}"] = fig8_caption(fig8_traces(traces, plant), transient)
        out[f"fig9 {plant}"] = fig9_caption(
            fig9_traces(traces, plant), tangent_times, skip=transient
        )
    return out


def iter_figures(
    checks: Mapping[str, Any],
    traces: Mapping[str, Mapping[str, np.ndarray]],
    statistics: Mapping[str, Mapping[str, Any]],
    tangent_times: Sequence[float],
    damping: Mapping[str, Mapping[str, Any]] | None = None,
) -> Iterator[tuple[str, str, Figure]]:
    """Every figure of the report, one at a time: (caption key, file name, Figure).
    Arguments as :func:`write_figures`'."""
    first = next(iter(checks.values()))
    for wrist, variant in first.analytic:
        columns = {
            p: (c.t, c.plant[wrist], c.analytic[(wrist, variant)]) for p, c in checks.items()
        }
        fig = torque_comparison_figure(
            columns,
            tangent_times,
            f"Fig. 6: S path driving torque, {WRIST_WORDS.get(wrist, wrist)}, {variant} model",
        )
        yield f"fig6 {wrist} {variant}", f"fig6_torque_{wrist}_{variant}.png", fig
    dis1 = traces["msmc-dis1"]
    yield "fig7", "fig7_disturbance.png", disturbance_figure(dis1["t"], dis1["disturbance"])
    for plant in figure_columns(traces):
        fig = error_figure(
            fig8_traces(traces, plant),
            f"Fig. 8: tracking errors under {DIS1_WORDS}, {COLUMN_WORDS[plant]}, seed {SEED}",
        )
        yield f"fig8 {plant}", f"fig8_errors_dis1{_suffix(plant)}.png", fig
        fig = case_figure(
            fig9_traces(traces, plant),
            f"Fig. 9: MSMC errors, each panel on its own scale, dis0 / dis1 (variance "
            f"0.02 N^2 m^2) / dis2 (dis1 + damping), {COLUMN_WORDS[plant]}, seed {SEED}",
            tangent_times=tangent_times,
        )
        yield f"fig9 {plant}", f"fig9_msmc_disturbances{_suffix(plant)}.png", fig
    yield "rmse", "rmse_bars.png", rmse_bar_figure(statistics)
    if damping:
        from trimule_mj.experiments.damping import damping_figure

        yield "damping", "fig9_damping.png", damping_figure(damping)


def write_figures(
    checks: Mapping[str, Any],
    traces: Mapping[str, Mapping[str, np.ndarray]],
    metrics: Mapping[str, Mapping[str, Any]],
    statistics: Mapping[str, Mapping[str, Any]],
    tangent_times: Sequence[float],
    fig_dir: Path,
    damping: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, str]:
    """Every figure into ``fig_dir``; returns {caption key: file name}.

    Args:
        checks: {plant: TorqueCheck} (:func:`trimule_mj.sim.torque_check.torque_check`).
        traces: {run name: seed-0 traces}, the run names of :func:`run_name`.
        metrics: {run name: seed-0 metrics} (kept for callers' symmetry; figures use traces).
        statistics: {run name: seed statistics}
            (:func:`trimule_mj.experiments.seeds.seed_statistics`).
        tangent_times: times (s) of the path's tangent points, marked on Figs. 6 and 9.
        fig_dir: output folder (created).
        damping: per-law ratios of a damping study
            (:func:`trimule_mj.experiments.damping.damping_ratios`); None: no sweep figure.
    """
    del metrics
    fig_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    for key, name, fig in iter_figures(checks, traces, statistics, tangent_times, damping):
        save_figure(fig, fig_dir / name)
        files[key] = name
    return files
