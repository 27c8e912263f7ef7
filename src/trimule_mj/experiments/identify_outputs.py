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
    lines += ["", "The base parameters as combinations of the standard ones:", "", "```text"]
    lines += list(r.combinations)
    lines += ["```", ""]
    return "\n".join(lines)


def write_identification(r: Identification, folder: Any) -> None:
    """Write ``identified.toml`` and ``report.md`` into ``folder`` (a Path)."""
    (folder / IDENTIFIED_FILE).write_text(identified_toml(r))
    (folder / REPORT_FILE).write_text(report_markdown(r))
