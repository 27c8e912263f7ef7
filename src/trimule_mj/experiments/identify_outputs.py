"""What ``trimule identify`` writes: ``identified.toml`` and ``report.md``.

The identification itself (the closed-loop excitation run, the offline processing, the
weighted least squares and the truth) is :mod:`trimule_mj.experiments.identify`; this module
turns its :class:`~trimule_mj.experiments.identify.Identification` into the two files.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from trimule_mj.experiments.identify import (
    VARIANT,
    Identification,
)
from trimule_mj.model.identified import IDENTIFIED_FILE as IDENTIFIED_FILE
from trimule_mj.model.identified import parameters_digest as parameters_digest

REPORT_FILE = "report.md"
"""The identification's report in ``--out``."""

FRICTION_FIGURE = "friction.png"
"""The identified friction against the drive's LuGre steady state, in ``--out``."""


def _toml_value(x: float) -> str:
    if np.isnan(x):
        return "nan"
    if np.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def identified_toml(r: Identification) -> str:
    """``identified.toml``: each base parameter's name, value, standard deviation and unit,
    and the robot and plant layout it belongs to."""
    import json

    lines = [
        "# trimule identify: the base parameters by weighted least squares (IDIM-LS),",
        "# docs/identification.md. Values in each parameter's unit.",
        'robot = "TriMule"',
        'parameters = "trimule_mj.parameters.TRIMULE"',
        f'parameters_sha256 = "{parameters_digest()}"',
        f"plant = {json.dumps(r.plant)}",
        f"drive = {json.dumps(r.drive)}",
        f'variant = "{VARIANT}"',
        f"seed = {r.seed}",
        f"disturbance = {json.dumps(r.disturbance)}",
        f"excitation_s = {_toml_value(r.duration)}",
        f"base_columns = {json.dumps(list(r.names))}",
        "",
        "[processing]",
        f"cutoff_hz = {_toml_value(r.processing.cutoff_hz or float('nan'))}",
        f"butterworth_order = {r.processing.order}",
        f"decimation = {r.processing.decimation}",
        f"edge_s = {_toml_value(r.processing.edge_s)}",
        f"min_rate_fraction = {_toml_value(r.processing.min_rate_fraction)}",
        f"sigma_motor_N_m = [{', '.join(_toml_value(x) for x in r.estimate.sigma_motor)}]",
        f"condition = {_toml_value(r.estimate.condition)}",
    ]
    for k, name in enumerate(r.names):
        lines += [
            "",
            "[[parameter]]",
            f"name = {json.dumps(name)}",
            f"combination = {json.dumps(r.combinations[k])}",
            f"value = {_toml_value(r.beta[k])}",
            f"std = {_toml_value(r.std[k])}",
            f"unit = {json.dumps(r.units[k])}",
        ]
    return "\n".join(lines) + "\n"


