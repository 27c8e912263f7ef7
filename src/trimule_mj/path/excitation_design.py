"""Designing the excitation: the Fourier coefficients that minimise the condition number of the
base regressor sampled along the path, within every limit (Swevers et al. 1997).

The design variables are each joint's coefficients less the two that the start at rest fixes
(a_iL = -sum_{l<L} a_il, b_iL = -sum_{l<L} l b_il / L). Every candidate is then scaled joint by
joint onto its tightest limit, times :data:`LIMIT_MARGIN`: the excursion from the start pose
within the joint's range, the speed, the acceleration and the jerk within
:data:`~trimule_mj.parameters.RATE_LIMITS`, and then the motor angles together into the
module's workspace (:func:`~trimule_mj.model.limits.module_poses_ok`), each on the
:data:`SCALE_STEP` grid (band-limited to L f, the path moves by less than the margin between
grid points). So the optimiser (``scipy.optimize.minimize``, Powell's method) searches an
unconstrained space in which every point satisfies the limits; the 1 kHz check of
:func:`~trimule_mj.path.excitation.check_excitation` is the final word on the result.

The objective is the condition number of the base regressor Y_b
(:func:`~trimule_mj.model.regressor.nominal_base` of the exact variant) stacked over the path
at :data:`CONDITION_STEP`, its columns scaled to unit norm: the scaling of the parameters'
units is not the path's to choose (van der Sluis: the equilibrated condition number is
within sqrt(b) of the best diagonal scaling). Units: rad, rad/s, s, Hz, m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from trimule_mj.parameters import RATE_LIMITS, TRIMULE, RateLimits, TriMuleParameters
from trimule_mj.path.excitation import FourierSeries, home_joints, platform_positions

BASE_FREQUENCY = 0.2
"""f (Hz): a period of 5 s."""

HARMONICS = 5
"""L: the band reaches 5 f = 1 Hz, far under every law's bandwidth and the screws' 112 Hz."""

PERIODS = 2
"""Periods the bundled path runs (10 s): identification averages over them."""

CONDITION_STEP = 0.02
"""Sampling step (s) of the regressor whose condition number is optimised and reported."""

SCALE_STEP = 0.01
"""Grid step (s) on which a candidate's maxima and workspace are found for its scaling."""

LIMIT_MARGIN = 0.95
"""Each joint is scaled to this fraction of its tightest limit."""

WORKSPACE_BISECTIONS = 10
"""Bisection steps of the common factor on the motor angles' excursions (to 0.1 %)."""

WRIST_MARGIN = math.radians(5.0)
"""How far inside its range theta_A's box stays (rad)."""

MAX_EVALUATIONS = 1500
"""The optimiser's budget of objective evaluations (about 3 minutes on one core)."""

VARIANT = "exact"
"""The model variant whose base regressor the design conditions (the plant is the exact one)."""


