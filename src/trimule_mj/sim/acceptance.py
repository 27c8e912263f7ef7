"""The acceptance limits of a servo bench (docs/tuning.md, "Acceptance limits") and a run's
verdict against them.

A machine-tool engineer accepts an axis's tuning when it does not vibrate on its own, and
when its motors can carry the duty: :data:`LIMIT_SPECS` declares each limit once (the metric
it bounds, the bound, its unit, the disturbance cases it judges and the reason);
:func:`acceptance_limits` gives them with their bounds computed; :func:`acceptance` is a run's
verdict, which every servo run writes into metrics.json (``accepted``,
``acceptance_failures``), the gain search (scripts/tune_servo.py) filters on and the report's
servo table shows.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "LIMIT_SPECS",
    "Limit",
    "acceptance",
    "acceptance_limits",
    "limits_markdown",
    "s_path_peak_screw_force",
    "unjudged",
]

RIPPLE_SHARE = 0.05
"""Screw-force ripple allowed under dis0, as a share of the S path's peak screw force (1)."""
TIP_VIBRATION_UM = 5.0
"""Tool-tip vibration allowed under dis0 (µm)."""
PEAK_FORCE_DT = 0.02
"""Sampling step (s) of the S path for its peak screw force (801 samples; the peak moves by
0.02 N from a 0.01 s step)."""
QUIET_CASES = ("dis0",)
"""The cases the vibration limits judge: no noise, no unmodelled load, so whatever vibrates is
the loop's own doing."""


@dataclass(frozen=True)
class Limit:
    """One acceptance limit: the worst entry of metric ``key`` at most ``bound``.

    Attributes:
        key: the metric of :data:`trimule_mj.sim.metrics.METRICS` it bounds (a list's worst
            entry: the worst screw, the worst drive).
        bound: the largest value accepted, in ``unit``.
        unit: the metric's unit.
        cases: the disturbance cases it judges; () judges every case.
        rule: how the bound is set, in words.
        reason: why a machine-tool engineer sets it.
    """

    key: str
    bound: float
    unit: str
    cases: tuple[str, ...]
    rule: str
    reason: str

    def applies(self, disturbance: str) -> bool:
        """Whether the limit judges a run under ``disturbance``."""
        return not self.cases or disturbance in self.cases

    def value(self, metrics: Mapping[str, Any]) -> float:
        """The run's worst entry of :attr:`key` (its unit)."""
        return float(np.max(metrics[self.key]))


LIMIT_SPECS: tuple[tuple[str, str, tuple[str, ...], str, str], ...] = (
    (
        "screw_ripple_N",
        "N",
        QUIET_CASES,
        f"{RIPPLE_SHARE:.0%} of the S path's peak screw force (the analytic model's driving "
        "torque along the path, the rotor's own inertia torque taken away, through the screw "
        "ratio 2 pi / p), worst screw",
        "a force that alternates at the axial modes' frequency is fatigue on the screw, the nut "
        "and the support bearings and noise on the machine; with no disturbance the loop itself "
        "is its only source, and a tuning that leaves more than a few percent of the working "
        "load ringing is a limit cycle, not tracking",
    ),
    (
        "tip_vibration_um",
        "µm",
        QUIET_CASES,
        f"{TIP_VIBRATION_UM:g} µm",
        "what the tool tip shakes above a few tens of Hz is printed on the part as chatter "
        "marks: 5 µm is a finishing tolerance's share (IT6 on a 50-80 mm feature is 19 µm) and "
        "the order of the roughness a finishing pass leaves",
    ),
    (
        "torque_rms_ratio",
        "1",
        (),
        "1: the RMS torque of every drive at most its motor's rated (continuous) torque",
        "the RMS torque is what heats the winding (the thermal time constant is minutes, far "
        "longer than the path); above rated the motor runs over its temperature class and the "
        "drive's overload protection trips on a production cycle",
    ),
    (
        "torque_peak_ratio",
        "1",
        (),
        "1: the peak torque of every drive at most its motor's peak torque",
        "the drive clips at the motor's peak (demagnetisation and the amplifier's current "
        "limit): it holds by the limit, checked so that a drive file or a law that bypassed it "
        "would show",
    ),
)
"""Each limit once: (metric key, unit, cases judged, how the bound is set, reason). The bounds
are computed by :func:`acceptance_limits`."""


