"""Every PNG the package writes keeps its legends and titles inside the canvas, its titles say
what it draws, and the captions' comparisons are computed from the data the figures draw.

Inputs are small synthetic traces (a few seconds at 1 kHz) and the S path sampled coarsely:
each test takes well under a few seconds.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from trimule_mj import plotting
from trimule_mj.experiments import figures as F
from trimule_mj.experiments.case_study import RUNS, TRANSIENT_S, run_name
from trimule_mj.experiments.damping import damping_figure
from trimule_mj.experiments.study.report import distribution_figure
from trimule_mj.experiments.study.spec import load_study
from trimule_mj.names import LAWS, PLANTS, TORQUE_PLANTS, VARIANTS
from trimule_mj.path import outputs as path_outputs
from trimule_mj.sim.torque_check import TorqueCheck

DT = 0.001
TANGENTS = (0.7, 1.4)


# ----------------------------------------------------------------------------- helpers


def _texts(fig: Figure) -> Iterator[tuple[str, Any]]:
    sup = plotting.suptitle_artist(fig)
    if sup is not None and sup.get_text():
        yield "suptitle", sup
    for k, ax in enumerate(fig.axes):
        for title in plotting.title_artists(ax):
            if title.get_text():
                yield f"axes {k} title {title.get_text()!r}", title
    for k, leg in enumerate(fig.legends):
        yield f"figure legend {k}", leg
    for k, ax in enumerate(fig.axes):
        if ax.get_legend() is not None:
            yield f"axes {k} legend", ax.get_legend()


def outside_canvas(fig: Figure) -> list[str]:
    """Every legend and title whose window extent leaves the canvas, after the layout the
    saving does (the figure is saved the way the package saves it, into memory)."""
    buf = io.BytesIO()
    plotting.save_figure(fig, buf)
    width, height = _png_size(buf.getvalue())
    box = fig.bbox
    assert (width, height) == (round(box.width), round(box.height))  # the saved canvas
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]  # Agg's
    bad = []
    for name, artist in _texts(fig):
        ext = artist.get_window_extent(renderer)
        tol = 0.5
        if (
            ext.x0 < box.x0 - tol
            or ext.x1 > box.x1 + tol
            or ext.y0 < box.y0 - tol
            or ext.y1 > box.y1 + tol
        ):
            bad.append(f"{name}: {ext.bounds} outside {box.bounds}")
    return bad


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def _titles(fig: Figure) -> list[str]:
    return [a.get_text() for name, a in _texts(fig) if "legend" not in name]


def _trace(
    amplitude: float, seed: int, duration: float = 2.0, hold: float = 0.0
) -> dict[str, np.ndarray]:
    """A synthetic run: noise of the given RMS (rad) on e1..e3, a start transient, and
    a settling hold of ``hold`` s at negative times with a huge error that no figure or
    caption may show."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(-hold, duration, DT), 9)
    n = t.size
    e = np.zeros((n, 5))
    e[:, :3] = amplitude * rng.standard_normal((n, 3))
    e[:, :3] += 10 * amplitude * np.exp(-np.clip(t, 0, None) / 0.05)[:, None] * (t >= 0)[:, None]
    e[t < 0, :3] = 1.0
    out = {
        "t": t,
        "e": e,
        "s": rng.standard_normal((n, 3)),
        "tau": rng.standard_normal((n, 5)),
        "disturbance": 0.141 * rng.standard_normal((n, 3)),
    }
    if hold:
        out["settling"] = t < 0
    return out


@pytest.fixture(scope="module")
def traces() -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for p in PLANTS:
        for k, (c, d) in enumerate(RUNS):
            out[run_name(c, d, p)] = _trace(1e-3 * (1 + k), seed=k, hold=0.2)
    return out


@pytest.fixture(scope="module")
def checks() -> dict[str, TorqueCheck]:
    t = np.linspace(0.0, 2.0, 201)
    base = np.column_stack([np.sin(t + k) for k in range(3)])
    plant = {w: base * (1 + k) for k, w in enumerate(TORQUE_PLANTS)}
    analytic = {
        (w, v): plant[w] + 0.01 * (j + 1) for w in TORQUE_PLANTS for j, v in enumerate(VARIANTS)
    }
    return {p: TorqueCheck(t, plant, analytic) for p in PLANTS}


