"""Figs. 7 and 8: the imposed disturbance, and PID, SMC and MSMC under dis1 with the computed
caption."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from trimule_mj.experiments.case_study import (
    SEED,
    TRANSIENT_S,
)
from trimule_mj.experiments.figures.common import (
    DIS1_WORDS,
    MOTORS,
    RMS_WINDOW_S,
    motion_rows,
    running_rms,
    sci,
    time_label,
)
from trimule_mj.plotting import (
    _finish,
    legend_below,
    new_figure,
)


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


def _law_rms(tr: Mapping[str, np.ndarray], transient: float) -> tuple[float, np.ndarray]:
    """RMS (rad) over the three motors and per motor of the motion rows t >= transient."""
    rows = motion_rows(tr) & (np.asarray(tr["t"], float) >= transient)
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
    axes = _error_axes(fig, n)
    env_handle = raw_handle = None
    whole_handles = []
    for j, law in enumerate(laws):
        tr = traces[law]
        rows = motion_rows(tr)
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
                    f"RMS {sci(per_motor[i])} rad",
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
    xlabel = time_label(traces)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    drawn = raw_handle is not None and env_handle is not None
    _error_legend(fig, drawn, whole_handles, laws, ms, transient)
    fig.suptitle(title)
    return _finish(fig, path)


def _error_axes(fig: Figure, n: int) -> np.ndarray:
    """Fig. 8's (3, n + 1) axes: the n runs' columns share both scales, the last column (the
    whole runs) its own."""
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
    return axes


def _error_legend(
    fig: Figure,
    drawn: bool,
    whole_handles: list[Artist],
    laws: list[str],
    ms: str,
    transient: float,
) -> None:
    """Fig. 8's legend below the panels (``drawn``: the per-run columns have lines)."""
    handles: list[Artist] = []
    labels: list[str] = []
    if drawn:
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


MARGIN_SDS = 2.0
"""Fig. 8's caption names a band narrower or wider than the next in its order only when seed
0's gap between the two exceeds this many standard deviations of that gap over the seeds
(paired by seed): a gap another seed's draw would rarely reverse."""


def band_groups(
    total: Mapping[str, float], seeds: Mapping[str, Sequence[float]] | None
) -> list[list[str]]:
    """The laws in order of their band (``total``: seed 0's RMS, rad), narrowest first,
    grouped where they are alike: a new group starts only where seed 0's gap to the previous
    law exceeds :data:`MARGIN_SDS` standard deviations of the same gap over the seeds
    (``seeds``: {law: the RMS after the transient per seed, paired by seed}). Fewer than two
    seeds of a pair leave its variation unknown, and the two alike."""
    order = sorted(total, key=lambda law: total[law])
    groups = [[order[0]]]
    for lo, hi in zip(order, order[1:], strict=False):
        a = np.asarray((seeds or {}).get(lo, ()), float)
        b = np.asarray((seeds or {}).get(hi, ()), float)
        apart = False
        if a.size >= 2 and a.size == b.size:
            spread = float(np.std(b - a, ddof=1))
            apart = total[hi] - total[lo] > MARGIN_SDS * spread
        if apart:
            groups.append([hi])
        else:
            groups[-1].append(hi)
    return groups


def _named(group: list[str], end: str) -> str:
    if len(group) == 1:
        return f"{group[0]}'s band is the {end}"
    return " and ".join(f"{law}'s" for law in group) + f" bands, alike, are the {end}"


def fig8_caption(
    traces: Mapping[str, Mapping[str, np.ndarray]],
    transient: float = TRANSIENT_S,
    seeds: Mapping[str, Sequence[float]] | None = None,
) -> str:
    """Fig. 8's comparative sentence, computed from the data the figure draws: which law's
    error band after the start transient is the narrowest and which the widest (RMS over
    the three motors, rad), each named only by a margin beyond seed-to-seed variation
    (:func:`band_groups`), seed 0's motor-by-motor order where it differs, and the start
    transient's peak.

    Args:
        traces: {law label: traces}, as :func:`error_figure` takes them (``t`` s, ``e`` rad).
        transient: where the after-transient window starts (s).
        seeds: {law label: RMS over the three motors after ``transient`` per seed (rad),
            paired by seed}; None or one seed: no seed-to-seed variation, so no band is named.
    """
    laws = list(traces)
    rms = {law: _law_rms(traces[law], transient) for law in laws}
    total = {law: r[0] for law, r in rms.items() if np.isfinite(r[0])}
    if not total:
        return f"The runs end before t = {transient:g} s: no error band after the transient."
    order = sorted(total, key=lambda law: total[law])
    listed = ", ".join(f"{law} {sci(total[law])} rad" for law in order)
    if len(order) == 1:
        text = (
            f"After the start transient (t >= {transient:g} s) the RMS of {order[0]}'s error "
            f"over the three motors is {sci(total[order[0]])} rad."
        )
    else:
        groups = band_groups(total, seeds)
        n = min((len(v) for v in (seeds or {}).values()), default=0)
        rule = (
            f"a band is named narrower or wider than the next only when seed 0's gap exceeds "
            f"{MARGIN_SDS:g} standard deviations of that gap over the {n} seeds"
            if n >= 2
            else "with one seed there is no seed-to-seed variation to judge a gap by, so "
            "none is named narrower or wider"
        )
        head = f"After the start transient (t >= {transient:g} s) "
        if len(groups) == 1:
            text = head + f"the bands are alike (RMS over the three motors: {listed}; {rule})"
        else:
            text = (
                head
                + _named(groups[0], "narrowest")
                + " and "
                + _named(groups[-1], "widest").replace(" band is the ", " the ")
                + f" (RMS over the three motors: {listed}; {rule})"
            )
        text += _motor_order(rms, groups) + "."
    peaks = {}
    for law in laws:
        tr = traces[law]
        rows = motion_rows(tr) & (np.asarray(tr["t"], float) < transient)
        e = np.asarray(tr["e"], float)[rows, :3]
        if e.size:
            peaks[law] = float(np.max(np.abs(e)))
    if peaks:
        top = max(peaks, key=lambda law: peaks[law])
        others = ", ".join(f"{sci(peaks[law])} ({law})" for law in peaks if law != top)
        text += (
            f" Before t = {transient:g} s the largest |e| is {top}'s, {sci(peaks[top])} rad"
            + (f", against {others}" if others else "")
            + "."
        )
    return text


def _motor_order(rms: Mapping[str, tuple[float, np.ndarray]], groups: list[list[str]]) -> str:
    """Seed 0's motor-by-motor widest and narrowest where they differ from a band the caption
    names (a group of one); nothing where it names none."""
    laws = [law for g in groups for law in g]
    per_motor = [{law: float(rms[law][1][i]) for law in laws} for i in range(3)]
    parts = []
    for group, pick, end in ((groups[-1], max, "widest"), (groups[0], min, "narrowest")):
        if len(group) != 1 or len(groups) == 1:
            continue
        found = [pick(m, key=m.__getitem__) for m in per_motor]
        if any(w != group[0] for w in found):
            parts.append(
                f"seed 0's {end} motor by motor is "
                + ", ".join(f"{w} (e{i + 1})" for i, w in enumerate(found))
            )
    return ("; " + " and ".join(parts)) if parts else ""
