"""The metrics of a closed-loop run (metrics.json), each declared once: :data:`METRICS`.

Every reader derives from the declaration (the study's columns, the report's tables,
docs/metrics.md); :mod:`trimule_mj.sim.run_metrics` computes the values from a run's traces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

__all__ = ["METRICS", "Metric", "heading"]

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


Kind = Literal["label", "measure", "time", "table"]
Window = Literal["whole", "steady"]
Over = Literal["", "motor", "wrist", "screw", "drive"]
Reduce = Literal["value", "max", "mean"]

OVER_SUFFIXES: dict[str, tuple[str, ...]] = {
    "": (),
    "motor": ("1", "2", "3"),
    "wrist": ("C", "A"),
    "screw": ("1", "2", "3"),
    "drive": ("1", "2", "3", "C", "A"),
}
"""The entries of a metric's list, by what it runs over: the three active motors, the wrist's
C and A hinges, the three screws, the five drives (the three screw motors, then C and A; ""
: one number). A study's columns suffix them (``.1``)."""

MOTOR_WINDOW = (
    "over the motion (t >= 0; a settled start's hold left out, as every metric leaves it out: "
    "it holds the first pose at its gravity torque, a lighter duty that would only lower the "
    "RMS); the motors' thermal time constants (minutes) are far longer than a run, so the "
    "run's RMS stands for the path repeated back to back"
)
"""The window of the motor checks (docs/metrics.md)."""
NO_MOTOR_TABLE = "a servo drive's run (the ideal drive has no motor table: not applicable)"
"""When the checks against a motor table are present."""


@dataclass(frozen=True)
class Metric:
    """One key of metrics.json, declared once: everything that reads or shows it derives from
    this (the study table's columns, the seed statistics, the report's tables, docs/metrics.md).

    Attributes:
        key: its key in metrics.json (units in the suffix).
        heading: its name in a table, without the unit.
        unit: its SI (or µm, µrad) unit; "" for a label or a table, "1" for a ratio.
        definition: what it is, in one line (docs/metrics.md's table).
        kind: "measure" (of the motion), "time" (wall time: differs between two runs of one
            point), "label" (repeats the run's spec) or "table" (a structured entry).
        window: "whole" (every tick of the motion) or "steady" (motion time t >=
            :data:`STEADY_AFTER`).
        over: what its list runs over (:data:`OVER_SUFFIXES`); "" for one number.
        reduce: how its list becomes the one number a table quotes: "value" (it is one
            number), "max" (the worst entry) or "mean"; None: no table quotes it as one.
        seeds: whether the report sets it out over seeds (the mean and the 95 % t interval
            of its reduced value, :func:`trimule_mj.experiments.seeds.seed_statistics`).
        when: when a run holds it, if not always.
    """

    key: str
    heading: str
    unit: str
    definition: str
    kind: Kind = "measure"
    window: Window = "whole"
    over: Over = ""
    reduce: Reduce | None = None
    seeds: bool = False
    when: str = ""

    @property
    def label(self) -> str:
        """The table heading with its unit: ``"tip RMSE (µm)"``."""
        return f"{self.heading} ({self.unit})" if self.unit else self.heading

    @property
    def columns(self) -> tuple[str, ...]:
        """Its columns in a study's flat table: the key, or one per entry of its list."""
        suffixes = OVER_SUFFIXES[self.over]
        return tuple(f"{self.key}.{x}" for x in suffixes) if suffixes else (self.key,)

    def scalar(self, value: Any) -> float:
        """The one number a table quotes of ``value`` (this metric's entry in metrics.json)."""
        if self.reduce == "max":
            return float(max(value))
        if self.reduce == "mean":
            return float(np.mean(value))
        if self.reduce == "value":
            return float(value)
        raise ValueError(f"{self.key} is not quoted as one number")

    def row_value(self, row: Mapping[str, Any]) -> float | None:
        """The one number a table quotes of this metric in a study's flat ``row`` (its
        :attr:`columns` reduced as :meth:`scalar` does); None if a column is absent or NaN."""
        parts = [row.get(c) for c in self.columns]
        if any(p is None or math.isnan(float(p)) for p in parts):
            return None
        values = [float(p) for p in parts]  # type: ignore[arg-type]
        return self.scalar(values if self.over else values[0])


