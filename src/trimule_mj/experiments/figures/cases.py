"""Fig. 9: MSMC under dis0, dis1 and dis2, with the computed caption (steps at the tangent points,
one-sided stretches)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from trimule_mj.experiments.case_study import (
    TRANSIENT_S,
)
from trimule_mj.experiments.figures.common import (
    ONE_SIDED_FLIPS,
    ONE_SIDED_WINDOW_S,
    PATTERN_CHANGE,
    PATTERN_GAP_S,
    PATTERN_SPAN_S,
    STEP_FACTOR,
    STEP_RANGE_SHARE,
    STEP_SPACING_S,
    STEP_WINDOW_S,
    TANGENT_TOLERANCE_S,
    in_range,
    mark_tangents,
    motion_rows,
    sci,
    tangent_handle,
    ticks,
    time_label,
)
from trimule_mj.plotting import (
    _finish,
    legend_below,
    new_figure,
)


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
    rows = motion_rows(tr)
    t = np.asarray(tr["t"], float)[rows]
    flips = _flips(np.asarray(tr["s"], float)[rows, :3]).astype(float)
    n = ticks(t, ONE_SIDED_WINDOW_S)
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
    rows = motion_rows(tr) & (np.asarray(tr["t"], float) >= skip)
    t = np.asarray(tr["t"], float)[rows]
    e = np.asarray(tr["e"], float)[rows, :3]
    s = np.asarray(tr["s"], float)[rows, :3] if "s" in tr else None
    flips = None if s is None else _flips(s)
    n = ticks(t, STEP_WINDOW_S)
    count = t.size
    steps: list[dict[str, Any]] = []
    typical = np.full(3, np.nan)
    tick = np.full(3, np.nan)
    signals = []
    tangents_in = in_range(tangent_times, t)
    for i in range(3):
        d = _step_signal(e[:, i], n)
        signals.append(d)
        a = np.abs(d)
        inner = a[n : count - n] if count > 2 * n else a
        typical[i] = float(np.median(inner)) if inner.size else 0.0
        tick[i] = float(np.median(np.abs(np.diff(e[:, i])))) if count > 1 else 0.0
        mean = np.convolve(e[:, i], np.ones(n) / n, mode="valid") if count >= n else e[:, i]
        threshold = max(STEP_FACTOR * typical[i], STEP_RANGE_SHARE * float(np.ptp(mean)))
        if threshold > 0.0:
            steps += _motor_steps(i, t, d, typical[i], threshold, flips, tangents_in)
    steps.sort(key=lambda st: (st["t"], st["motor"]))
    out: dict[str, Any] = {
        "steps": steps,
        "typical_change_rad": typical.tolist(),
        "typical_tick_rad": tick.tolist(),
        "tangents": [_tangent_jump(x, t, signals, typical, tick) for x in tangents_in],
        "flips_share": None if flips is None else flips[1:].mean(axis=0).tolist(),
        "mean_abs_e_one_sided": None,
        "mean_abs_e_elsewhere": None,
    }
    mask = one_sided(tr)
    if mask is not None:
        mask = mask[np.asarray(tr["t"], float)[motion_rows(tr)] >= skip]
        if mask.any():
            out["mean_abs_e_one_sided"] = float(np.mean(np.abs(e[mask])))
        if (~mask).any():
            out["mean_abs_e_elsewhere"] = float(np.mean(np.abs(e[~mask])))
    return out


def _step_signal(e: np.ndarray, n: int) -> np.ndarray:
    """The step signal of one motor's error (rad): at each tick the mean of ``e`` over the
    ``n`` ticks after it minus that over the ``n`` before it; 0 where a window does not fit."""
    count = e.size
    d = np.zeros(count)
    if count > 2 * n:
        c = np.concatenate([[0.0], np.cumsum(e)])
        idx = np.arange(n, count - n + 1)
        d[idx] = (c[idx + n] - c[idx]) / n - (c[idx] - c[idx - n]) / n
    return d


def _motor_steps(
    i: int,
    t: np.ndarray,
    d: np.ndarray,
    typical: float,
    threshold: float,
    flips: np.ndarray | None,
    tangents_in: Sequence[float],
) -> list[dict[str, Any]]:
    """Motor ``i``'s steps: the local maxima of |d| (its step signal) above ``threshold``,
    largest first and :data:`STEP_SPACING_S` apart, each with its switching pattern around it
    (:func:`fig9_steps`' ``steps``)."""
    a = np.abs(d)
    chosen: list[int] = []
    for candidate in np.argsort(a)[::-1]:
        if a[candidate] <= threshold:
            break
        if all(abs(t[candidate] - t[m]) >= STEP_SPACING_S for m in chosen):
            chosen.append(int(candidate))
    steps = []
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
                "ratio": float(a[k] / typical) if typical > 0 else float("inf"),
                "at_tangent": any(abs(t[k] - x) <= TANGENT_TOLERANCE_S for x in tangents_in),
                "flips_before": before,
                "flips_after": after,
                "pattern_change": before is not None
                and after is not None
                and abs(after - before) >= PATTERN_CHANGE,
            }
        )
    return steps