@functools.cache
def s_path_peak_screw_force() -> float:
    """The largest axial force (N) any of the three screws carries along the S path: the
    analytic model's driving torque (eq. 40, exact variant; the torque check's analytic side,
    :func:`trimule_mj.sim.torque_check.parameter_torques`) less the rotor's own inertia torque
    I_m theta_ddot, times the screw ratio 2 pi / p. About 0.8 kN; the plant's closed-chain
    inverse dynamics with the wrist moving gives the same peak to 0.01 N (tested). From the
    parameters alone, so that judging a run loads no MuJoCo model; cached per process."""
    from trimule_mj.parameters import TRIMULE
    from trimule_mj.path.motion import s_path
    from trimule_mj.sim.torque_check import parameter_torques

    path = s_path(TRIMULE)
    n = int(round(path.duration / PEAK_FORCE_DT)) + 1
    t = path.start_time + PEAK_FORCE_DT * np.arange(n)
    theta, theta_dot, theta_ddot = path.sample(t)
    tau = parameter_torques(TRIMULE, theta, theta_dot, theta_ddot)
    load = tau - TRIMULE.rotor_inertia * theta_ddot[:, :3]
    return float(np.max(np.abs(load)) * TRIMULE.screw_ratio)


@functools.cache
def acceptance_limits() -> tuple[Limit, ...]:
    """:data:`LIMIT_SPECS` with their bounds: the ripple's from
    :func:`s_path_peak_screw_force`."""
    bounds = {
        "screw_ripple_N": RIPPLE_SHARE * s_path_peak_screw_force(),
        "tip_vibration_um": TIP_VIBRATION_UM,
        "torque_rms_ratio": 1.0,
        "torque_peak_ratio": 1.0,
    }
    return tuple(Limit(k, bounds[k], u, c, rule, why) for k, u, c, rule, why in LIMIT_SPECS)


def _applicable(metrics: Mapping[str, Any], limits: tuple[Limit, ...] | None) -> list[Limit]:
    limits = acceptance_limits() if limits is None else limits
    return [lim for lim in limits if lim.applies(str(metrics["disturbance"]))]


def unjudged(metrics: Mapping[str, Any], limits: tuple[Limit, ...] | None = None) -> list[str]:
    """The keys of the limits that judge this run (by its ``disturbance``) and that its metrics
    lack (a run shorter than the vibration metrics' window, or one on the ideal drive, which
    has no motor table); [] when the run can be judged."""
    return [lim.key for lim in _applicable(metrics, limits) if lim.key not in metrics]


def acceptance(
    metrics: Mapping[str, Any], limits: tuple[Limit, ...] | None = None
) -> tuple[bool, list[str]]:
    """A run's verdict against the acceptance limits that judge its disturbance case.

    Args:
        metrics: the run's metrics.json (at least ``disturbance`` and the limited keys).
        limits: the limits; None: :func:`acceptance_limits`.

    Returns:
        (ok, failures): ok if every applicable limit holds; one line per limit it breaks,
        ``"screw_ripple_N 2.79e+04 N > 39.8 N"`` (the run's worst entry against the bound).

    Raises:
        ValueError: the run lacks a metric an applicable limit bounds (:func:`unjudged`).
    """
    missing = unjudged(metrics, limits)
    if missing:
        raise ValueError(f"the run cannot be judged: it has no {', '.join(missing)}")
    failures = []
    for lim in _applicable(metrics, limits):
        v = lim.value(metrics)
        if not v <= lim.bound:  # a NaN fails
            unit = "" if lim.unit == "1" else f" {lim.unit}"
            failures.append(f"{lim.key} {v:.3g}{unit} > {lim.bound:.3g}{unit}")
    return not failures, failures


def limits_markdown() -> str:
    """docs/tuning.md's table of the acceptance limits, from :func:`acceptance_limits`."""
    lines = [
        "| metric | at most | unit | judged under | bound | why |",
        "|---|---|---|---|---|---|",
    ]
    for lim in acceptance_limits():
        cases = ", ".join(lim.cases) or "every case"
        lines.append(
            f"| `{lim.key}` | {lim.bound:.3g} | {lim.unit} | {cases} | {lim.rule} | {lim.reason} |"
        )
    return "\n".join(lines) + "\n"