@pytest.fixture(scope="module")
def statistics() -> dict[str, dict[str, Any]]:
    out = {}
    for p in PLANTS:
        for k, (c, d) in enumerate(RUNS):
            m = 1e-3 * (1 + k)
            out[run_name(c, d, p)] = {"rmse_rad_all": {"mean": m, "ci95": [0.9 * m, 1.1 * m]}}
    return out


@pytest.fixture(scope="module")
def ratios() -> dict[str, dict[str, Any]]:
    c = [0.001, 0.003, 0.01, 0.03, 0.1]
    out = {}
    for k, law in enumerate(LAWS):
        r = [1.0 + (k + 1) * x for x in c]
        out[law] = {
            "damping": c,
            "ratio": r,
            "ratio_ci95": [[0.9 * v for v in r], [1.1 * v for v in r]],
        }
    return out


# ----------------------------------------------------------------------------- every PNG


REPORT_KEYS = (
    *(f"fig6 {w} {v}" for w in TORQUE_PLANTS for v in VARIANTS),
    "fig7",
    *(f"fig{n} {p}" for p in PLANTS for n in (8, 9)),
    "rmse",
    "damping",
)
"""The caption keys of every figure write_figures writes (with a damping study)."""


class ReportFigures:
    """The report's figures, built one by one by iter_figures as the tests ask for them."""

    def __init__(self, figures: Iterator[tuple[str, str, Figure]]) -> None:
        self._figures = figures
        self.built: dict[str, tuple[str, Figure]] = {}

    def __getitem__(self, key: str) -> tuple[str, Figure]:
        while key not in self.built:
            k, name, fig = next(self._figures)
            self.built[k] = (name, fig)
        return self.built[key]

    def all(self) -> dict[str, tuple[str, Figure]]:
        for k, name, fig in self._figures:
            self.built[k] = (name, fig)
        return self.built


@pytest.fixture(scope="module")
def report_figures(checks: dict, traces: dict, statistics: dict, ratios: dict) -> ReportFigures:
    return ReportFigures(F.iter_figures(checks, traces, statistics, TANGENTS, ratios))


@pytest.mark.parametrize("key", REPORT_KEYS)
def test_report_figure_keeps_legends_and_titles_inside_the_canvas(
    report_figures: ReportFigures, key: str
) -> None:
    name, fig = report_figures[key]
    assert name.endswith(".png")
    assert outside_canvas(fig) == [], name


def test_write_figures_draws_exactly_these_figures(report_figures: ReportFigures) -> None:
    assert sorted(report_figures.all()) == sorted(REPORT_KEYS)


@pytest.mark.parametrize("plant", ["nominal", "cad"])
def test_trimule_torques_figure_keeps_its_legend_inside(plant: str) -> None:
    # the titles cli.py's _cmd_torques gives them; its single column once clipped the legend
    # at both edges (x0 = -23 px, x1 = 623 px on a 600 px canvas)
    t = np.linspace(0.0, 16.0, 161)
    tau = np.column_stack([np.sin(t + k) for k in range(3)])
    which = "" if plant == "nominal" else f"{plant} plant, "
    for wrist in TORQUE_PLANTS:
        mode = f"{which}{wrist}" if which else f"{wrist} plant"
        fig = F.torque_figure(t, tau, tau + 0.01, f"S path driving torque: {mode}, exact model")
        assert outside_canvas(fig) == []


def test_damping_and_study_figures_keep_legends_and_titles_inside(ratios: dict) -> None:
    assert outside_canvas(damping_figure(ratios)) == []
    spec = load_study("small")
    rows = []
    for i, c in enumerate(spec.controllers):
        for d in spec.disturbances:
            for k in range(6):
                rows.append(
                    {
                        "controller": c,
                        "disturbance": d,
                        "status": "ok" if k else "failed",
                        "rmse_rad_all": 1e-3 * (1 + i + 0.1 * k),
                    }
                )
    fig = distribution_figure(spec, rows, "rmse_rad_all", "RMSE over the three motors (rad)")
    assert outside_canvas(fig) == []
    assert any("small" in text for text in _titles(fig))