def _tangent_jump(
    x: float,
    t: np.ndarray,
    signals: Sequence[np.ndarray],
    typical: np.ndarray,
    tick: np.ndarray,
) -> dict[str, float]:
    """The largest step signal of any motor within :data:`TANGENT_TOLERANCE_S` of the tangent
    point ``x`` (s), with its ratios to the motor's typical change and tick."""
    near = np.abs(t - x) <= TANGENT_TOLERANCE_S
    best = {"t": x, "jump": 0.0, "ratio": 0.0, "tick_ratio": 0.0}
    for i in range(3):
        a = np.abs(signals[i]) * near
        j = int(np.argmax(a))
        if a[j] > abs(best["jump"]):
            best["jump"] = float(signals[i][j])
            best["ratio"] = float(a[j] / typical[i]) if typical[i] > 0 else float("inf")
            best["tick_ratio"] = float(a[j] / tick[i]) if tick[i] > 0 else float("inf")
    return best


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
    t = np.asarray(tr["t"], float)[motion_rows(tr)]
    where = f"On the {case} panels after the start transient (t >= {skip:g} s) the {ms} mean"
    rule = f"{STEP_FACTOR:g} times its median change and a tenth of its panel's range"
    if not steps:
        text = f"{where} of e1..e3 does not step (no change above {rule})."
    else:
        largest = max(steps, key=lambda st: abs(st["jump"]))
        text = (
            f"{where} of e1..e3 steps {_times(len(steps))} (by more than {rule}; the largest "
            f"{sci(abs(largest['jump']))} rad, e{largest['motor']} at {largest['t']:.2f} s)."
        )
    tangents = m["tangents"]
    if not tangents:
        if t.size:
            text += f" No tangent point falls within the run (t <= {t[-1]:.3g} s)."
    else:
        at = sum(st["at_tangent"] for st in steps)
        jumps = ", ".join(sci(abs(x["jump"])) for x in tangents)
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
    text += _pattern_words(m, steps, bool(tangents))
    one, rest = m["mean_abs_e_one_sided"], m["mean_abs_e_elsewhere"]
    if one is not None and rest is not None:
        text += (
            f" Where sgn(s) stays constant for {1e3 * ONE_SIDED_WINDOW_S:g} ms or more "
            f"(shaded) |e| averages {sci(one)} rad, elsewhere {sci(rest)} rad."
        )
    return text


def _pattern_words(m: Mapping[str, Any], steps: list[dict[str, Any]], tangents: bool) -> str:
    """The sentence on how the steps change MSMC's switching pattern (:func:`fig9_caption`;
    ``m`` is :func:`fig9_steps`' result)."""
    changed = [st for st in steps if st["pattern_change"]]
    if changed:
        levels: list[float] = []
        for v in sorted(v for st in changed for v in (st["flips_before"], st["flips_after"])):
            if not levels or v - levels[-1] > 0.05:
                levels.append(v)
        away = [st for st in steps if not st["at_tangent"]]
        changed_away = sum(not st["at_tangent"] for st in changed)
        return (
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
    share = ", ".join(f"{v:.2f}" for v in m["flips_share"])
    return (
        " No step changes MSMC's switching pattern (sgn(s) flips on a share "
        f"{share} of the ticks, e1..e3)."
    )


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
        rows = motion_rows(tr)
        t = np.asarray(tr["t"], float)[rows]
        e = np.asarray(tr["e"], float)[rows, :3]
        tangents = in_range(tangent_times, t)
        marked |= bool(tangents)
        mask = one_sided(tr)
        for i in range(3):
            ax = axes[i, j]
            if mask is not None:
                for a, b in _spans(t, mask[:, i], ONE_SIDED_WINDOW_S):
                    ax.axvspan(a, b, color="0.88", lw=0, zorder=0)
                    shaded = True
            ax.plot(t, e[:, i], lw=0.5, color=f"C{j}")
            mark_tangents(ax, tangents)
            ax.grid(alpha=0.3)
        axes[0, j].set_title(label)
        axes[-1, j].set_xlabel(time_label(traces))
    for i in range(3):
        axes[i, 0].set_ylabel(f"e{i + 1} (rad)")
    handles: list[Artist] = []
    labels: list[str] = []
    if marked:
        handles.append(tangent_handle())
        labels.append("tangent points (curvature jumps)")
    if shaded:
        handles.append(Patch(color="0.88", lw=0))
        labels.append(f"sgn(s) constant over {1e3 * ONE_SIDED_WINDOW_S:g} ms (no chattering)")
    if handles:
        legend_below(fig, handles, labels)
    fig.suptitle(title)
    return _finish(fig, path)
