"""The cascade's velocity loop, designed by a phase margin on the axis it drives.

The rule (docs/tuning.md section 6), as a machine-tool drive is commissioned:

1. **The loop.** A PI on the motor rate, C(s) = K_p (1 + omega_i / s), its corner
   omega_i = :data:`PI_CORNER` omega_c (the slowest mode's), on the axis seen from the motor:
   the rotor J_m against the load J_L (motor side) through the screw's stiffness k and
   damping c (motor side: k / s^2, c / s^2), times the lags between the command and the
   measured rate (:class:`LoopLags`: the current loop's first-order lag, the rate filter, a
   pure delay for the sampling).
2. **The coupling.** Each motor's gains are in proportion to its own inertia, K_p = kappa J_i;
   the three axes are coupled (M_J is not diagonal), so the loops close in M_J's eigen-
   directions (:func:`modes`), each at kappa J_bar / J_mode: 2.5 times faster in the lightest
   direction than on a motor alone, 1.8 times slower in the heaviest.
3. **The crossover.** kappa starts where the lightest mode, rigid, has
   :data:`PHASE_MARGIN_DEG` of phase margin at its crossover, and is lowered by
   :data:`BACK_OFF` until every mode (two-mass on a servo drive) keeps that phase margin at
   every crossover and a gain margin of :data:`GAIN_MARGIN`.
4. **The position loop.** K_v = :data:`POSITION_FRACTION` of the slowest mode's velocity
   crossover (1/s) (machine-tool practice puts the position loop at 1/3 to 1/5 of the
   velocity loop's bandwidth).

Everything in SI: rad/s, kg m^2, N m, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PHASE_MARGIN_DEG = 50.0
"""The velocity loop's phase margin (degrees): drives are commissioned at 45-60."""
GAIN_MARGIN = 2.0
"""The compliant axis's gain margin (6 dB), at every phase crossing of -180 degrees."""
PI_CORNER = 0.25
"""omega_i / omega_c: the PI's corner two octaves below the crossover (14 degrees of lag)."""
POSITION_FRACTION = 0.25
"""K_v / omega_c: the position loop's gain as a share of the velocity loop's crossover."""
BACK_OFF = 0.98
"""The factor omega_c is lowered by while the compliant axis misses a margin."""
FREQUENCIES = np.geomspace(1.0, 2.0e5, 40_000)
"""The grid (rad/s) the margins are read on: 1 rad/s to 32 kHz."""


@dataclass(frozen=True)
class LoopLags:
    """What lies between the PI's torque and the rate it measures, besides the axis.

    Attributes:
        current_s: the current loop's first-order time constant (s); 0: none.
        filter_s: the rate filter's first-order time constant (s); 0: none.
        delay_s: a pure delay (s): half a sample of hold, plus half a sample for a rate from
            a backward difference.
    """

    current_s: float = 0.0
    filter_s: float = 0.0
    delay_s: float = 0.0

    def response(self, w: np.ndarray) -> np.ndarray:
        """Their frequency response at ``w`` (rad/s)."""
        s = 1j * w
        return np.exp(-s * self.delay_s) / ((self.current_s * s + 1.0) * (self.filter_s * s + 1.0))


@dataclass(frozen=True)
class Axis:
    """One screw axis from its motor: rotor against the load through the screw.

    Attributes:
        inertia: the axis's whole inertia at the motor, J = J_m + J_L (kg m^2).
        rotor: the rotor's J_m (kg m^2).
        stiffness: the screw's stiffness at the motor, k / s^2 (N m/rad); inf: rigid.
        damping: its damping at the motor, c / s^2 (N m s/rad).
    """

    inertia: float
    rotor: float
    stiffness: float = math.inf
    damping: float = 0.0

    def rate_response(self, w: np.ndarray, rigid: bool = False) -> np.ndarray:
        """The motor rate per motor torque at ``w`` (rad/s; rad/s per N m):

        .. math:: \\frac{J_L s^2 + c s + k}{s\\,(J_m J_L s^2 + J (c s + k))}

        (1 / J s for a rigid axis)."""
        s = 1j * w
        if rigid or math.isinf(self.stiffness):
            return 1.0 / (self.inertia * s)
        load = self.inertia - self.rotor
        k, c = self.stiffness, self.damping
        num = load * s * s + c * s + k
        return num / (s * (self.rotor * load * s * s + self.inertia * (c * s + k)))


@dataclass(frozen=True)
class VelocityLoop:
    """The designed velocity loops of the three motors and their position gain.

    Attributes:
        kappa: the loops' gain per unit of inertia, K_p = kappa J_i (1/s).
        kp: (3,) the PI's proportional gains (N m s/rad).
        ki: (3,) its integral gains, K_p omega_i (N m/rad).
        corner: omega_i (rad/s).
        crossovers: (3,) each mode's crossover, kappa J_bar / J_mode (rad/s), lightest first.
        position_gain: K_v (1/s), the same on every motor.
        phase_margin_deg: the smallest phase margin of any mode at any crossover (degrees).
        gain_margin: the smallest gain margin of any mode (inf: the phase never crosses -180).
    """

    kappa: float
    kp: np.ndarray
    ki: np.ndarray
    corner: float
    crossovers: np.ndarray
    position_gain: float
    phase_margin_deg: float
    gain_margin: float


def open_loop(
    axis: Axis, lags: LoopLags, kp: float, ki: float, w: np.ndarray, rigid: bool = False
) -> np.ndarray:
    """L(jw) of one velocity loop: PI (kp N m s/rad, ki N m/rad), lags and axis."""
    pi = kp + ki / (1j * w)
    return pi * lags.response(w) * axis.rate_response(w, rigid)