def _steady(m: Metric) -> Metric:
    """The ``_steady`` twin of a whole-run metric: the same definition over t >= 0.5 s."""
    return replace(
        m,
        key=f"{m.key}_steady",
        heading=f"{m.heading} steady",
        definition=f"`{m.key}` over the ticks with motion time t >= {STEADY_AFTER:g} s only",
        window="steady",
        when=f"a run longer than {STEADY_AFTER:g} s (else its reason is in `undefined`)"
        + (f"; {m.when}" if m.when else ""),
    )


_RMSE_ALL = Metric(
    "rmse_rad_all",
    "motor RMSE",
    "rad",
    "sqrt(mean over the ticks and the three motors of e^2), e = theta - theta_r (eq. 43)",
    reduce="value",
    seeds=True,
)
_MAX_ABS = Metric(
    "max_abs_err_rad",
    "max abs e",
    "rad",
    "max over the ticks of abs(e_i) per motor; tables quote the worst motor's",
    over="motor",
    reduce="max",
    seeds=True,
)
_TIP_METRICS = (
    Metric(
        "tip_rmse_um",
        "tip RMSE",
        "µm",
        "RMS of the tool-tip position error abs(p_k - p_r(t_k)), the reference at the same instant",
        reduce="value",
        seeds=True,
    ),
    Metric(
        "tip_max_um",
        "tip max",
        "µm",
        "largest tool-tip position error abs(p_k - p_r(t_k))",
        reduce="value",
        seeds=True,
    ),
    Metric(
        "contour_rmse_um",
        "contour RMSE",
        "µm",
        "RMS of the contour error: the distance from p_k to the reference curve (the whole path)",
        reduce="value",
        seeds=True,
    ),
    Metric(
        "contour_max_um",
        "contour max",
        "µm",
        "largest contour error (distance from p_k to the reference curve)",
        reduce="value",
        seeds=True,
    ),
    Metric(
        "axis_rmse_urad",
        "axis RMSE",
        "µrad",
        "RMS angle between the plant's tool axis a_k and the reference axis t_r(t_k)",
        reduce="value",
        seeds=True,
    ),
)
METRICS: tuple[Metric, ...] = (
    Metric("controller", "law", "", "the law's registry name", kind="label"),
    Metric(
        "disturbance",
        "disturbance",
        "",
        "the disturbance case (dis0, dis1, dis2, cut)",
        kind="label",
    ),
    Metric("seed", "seed", "", "the noise seed", kind="label"),
    Metric("variant", "variant", "", "the kinematics variant (exact or printed)", kind="label"),
    Metric("plant", "plant", "", "the plant (nominal or cad)", kind="label"),
    Metric(
        "settle_s",
        "settled start",
        "s",
        "the settled start's hold before the motion (0: from rest; docs/design.md)",
        kind="label",
    ),
    Metric("drive", "drive", "", "the drive's name (ideal, or a servo drive file's)", kind="label"),
    Metric(
        "rmse_rad",
        "RMSE per motor",
        "rad",
        "sqrt(mean over the ticks of e_i^2) per motor",
        over="motor",
    ),
    _RMSE_ALL,
    _MAX_ABS,
    *_TIP_METRICS,
    _steady(_RMSE_ALL),
    _steady(_MAX_ABS),
    *(_steady(m) for m in _TIP_METRICS),
    Metric(
        "chattering",
        "chattering",
        "N m/s",
        f"total variation of each motor torque per second over t >= {CHATTER_SKIP:g} s; tables "
        "quote the motors' mean",
        over="motor",
        window="steady",
        reduce="mean",
        seeds=True,
        when=f"at least two ticks at t >= {CHATTER_SKIP:g} s (else its reason is in `undefined`)",
    ),
    Metric(
        "tip_vibration_um",
        "tip vibration",
        "µm",
        "RMS length of the tip error after its centred 21-tick moving average is taken away, "
        "t >= 0.5 s",
        reduce="value",
        seeds=True,
        window="steady",
        when=f"a run longer than {STEADY_AFTER:g} s",
    ),
    Metric(
        "screw_ripple_N",
        "screw ripple",
        "N",
        "the same high-pass RMS of each screw's force, t >= 0.5 s; tables quote the screws' mean",
        over="screw",
        window="steady",
        reduce="mean",
        seeds=True,
        when=f"a servo drive's run longer than {STEADY_AFTER:g} s",
    ),
    Metric("wrist_rmse_rad", "wrist RMSE C, A", "rad", "RMSE of theta_C and theta_A", over="wrist"),
    Metric(
        "torque_rms_Nm",
        "RMS torque",
        "N m",
        "RMS of each drive's torque command (after the limit; the wrist's at its output), "
        + MOTOR_WINDOW,
        over="drive",
    ),
    Metric(
        "torque_peak_Nm",
        "peak torque",
        "N m",
        "largest abs of each drive's torque command over the motion (within the limit: the "
        "drive clips at it)",
        over="drive",
    ),
    Metric(
        "speed_max_rad_s",
        "top speed",
        "rad/s",
        "largest abs of each drive's true speed over the motion (a rotor's, or on the ideal "
        "drive the joint's motor angle; the wrist's at its output), per-tick difference",
        over="drive",
    ),
    Metric(
        "torque_rms_ratio",
        "RMS / rated torque",
        "1",
        "torque_rms_Nm over the motor's rated torque per drive (1: at rated; above 1 the motor "
        "overheats); tables quote the worst drive's",
        over="drive",
        reduce="max",
        seeds=True,
        when=NO_MOTOR_TABLE,
    ),
    Metric(
        "torque_peak_ratio",
        "peak / peak torque",
        "1",
        "torque_peak_Nm over the motor's peak torque per drive (the drive's limit: at most 1); "
        "tables quote the worst drive's",
        over="drive",
        reduce="max",
        when=NO_MOTOR_TABLE,
    ),
    Metric(
        "over_rated",
        "over rated",
        "",
        "the drives whose RMS torque exceeds the motor's rated torque (1 2 3 C A), '' if none",
        when=NO_MOTOR_TABLE,
    ),
    Metric(
        "over_speed",
        "over speed",
        "",
        "the drives whose top speed exceeds the motor's highest speed (1 2 3 C A), '' if none",
        when=NO_MOTOR_TABLE,
    ),
    Metric(
        "accepted",
        "accepted",
        "",
        "whether the run meets the acceptance limits that judge its disturbance case "
        "(trimule_mj.sim.acceptance; docs/tuning.md): under dis0 screw ripple, tip vibration "
        "and torque, under any other case torque only",
        when=f"{NO_MOTOR_TABLE} longer than {STEADY_AFTER:g} s (else its reason is in `undefined`)",
    ),
    Metric(
        "acceptance_failures",
        "acceptance failures",
        "",
        "each acceptance limit the run breaks, '; '-separated (`screw_ripple_N 2.79e+04 N > "
        "39.6 N`), '' if none",
        when="`accepted` is present",
    ),
    Metric(
        "loop_closure_max_m",
        "loop closure max",
        "m",
        "largest distance between the paired A_i sites of the three connects",
    ),
    Metric("sim_time_s", "simulated time", "s", "the motion's simulated time (ticks x 1 ms)"),
    Metric(
        "wall_time_s",
        "wall time",
        "s",
        "the whole run's wall time: reference sampling, set-up, stepping, metrics",
        kind="time",
    ),
    Metric("realtime_factor", "real-time factor", "1", "sim_time_s / wall_time_s", kind="time"),
    Metric(
        "stepping_wall_s",
        "stepping wall time",
        "s",
        "the part of wall_time_s spent stepping the physics with the law in the loop",
        kind="time",
    ),
    Metric(
        "setup_wall_s",
        "set-up wall time",
        "s",
        "the part of wall_time_s before the first step (reference sampling, set-up)",
        kind="time",
    ),
    Metric(
        "startup_s",
        "start-up time",
        "s",
        "before the run, outside wall_time_s: loading the compiled kernels from numba's cache",
        kind="time",
    ),
    Metric(
        "recording_wall_s",
        "recording wall time",
        "s",
        "the cost of writing run.rrd",
        kind="time",
        when="a run that writes a recording",
    ),
    Metric(
        "mujoco_warnings",
        "MuJoCo warnings",
        "",
        "MuJoCo's warning counters over the run, by name",
        kind="table",
    ),
    Metric(
        "planned_deviation_um",
        "planned deviation",
        "µm",
        "the planned path's largest distance from the programmed one, what G64's blending "
        "takes (the contour error holds it and the tracking on top; the tip error is against "
        "the planned path alone)",
        reduce="value",
        when="a part program's run",
    ),
    Metric(
        "blocks",
        "blocks",
        "",
        "a part program's per-block table (below)",
        kind="table",
        when="a part program's run",
    ),
    Metric(
        "undefined",
        "undefined",
        "",
        "each metric the run cannot define, by name, with the reason",
        kind="table",
        when="a metric is undefined",
    ),
)
"""Every key a closed-loop run's metrics.json can hold, in table order (docs/metrics.md is
generated from it: :func:`metrics_markdown`)."""