def test_path_figures_keep_titles_inside_and_joints_has_a_title() -> None:
    from trimule_mj import s_path

    traj = s_path()
    t = path_outputs.sample_times(traj, 0.05)
    theta, theta_dot, _ = traj.sample(t)
    figs = [
        path_outputs.path_figure(traj),
        path_outputs.speed_figure(traj, t, traj.speed(t)),
        path_outputs.joints_figure(t, theta, theta_dot),
    ]
    for fig in figs:
        assert outside_canvas(fig) == []
    assert "Joint commands" in " ".join(_titles(figs[2]))


# ----------------------------------------------------------------------------- titles


def test_titles_say_what_is_drawn(report_figures: ReportFigures) -> None:
    for wrist in TORQUE_PLANTS:
        title = " ".join(_titles(report_figures[f"fig6 {wrist} exact"][1])[0].split())
        assert F.WRIST_WORDS[wrist] in title
        assert title.count("wrist") == 1, title  # not "wrist locked wrist"
    rmse = " ".join(" ".join(_titles(report_figures["rmse"][1])).split())
    for d in dict.fromkeys(d for _, d in RUNS):  # every disturbance its bars show
        assert f"{d}:" in rmse, (d, rmse)


# ----------------------------------------------------------------------------- Fig. 8


def _fig8(amplitudes: dict[str, float], hold: float = 0.0) -> dict[str, dict[str, np.ndarray]]:
    return {law: _trace(a, seed=k, hold=hold) for k, (law, a) in enumerate(amplitudes.items())}


def test_fig8_panels_share_one_scale_and_draw_raw_error_and_running_rms() -> None:
    traces = _fig8({"PID": 2e-3, "SMC": 3e-3, "MSMC": 1e-3}, hold=0.3)
    fig = F.error_figure(traces, "Fig. 8")
    axes = np.array(fig.axes).reshape(3, 4)
    limits = {axes[i, j].get_ylim() for i in range(3) for j in range(3)}
    assert len(limits) == 1  # one y scale for every law's panels
    for i in range(3):
        for j, law in enumerate(traces):
            lines = axes[i, j].get_lines()
            raw, upper, lower = lines[0], lines[1], lines[2]
            assert raw.get_alpha() < 0.5 and upper.get_linewidth() > 3 * raw.get_linewidth()
            t = traces[law]["t"]
            motion = t >= 0
            rms = F.running_rms(traces[law]["e"][motion, :3], t[motion])[:, i]
            late = t[motion] >= TRANSIENT_S
            np.testing.assert_allclose(upper.get_ydata(), rms[late])
            np.testing.assert_allclose(lower.get_ydata(), -rms[late])
    for ax in fig.axes:  # the settling hold is not drawn
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(), float)
            if x.size > 2:
                assert x.min() >= 0.0
    legend = " ".join(t.get_text() for t in fig.legends[0].get_texts())
    assert "50 ms" in legend
    assert outside_canvas(fig) == []


def test_running_rms_of_a_sine_is_its_amplitude_over_root_two() -> None:
    t = np.arange(0.0, 1.0, DT)
    e = 3e-3 * np.sin(2 * np.pi * 100 * t)  # 5 periods per 50 ms window
    rms = F.running_rms(e, t, 0.05)
    np.testing.assert_allclose(rms[100:-100], 3e-3 / np.sqrt(2), rtol=1e-2)


def _seeds(centres: dict[str, float], wobble: float) -> dict[str, list[float]]:
    """Per-seed RMS of each law (rad), four seeds paired: the law's value times 1 +/- wobble,
    the laws' draws independent of each other."""
    signs = {
        law: np.array([1, -1, 1, -1])[np.roll(np.arange(4), k)] for k, law in enumerate(centres)
    }
    return {law: list(v * (1.0 + wobble * signs[law])) for law, v in centres.items()}