def margins(loop: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """(smallest phase margin in degrees over every gain crossover, smallest gain margin over
    every phase crossing of -180 degrees; inf where there is none) of L sampled at ``w``."""
    mag = np.abs(loop)
    phase = np.unwrap(np.angle(loop))
    pm, gm = math.inf, math.inf
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        pm = min(pm, math.degrees(phase[i] + math.pi))
    turns = (phase + math.pi) / (2 * math.pi)
    for i in np.flatnonzero(np.diff(np.floor(turns)) != 0):
        gm = min(gm, 1.0 / mag[i])
    return pm, gm


def _rigid_crossover(lags: LoopLags) -> float:
    """omega_c (rad/s) at which a rigid axis has :data:`PHASE_MARGIN_DEG` (bisection on its
    phase, -90 degrees - atan(omega_i / omega) - the lags', which falls with omega)."""
    target = math.radians(PHASE_MARGIN_DEG - 180.0)

    def phase(w: float) -> float:
        lag = math.atan(lags.current_s * w) + math.atan(lags.filter_s * w) + w * lags.delay_s
        return -math.pi / 2 - math.atan(PI_CORNER) - lag

    lo, hi = 1.0, 1.0e7
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if phase(mid) > target else (lo, mid)
    return lo


def modes(
    mass_matrix: np.ndarray, rotor: float, stiffness: float = math.inf, damping: float = 0.0
) -> list[Axis]:
    """The coupled axes' modes, lightest first: M's eigen-inertias, each its rotor J_m (the
    same on every motor) against the rest through the screw (stiffness N m/rad, damping
    N m s/rad at the motor; inf: rigid). With equal rotors and screws the motor-side
    rate response is diagonal in M's eigenvectors (:func:`trimule_mj.plant.drive.axial_modes`
    splits the axial modes the same way)."""
    eig = np.linalg.eigvalsh(np.asarray(mass_matrix, dtype=float))
    return [Axis(float(e), rotor, stiffness, damping) for e in eig]


def mode_loop(
    mode: Axis, lags: LoopLags, kappa: float, mean_inertia: float, corner: float, w: np.ndarray
) -> np.ndarray:
    """One mode's loop when each motor's gains are kappa J_i: the mode sees kappa J_bar (the
    motors' mean inertia standing for diag(M) in that direction)."""
    kp = kappa * mean_inertia
    return open_loop(mode, lags, kp, kp * corner, w)


def design_velocity_loop(
    inertia: np.ndarray, mass_matrix: np.ndarray, axes: list[Axis], lags: LoopLags
) -> VelocityLoop:
    """The rule of this module on motors of identified inertia ``inertia`` (3,) (kg m^2, the
    diagonal of ``mass_matrix``) whose coupled modes are ``axes`` (:func:`modes`).

    kappa starts where the lightest mode, rigid, has the phase margin at its crossover, and
    falls by :data:`BACK_OFF` until every mode keeps both margins; the PI's corner sits at
    :data:`PI_CORNER` of the slowest mode's crossover and K_v at :data:`POSITION_FRACTION`
    of it.
    """
    inertia = np.asarray(inertia, dtype=float)
    mean = float(inertia.mean())
    heaviness = np.array([a.inertia for a in axes]) / mean
    kappa = _rigid_crossover(lags) * heaviness.min()
    while True:
        crossovers = kappa / heaviness
        corner = PI_CORNER * float(crossovers.min())
        pm, gm = math.inf, math.inf
        for a in axes:
            p, g = margins(mode_loop(a, lags, kappa, mean, corner, FREQUENCIES), FREQUENCIES)
            pm, gm = min(pm, p), min(gm, g)
        if pm >= PHASE_MARGIN_DEG - 1e-6 and gm >= GAIN_MARGIN:
            kp = kappa * inertia
            slowest = float(crossovers.min())
            return VelocityLoop(
                kappa, kp, kp * corner, corner, crossovers, POSITION_FRACTION * slowest, pm, gm
            )
        kappa *= BACK_OFF


def closed_loop_bandwidth(
    mode: Axis, lags: LoopLags, loop: VelocityLoop, mean_inertia: float
) -> float:
    """The -3 dB frequency (rad/s) of one mode's closed velocity loop, command to motor rate:
    the first w at which |L / (1 + L)| falls below 1 / sqrt 2."""
    L = mode_loop(mode, lags, loop.kappa, mean_inertia, loop.corner, FREQUENCIES)
    closed = np.abs(L / (1.0 + L))
    below = np.flatnonzero(closed < 1.0 / math.sqrt(2.0))
    return float(FREQUENCIES[below[0]])


def closed_loop_step(
    mode: Axis, lags: LoopLags, loop: VelocityLoop, mean_inertia: float, t: np.ndarray
) -> np.ndarray:
    """One mode's closed velocity loop's response to a unit step of the command at times
    ``t`` (s), from its frequency response T = L / (1 + L) (causal and stable: the step
    response is (2 / pi) int_0^inf Re T(jw) sin(w t) / w dw, on a uniform grid of w up to
    the top of :data:`FREQUENCIES`)."""
    w = np.linspace(0.5, FREQUENCIES[-1], 100_000)
    L = mode_loop(mode, lags, loop.kappa, mean_inertia, loop.corner, w)
    real = (L / (1.0 + L)).real
    dw = w[1] - w[0]
    return np.array([2.0 / math.pi * float(np.sum(real * np.sin(w * x) / w)) * dw for x in t])


def rise_time(t: np.ndarray, y: np.ndarray) -> float:
    """The 10-90 % rise time (s) of a unit step response ``y`` sampled at ``t`` (s)."""
    return float(t[np.argmax(y >= 0.9)] - t[np.argmax(y >= 0.1)])