METRIC = {m.key: m for m in METRICS}
""":data:`METRICS` by key."""


def heading(key: str) -> str:
    """The table heading of a declared metric, with its unit (``"motor RMSE (rad)"``)."""
    return METRIC[key].label


def over_seeds() -> tuple[Metric, ...]:
    """The metrics the report sets out over seeds, in table order."""
    return tuple(m for m in METRICS if m.seeds)


def check_declared(metrics: dict[str, Any]) -> None:
    """Raise if ``metrics`` holds a key :data:`METRICS` does not declare (a programming
    error: a new metric is declared there first)."""
    undeclared = sorted(set(metrics) - set(METRIC))
    if undeclared:
        raise AssertionError(f"metrics.json keys not declared in sim.metrics.METRICS: {undeclared}")


METRICS_TABLE_BEGIN = "<!-- metrics table: generated from trimule_mj.sim.metrics.METRICS -->\n"
METRICS_TABLE_END = "<!-- end of metrics table -->\n"
"""The markers around docs/metrics.md's generated table."""


def with_metrics_table(text: str) -> str:
    """``text`` (docs/metrics.md) with the table between its markers made anew from
    :data:`METRICS` (:func:`metrics_markdown`)."""
    head, rest = text.split(METRICS_TABLE_BEGIN, 1)
    _, tail = rest.split(METRICS_TABLE_END, 1)
    return head + METRICS_TABLE_BEGIN + metrics_markdown() + METRICS_TABLE_END + tail


def metrics_markdown() -> str:
    """docs/metrics.md's table of metrics.json's keys, from :data:`METRICS`."""
    lines = [
        "| key | heading | unit | definition | window | seeds | present |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in METRICS:
        n = len(OVER_SUFFIXES[m.over])
        key = f"`{m.key}`" + (f" [{n}: {m.over}]" if n else "")
        seeds = "" if not m.seeds else f"mean, 95 % CI of the {m.reduce if n else 'value'}"
        window = m.window if m.kind == "measure" else ""
        lines.append(
            f"| {key} | {m.heading} | {m.unit} | {m.definition} | {window} | {seeds} | "
            f"{m.when or 'always'} |"
        )
    return "\n".join(lines) + "\n"