def test_fig8_caption_names_the_narrowest_and_widest_band_from_the_data() -> None:
    traces = _fig8({"PID": 2e-3, "SMC": 3e-3, "MSMC": 1e-3}, hold=0.3)
    seeds = _seeds({"PID": 2e-3, "SMC": 3e-3, "MSMC": 1e-3}, 0.01)
    text = F.fig8_caption(traces, TRANSIENT_S, seeds)
    rms = {}
    for law, tr in traces.items():
        late = tr["t"] >= TRANSIENT_S
        rms[law] = np.sqrt(np.mean(tr["e"][late, :3] ** 2))
    assert "MSMC's band is the narrowest and SMC's the widest" in text
    assert f"{F.MARGIN_SDS:g} standard deviations of that gap over the 4 seeds" in text
    for law, v in rms.items():
        assert f"{law} {v:.2e} rad" in text
    assert "1.00e+00" not in text  # the hold's error is not counted
    # another order, another sentence: nothing is hard-coded
    text = F.fig8_caption(
        _fig8({"PID": 4e-3, "SMC": 1e-3, "MSMC": 2e-3}),
        seeds=_seeds({"PID": 4e-3, "SMC": 1e-3, "MSMC": 2e-3}, 0.01),
    )
    assert "SMC's band is the narrowest and PID's the widest" in text


def test_fig8_caption_names_no_widest_band_within_seed_to_seed_variation() -> None:
    traces = _fig8({"PID": 2.9e-3, "SMC": 3e-3, "MSMC": 1e-3})
    rms = {law: F.errors._law_rms(tr, TRANSIENT_S)[0] for law, tr in traces.items()}
    gap = rms["SMC"] - rms["PID"]
    assert 0 < gap < 0.05 * rms["SMC"]  # a few per cent apart in seed 0
    # Seeds that move the gap by more than half of it: PID and SMC alike.
    text = F.fig8_caption(traces, seeds=_seeds({"PID": 2.9e-3, "SMC": 3e-3, "MSMC": 1e-3}, 0.05))
    assert "MSMC's band is the narrowest and PID's and SMC's bands, alike, are the widest" in text
    assert "motor by motor" not in text
    # Seeds that hardly move it: the gap is beyond their variation, SMC is the widest.
    text = F.fig8_caption(traces, seeds=_seeds({"PID": 2.9e-3, "SMC": 3e-3, "MSMC": 1e-3}, 1e-4))
    assert "MSMC's band is the narrowest and SMC's the widest" in text
    # One seed, or none: no variation to judge by, so no band is named.
    for seeds in (None, {law: [v] for law, v in rms.items()}):
        text = F.fig8_caption(traces, seeds=seeds)
        assert "the bands are alike" in text and "narrowest" not in text
        assert "no seed-to-seed variation" in text


def test_band_groups_split_only_beyond_the_margin() -> None:
    total = {"A": 1.0, "B": 1.1, "C": 2.0}
    seeds = {"A": [1.0, 1.0, 1.0], "B": [1.1, 1.3, 0.9], "C": [2.0, 2.01, 1.99]}
    # A-B: gap 0.1 against 2 x sd([0.1, 0.3, -0.1]) = 0.4: alike; B-C: 0.9 against 2 x 0.2.
    assert F.band_groups(total, seeds) == [["A", "B"], ["C"]]
    seeds["B"] = [1.1, 1.1, 1.1]
    assert F.band_groups(total, seeds) == [["A"], ["B"], ["C"]]
    assert F.band_groups(total, None) == [["A", "B", "C"]]


def test_fig8_caption_says_when_motors_order_differently() -> None:
    traces = _fig8({"PID": 2e-3, "SMC": 2.5e-3, "MSMC": 1e-3})
    traces["PID"]["e"][:, 1] *= 3.0  # PID widest on e2 only
    rms = {law: F.errors._law_rms(tr, TRANSIENT_S)[0] for law, tr in traces.items()}
    text = F.fig8_caption(traces, seeds=_seeds(rms, 1e-3))
    assert "PID (e2)" in text and "SMC (e1)" in text


# ----------------------------------------------------------------------------- Fig. 9


