"""The checks of an identification against the plant: the friction's truth, a fit of the
drive's LuGre steady state over the rates kept (:func:`lugre_fit`), and the S-path validation
of the identified model (:func:`validate`, :class:`Validation`); docs/identification.md.
Units: rad/s, N m, N m s/rad, s."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from trimule_mj.model.regressor import N_MOTORS, BaseParameters, regressor
from trimule_mj.parameters import TRIMULE


def lugre_fit(drive: Any, samples: Any) -> np.ndarray | None:
    """(3, 2) per screw motor the Coulomb FC (N m) and viscous FV (N m s/rad) coefficients
    that fit the drive's LuGre steady friction g(w) sign(w) + viscous w best in least squares
    over the rates the identification kept (the excitation's, above the slow rows' cut), the
    friction the model's FC sign(w) + FV w can be; None without friction. The Stribeck rise
    g(w) - coulomb lifts the fit's FC above the LuGre Coulomb coefficient, by how much the
    excitation's rates dwell near the Stribeck rate."""
    if drive is None or not drive.friction:
        return None
    out = np.zeros((N_MOTORS, 2))
    for i in range(N_MOTORS):
        w = samples.theta_dot[samples.keep[:, i], i]
        steady = -np.asarray(drive.screw_friction.steady(w), dtype=float)
        A = np.column_stack([np.sign(w), w])
        out[i] = np.linalg.lstsq(A, steady, rcond=None)[0]
    return out


@dataclass(frozen=True)
class Validation:
    """The identified model against the plant along the S path, which identification never
    saw: a closed-loop run like the excitation's (PID, the same plant, drive, seed and
    disturbance), processed the same way, every row kept.

    Attributes:
        identified: (3,) rms of (commanded - Y_b beta_identified) over each motor's peak
            commanded torque, every row.
        nominal: (3,) the same for the nominal model without friction (beta of the
            axisymmetric model's parameters): the uncommissioned machine's.
        identified_moving, nominal_moving: (3,) the same over the rows where the motor
            turns faster than the identification's slow-row cut (where sign(rate) is known;
            near rest the LuGre bristles' pre-sliding is not the model's FC sign(rate)).
        duration: the run's length (s).
    """

    identified: np.ndarray
    nominal: np.ndarray
    identified_moving: np.ndarray
    nominal_moving: np.ndarray
    duration: float


def validate(
    beta: np.ndarray,
    base: BaseParameters,
    plant: str,
    drive: Any,
    seed: int,
    disturbance: str,
    processing: Any = None,
) -> Validation:
    """The S-path validation of identified base parameters ``beta`` (:class:`Validation`)."""
    from trimule_mj.api import simulate
    from trimule_mj.experiments.identify import PROCESSING, process, true_base_parameters
    from trimule_mj.model.identified import IDENTIFIED_VARIANT as VARIANT
    from trimule_mj.model.identified import WRIST_MOTION

    processing = PROCESSING if processing is None else processing

    traces = simulate("pid", drive=drive, plant=plant, seed=seed, disturbance=disturbance).traces
    samples = process(traces["t"], traces["theta"], traces["tau"], processing)
    Yb = base.base_regressor(
        regressor(
            samples.theta, samples.theta_dot, samples.theta_ddot, VARIANT, TRIMULE, WRIST_MOTION
        )
    )
    peak = np.max(np.abs(samples.tau), axis=0)

    def rel(b: np.ndarray, rows: np.ndarray) -> np.ndarray:
        r2 = (samples.tau - Yb @ b) ** 2
        return np.array([np.sqrt(np.mean(r2[rows[:, i], i])) for i in range(N_MOTORS)]) / peak

    nominal = true_base_parameters(base, TRIMULE)
    every = np.ones_like(samples.keep)
    return Validation(
        rel(beta, every),
        rel(nominal, every),
        rel(beta, samples.keep),
        rel(nominal, samples.keep),
        float(traces["t"][-1] - traces["t"][0]),
    )