def joint_ranges(params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Half-widths (5,) (rad) of each joint's own range about :func:`home_joints`: the motor
    angles to the nearer of limb_min, limb_max; theta_C its limit; theta_A the distance from
    pi/2 to the nearer end of its range, less WRIST_MARGIN. The module's workspace, which
    couples the motor angles, is :func:`series_from_shape`'s second step."""
    s = params.screw_ratio
    home = home_joints(params)
    limb = min(home[0] - s * params.limb_min, s * params.limb_max - home[0])
    a_half = min(params.theta_a_max - home[4], home[4] - params.theta_a_min) - WRIST_MARGIN
    return np.array([limb] * 3 + [params.theta_c_limit, a_half])


def _module_inside(theta: np.ndarray, params: TriMuleParameters) -> bool:
    from trimule_mj.errors import ConvergenceError
    from trimule_mj.model.limits import module_poses_ok

    try:
        return bool(module_poses_ok(platform_positions(theta, params), params).all())
    except ConvergenceError:
        return False


def series_from_shape(
    x: npt.ArrayLike,
    params: TriMuleParameters = TRIMULE,
    limits: RateLimits = RATE_LIMITS,
    base_frequency: float = BASE_FREQUENCY,
    harmonics: int = HARMONICS,
    periods: int = PERIODS,
) -> FourierSeries:
    """The series of design variables ``x`` (5 * 2 (L - 1),), scaled into every limit.

    First each joint is scaled onto its tightest own limit (its range, :func:`joint_ranges`,
    speed, acceleration, jerk) times LIMIT_MARGIN; then the three motor angles' excursions
    together by the largest factor c <= 1 (bisection, WORKSPACE_BISECTIONS steps) for which
    every SCALE_STEP sample passes :func:`~trimule_mj.model.limits.module_poses_ok`, times
    LIMIT_MARGIN. Scaling an excursion scales its rates alike, so the second step keeps the
    first's limits.

    Args:
        x: per joint, a_i1..a_i(L-1) then b_i1..b_i(L-1), joint after joint.
        params, limits: the robot and its rate limits.
        base_frequency, harmonics, periods: f (Hz), L and the periods run.
    """
    L = harmonics
    free = np.asarray(x, dtype=float).reshape(5, 2, L - 1)
    order = np.arange(1, L + 1)
    a = np.concatenate([free[:, 0], -free[:, 0].sum(axis=1, keepdims=True)], axis=1)
    b_free = free[:, 1]
    b = np.concatenate([b_free, -(b_free * order[:-1]).sum(axis=1, keepdims=True) / L], axis=1)
    start = home_joints(params)
    unit = FourierSeries.from_rest(base_frequency, a, b, start, 1)
    t = np.arange(0.0, unit.period, SCALE_STEP)
    theta, rate, accel, jerk = unit.evaluate(t)
    V, A, J = limits.joint_vectors(params)
    peaks = np.stack(
        [
            np.max(np.abs(theta - start), axis=0) / joint_ranges(params),
            np.max(np.abs(rate), axis=0) / V,
            np.max(np.abs(accel), axis=0) / A,
            np.max(np.abs(jerk), axis=0) / J,
        ]
    )
    scale = LIMIT_MARGIN / np.maximum(peaks.max(axis=0), 1e-300)
    excursion = (theta - start) * scale
    low, high = 0.0, 1.0
    for _ in range(WORKSPACE_BISECTIONS):
        mid = 0.5 * (low + high)
        trial = start + excursion * np.r_[mid, mid, mid, 1.0, 1.0]
        low, high = (mid, high) if _module_inside(trial, params) else (low, mid)
    if _module_inside(start + excursion, params):
        low = 1.0
    scale[:3] *= low * LIMIT_MARGIN
    return FourierSeries.from_rest(
        base_frequency, a * scale[:, None], b * scale[:, None], start, periods
    )


def condition_number(
    series: FourierSeries,
    base: object | None = None,
    params: TriMuleParameters = TRIMULE,
    step: float = CONDITION_STEP,
) -> float:
    """cond(Y_b D^-1) along the series sampled every ``step`` (s) over its duration: the base
    regressor's columns (D their norms) stacked over the samples' three motor rows.

    Args:
        series: the excitation.
        base: a :class:`~trimule_mj.model.regressor.BaseParameters`; None:
            ``nominal_base(VARIANT)``.
        params: the robot.
        step: sampling step (s).
    """
    from trimule_mj.model.regressor import BaseParameters, nominal_base, regressor

    b = nominal_base(VARIANT, params) if base is None else base
    assert isinstance(b, BaseParameters)
    t = np.arange(0.0, series.duration, step)
    theta, rate, accel, _ = series.evaluate(t)
    Y_b = b.base_regressor(regressor(theta, rate, accel, VARIANT, params)).reshape(-1, b.rank)
    norms = np.linalg.norm(Y_b, axis=0)
    if not np.all(norms > 0.0):
        return math.inf
    return float(np.linalg.cond(Y_b / norms))


@dataclass(frozen=True)
class Design:
    """An optimised excitation and how it was found.

    Attributes:
        series: the optimised series.
        initial: the series the optimiser started from (the seeded random shape, scaled).
        condition_initial, condition: their condition numbers (:func:`condition_number`).
        iterations: Powell iterations run. evaluations: objective evaluations.
        seed: the seed of the initial shape.
    """

    series: FourierSeries
    initial: FourierSeries
    condition_initial: float
    condition: float
    iterations: int
    evaluations: int
    seed: int


def design_excitation(
    seed: int = 0,
    max_evaluations: int = MAX_EVALUATIONS,
    params: TriMuleParameters = TRIMULE,
    limits: RateLimits = RATE_LIMITS,
) -> Design:
    """Minimise log cond(Y_b) over the design variables from a seeded random shape.

    ``scipy.optimize.minimize`` with Powell's method (derivative-free: the scaling onto the
    tightest limit makes the objective only piecewise smooth, where quasi-Newton line searches
    stall), at most ``max_evaluations`` objective evaluations of one period each (about 0.1 s
    apiece). Deterministic for a seed.
    """
    import scipy.optimize

    from trimule_mj.model.regressor import nominal_base

    base = nominal_base(VARIANT, params)
    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=5 * 2 * (HARMONICS - 1))

    def objective(x: np.ndarray) -> float:
        series = series_from_shape(x, params, limits, periods=1)
        return math.log(condition_number(series, base, params))

    result = scipy.optimize.minimize(
        objective,
        x0,
        method="Powell",
        options={"maxfev": max_evaluations, "xtol": 1e-2, "ftol": 1e-3},
    )
    initial = series_from_shape(x0, params, limits)
    series = series_from_shape(result.x, params, limits)
    return Design(
        series=series,
        initial=initial,
        condition_initial=condition_number(initial, base, params),
        condition=condition_number(series, base, params),
        iterations=int(result.nit),
        evaluations=int(result.nfev),
        seed=seed,
    )