def _dis0(duration: float = 2.0) -> dict[str, np.ndarray]:
    """A dis0-like run: a chattering band (sgn(s) flips every tick) whose mean steps by
    2e-5 rad at the tangent point 0.7 s, then at 1.1 s s stays positive (the band collapses)
    and the mean drops by 1e-4 rad; e2, e3 smooth."""
    t = np.round(np.arange(0.0, duration, DT), 9)
    n = t.size
    alt = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    one_sided = t >= 1.1
    e = np.zeros((n, 5))
    e[:, 0] = 1.2e-4 + 2e-5 * (t >= 0.7) - 1e-4 * one_sided + np.where(one_sided, 0.0, 2e-5 * alt)
    e[:, 1] = 1e-5 * np.sin(t)
    e[:, 2] = -1e-5 * np.cos(t)
    e[:, :3] += 1e-7 * np.random.default_rng(3).standard_normal((n, 3))
    s = np.column_stack([np.where(one_sided, 1.0, alt), np.ones(n), -np.ones(n)])
    return {"t": t, "e": e, "s": s}


def test_fig9_steps_find_the_tangent_step_and_the_pattern_switch() -> None:
    dis0 = _dis0()
    dis0["e"][:100, :3] += 1e-3  # a start transient: no step of the figure
    m = F.fig9_steps(dis0, TANGENTS)
    steps = [
        (st["motor"], round(st["t"], 2), st["at_tangent"], st["pattern_change"])
        for st in m["steps"]
    ]
    assert steps == [(1, 0.7, True, False), (1, 1.1, False, True)]
    switch = m["steps"][1]
    assert switch["flips_before"] == pytest.approx(1.0) and switch["flips_after"] == 0.0
    assert m["steps"][0]["jump"] == pytest.approx(2e-5, rel=0.05)
    assert m["steps"][1]["jump"] == pytest.approx(-1e-4, rel=0.05)
    assert [x["t"] for x in m["tangents"]] == list(TANGENTS)
    assert m["mean_abs_e_one_sided"] < 5e-5 < 1e-4 < m["mean_abs_e_elsewhere"]


def test_fig9_caption_explains_the_steps_with_numbers() -> None:
    dis0 = _dis0()
    traces = {"dis0": dis0, "dis1": _trace(1e-3, 1), "dis2": _trace(5e-3, 2)}
    text = F.fig9_caption(traces, TANGENTS)
    assert "after the start transient (t >= 0.5 s)" in text
    assert "steps twice" in text
    assert "1 of the steps falls within 30 ms of a tangent point" in text
    assert "across t = 0.7, 1.4 s" in text
    assert "1 of the 2 steps (1 of the 1 away from a tangent point) change" in text
    # no tangent point inside a short run, no step on a smooth one
    short = {"dis0": {k: v[:600] for k, v in dis0.items()}}
    assert "No tangent point falls within the run" in F.fig9_caption(short, TANGENTS)
    smooth = {"dis0": {**dis0, "e": np.zeros_like(dis0["e"])}}
    assert "does not step" in F.fig9_caption(smooth, TANGENTS)


def test_fig9_marks_tangent_points_and_the_one_sided_spans() -> None:
    traces = {"dis0": _dis0(), "dis1": _trace(1e-3, 1, hold=0.2), "dis2": _trace(5e-3, 2)}
    fig = F.case_figure(traces, "Fig. 9", tangent_times=(*TANGENTS, 99.0))
    axes = np.array(fig.axes).reshape(3, 3)
    for ax in axes.ravel():
        vertical = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
        assert sorted(ln.get_xdata()[0] for ln in vertical) == list(TANGENTS)  # 99 s not drawn
        assert ax.get_xlim()[1] < 3.0
    assert len(axes[0, 0].patches) == 1  # s positive from 1.1 s on e1: one shaded span
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("tangent" in x for x in labels) and any("sgn(s)" in x for x in labels)
    assert all(
        np.asarray(ln.get_xdata(), float).min() >= 0
        for ln in axes[0, 1].get_lines()
        if isinstance(ln, Line2D) and np.size(ln.get_xdata()) > 2
    )
    assert outside_canvas(fig) == []


def test_figure_captions_cover_figs_8_and_9_of_both_plants(traces: dict) -> None:
    captions = F.figure_captions(traces, TANGENTS)
    assert sorted(captions) == sorted(f"fig{n} {p}" for p in PLANTS for n in (8, 9))
    assert all(captions.values())