def report_markdown(r: Identification) -> str:
    """``report.md``: every base parameter's true value, identified value, relative error
    and relative standard deviation."""
    truth = "true" if r.truth_exact else "axisymmetric model"
    lines = [
        "# Identification",
        "",
        f"Plant {r.plant}, drive {r.drive}, seed {r.seed}, disturbance {r.disturbance}; the "
        f"bundled excitation, {r.duration:g} s, PID in closed loop; commanded torques and "
        "encoder angles only (docs/identification.md).",
        "",
        f"Processing: zero-phase Butterworth (filtfilt), order {r.processing.order}, cut-off "
        f"{r.processing.cutoff_hz} Hz, on angles and torques; five-point central differences; "
        f"decimation by {r.processing.decimation}; {r.processing.edge_s} s dropped at each "
        f"end; rows under {100 * r.processing.min_rate_fraction:g} % of the speed limit "
        f"dropped. Rows per motor {list(map(int, r.estimate.rows))}; weights (OLS residual "
        f"sigma per motor) {', '.join(f'{x:.3g}' for x in r.estimate.sigma_motor)} N m; "
        f"condition number of the weighted, column-scaled regressor "
        f"{r.estimate.condition:.4g}.",
        "",
    ]
    if not r.truth_exact:
        lines += [
            "The cad plant's products of inertia and off-axis centres of mass are outside "
            "the regressor: the reference column is the axisymmetric model's value, not the "
            "plant's truth.",
            "",
        ]
    lines += [
        f"| base parameter | unit | {truth} | identified | std | relative error | relative std |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, name in enumerate(r.names):
        e = r.relative_error[k]
        err = "(truth 0)" if np.isnan(e) else f"{100 * e:+.4g} %"
        lines.append(
            f"| {name} | {r.units[k]} | {r.truth[k]:.6g} | {r.beta[k]:.6g} | "
            f"{r.std[k]:.3g} | {err} | {r.relative_std[k]:.3g} % |"
        )
    lines += friction_lines(r) + validation_lines(r)
    lines += ["", "The base parameters as combinations of the standard ones:", "", "```text"]
    lines += list(r.combinations)
    lines += ["```", ""]
    return "\n".join(lines)


def friction_lines(r: Identification) -> list[str]:
    """The report's friction table: per screw motor the drive's LuGre coefficients, their
    steady state's fit over the rates kept, the identified value and its error against the
    fit; empty without friction."""
    if r.friction_fit is None or r.screw_friction is None or r.rates is None:
        return []
    lines = [
        "",
        "## Friction",
        "",
        "The drive's friction is LuGre; its steady state g(w) sign(w) + viscous w, g(w) = "
        "coulomb + (static - coulomb) exp(-(w / stribeck)^2), fitted by FC sign(w) + FV w "
        "in least squares over the rates the identification kept, is the truth the identified "
        f"FC and FV are held to (figure: `{FRICTION_FIGURE}`).",
        "",
        "| motor | rates kept (rad/s) | coefficient | LuGre | fit of its steady state | "
        "identified | error against the fit |",
        "|---|---|---|---|---|---|---|",
    ]
    lugre = (r.screw_friction.coulomb, r.screw_friction.viscous)
    for i in range(3):
        lo, hi = r.rates[i]
        for j, (coef, unit) in enumerate((("FC", "N m"), ("FV", "N m s/rad"))):
            k = r.names.index(f"{coef}{i + 1}")
            fit = r.friction_fit[i, j]
            lines.append(
                f"| {i + 1} | {lo:.3g} to {hi:.4g} | {coef} ({unit}) | {lugre[j]:.6g} | "
                f"{fit:.6g} | {r.beta[k]:.6g} | {100 * (r.beta[k] - fit) / abs(fit):+.3g} % |"
            )
    return lines


def validation_lines(r: Identification) -> list[str]:
    """The report's S-path validation: the identified model against the commanded torques of
    a closed-loop S-path run, beside the nominal model's; empty without one."""
    v = r.validation
    if v is None:
        return []

    def cells(x: Any) -> str:
        return ", ".join(f"{float(a):.3g}" for a in x)

    return [
        "",
        "## Validation on the S path",
        "",
        f"The S path ({v.duration:g} s), which identification never saw, in closed loop like "
        "the excitation (PID, the same plant, drive, seed and disturbance), processed the same "
        "way: rms of the commanded torque minus the model's prediction over each motor's peak "
        "commanded torque. Every row; and the rows where the motor turns faster than the "
        "slow-row cut (near rest the drive's pre-sliding friction is not FC sign(rate)).",
        "",
        "| model | every row | moving rows |",
        "|---|---|---|",
        f"| identified | {cells(v.identified)} | {cells(v.identified_moving)} |",
        f"| nominal, no friction | {cells(v.nominal)} | {cells(v.nominal_moving)} |",
    ]


def friction_figure(r: Identification, path: Any) -> None:
    """Per screw motor the identified friction FC sign(w) + FV w against the LuGre steady
    state and its fit, over the rates kept (N m against rad/s)."""
    from trimule_mj.plotting import legend_below, new_figure, save_figure

    assert r.friction_fit is not None and r.screw_friction is not None and r.rates is not None
    fig = new_figure((10.0, 3.6))
    axes = fig.subplots(1, 3, sharey=True)
    handles: list[Any] = []
    for i, ax in enumerate(axes):
        hi = float(r.rates[i, 1])
        w = np.linspace(-hi, hi, 801)
        fc, fv = (r.beta[r.names.index(f"{c}{i + 1}")] for c in ("FC", "FV"))
        steady = -np.asarray(r.screw_friction.steady(w), dtype=float)
        fit = r.friction_fit[i, 0] * np.sign(w) + r.friction_fit[i, 1] * w
        handles = [
            ax.plot(w, steady, color="0.3", lw=2.5, label="LuGre steady state")[0],
            ax.plot(w, fit, "--", color="tab:blue", label="its fit, FC sign(w) + FV w")[0],
            ax.plot(w, fc * np.sign(w) + fv * w, ":", color="tab:red", lw=2, label="identified")[0],
        ]
        lo = float(r.rates[i, 0])
        ax.axvspan(-lo, lo, color="0.9", zorder=0)
        ax.set_title(f"motor {i + 1}")
        ax.set_xlabel("rate (rad/s)")
    axes[0].set_ylabel("friction torque (N m)")
    legend_below(fig, handles, [h.get_label() for h in handles])
    fig.suptitle(f"Screw friction, {r.plant} plant, {r.drive} drive (grey: rows not kept)")
    save_figure(fig, path)


def write_identification(r: Identification, folder: Any) -> None:
    """Write ``identified.toml``, ``report.md`` and, with friction, ``friction.png`` into
    ``folder`` (a Path)."""
    (folder / IDENTIFIED_FILE).write_text(identified_toml(r))
    (folder / REPORT_FILE).write_text(report_markdown(r))
    if r.friction_fit is not None:
        friction_figure(r, folder / FRICTION_FIGURE)
