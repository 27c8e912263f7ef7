"""The industrial cascade: a P position loop with feedforward over a PI velocity loop.

What a machine tool's CNC and drives do: at the control tick the CNC closes a proportional
position loop with velocity and acceleration feedforward and sends the drive a velocity
command and a torque feedforward; the drive closes its velocity loop (a PI on its own rate
estimate) and its current loop at several kHz (docs/specification.md section 4.8).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from trimule_mj.control.base import BuiltinLaw, DesignInputs, gain
from trimule_mj.control.cascade_design import (
    Axis,
    LoopLags,
    VelocityLoop,
    design_velocity_loop,
    modes,
)
from trimule_mj.control.observation import OUT, O
from trimule_mj.jit import JIT
from trimule_mj.layout import Layout, slot

GAINS = Layout(
    "cascade_gains",
    [
        gain("kv", 3, "1/s", "position loop gain K_v: velocity command per rad of error"),
        gain("kp_w", 3, "N m s/rad", "velocity loop's proportional gain"),
        gain("ki_w", 3, "N m/rad", "velocity loop's integral gain"),
        gain("inertia", 3, "kg m^2", "the acceleration feedforward's inertia J"),
        gain("model_ff", (), "1", "share of the model's torque feedforward (0: J only)", False),
        gain("integral_limit_Nm", (), "N m", "anti-windup bound on the tick loop's integral"),
    ],
)
"""The cascade's gains, in the order its kernel reads them."""
G = GAINS.at

STATE = Layout("cascade_state", [slot("integral", 3, "rad", "the tick loop's integral of e_w")])
"""The cascade's state: its own velocity loop's integrators (used on a drive without one)."""


@njit(**JIT)
def cascade_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The cascade's kernel: the velocity command and torque feedforward, and the velocity
    loop closed at the tick (the torque for a drive without its own loop)."""
    share = gains[G.model_ff]
    dt = obs[O.dt]
    for i in range(3):
        omega = obs[O.theta_r_dot + i] - gains[G.kv + i] * obs[O.e + i]
        ff = gains[G.inertia + i] * obs[O.theta_r_ddot + i]
        if share > 0.0:
            model = obs[O.G_J + i]
            for j in range(3):
                model += obs[O.M_J + 3 * i + j] * obs[O.theta_r_ddot + j]
                model += obs[O.C_J + 3 * i + j] * obs[O.theta_r_dot + j]
            ff = (1.0 - share) * ff + share * model
        out[OUT.omega_cmd + i] = omega
        out[OUT.tau_ff + i] = ff
        err = omega - obs[O.theta_dot + i]
        state[i] += err * dt
        ki = gains[G.ki_w + i]
        if ki > 0.0:
            bound = gains[G.integral_limit_Nm] / ki
            state[i] = min(max(state[i], -bound), bound)
        out[OUT.tau + i] = ff + gains[G.kp_w + i] * err + ki * state[i]


def loop_plant(d: DesignInputs) -> tuple[list[Axis], LoopLags]:
    """The modes (motor side, :func:`~trimule_mj.control.cascade_design.modes` of M_J at the
    workspace centre) and lags the velocity loop of gain set ``d`` is designed on.

    The ideal drive: rigid modes, the loop closed by the law at the tick on exact rates, its
    torque held over the tick (half a period of delay). A servo drive: in each mode the rotor
    against the rest through the screw, the loop closed by the drive every
    ``velocity_loop.steps`` physics steps on its difference of counts (a period of delay:
    half for the difference, half for the hold), its rate filter and the current loop.
    """
    from trimule_mj.plant.drive_params import CONTROL_PERIOD_S, velocity_loop_period

    mass = np.asarray(d.motor_mass_matrix, dtype=float)
    drive = d.drive
    if drive is None:
        return modes(mass, d.rotor_inertia), LoopLags(delay_s=CONTROL_PERIOD_S / 2)
    f = drive.velocity_loop_filter_hz
    lags = LoopLags(
        current_s=drive.current_time_constant,
        filter_s=1.0 / (2.0 * math.pi * f) if f > 0 else 0.0,
        delay_s=velocity_loop_period(drive),
    )
    s2 = d.screw_ratio**2
    return modes(mass, d.rotor_inertia, drive.screw_stiffness / s2, drive.screw_damping / s2), lags


def designed_loop(d: DesignInputs) -> VelocityLoop:
    """The motors' velocity loops and position gain by the rule of
    :mod:`~trimule_mj.control.cascade_design` on :func:`loop_plant`."""
    axes, lags = loop_plant(d)
    mass = np.asarray(d.motor_mass_matrix, dtype=float)
    return design_velocity_loop(np.asarray(d.motor_inertia), mass, axes, lags)


class Cascade(BuiltinLaw):
    """The industrial cascade (baseline): at the tick, a proportional position loop with
    velocity and acceleration feedforward,

    .. math:: \\omega_c = \\dot\\theta^r - K_v e, \\qquad
              \\tau_{ff} = (1 - m) J \\ddot\\theta^r + m (M_J \\ddot\\theta^r
              + C_J \\dot\\theta^r + G_J)

    (m = ``model_ff``: 0 the industrial J feedforward, 1 the analytic model's), over a PI
    velocity loop :math:`\\tau = \\tau_{ff} + K_{p\\omega} e_\\omega + K_{i\\omega} \\int
    e_\\omega`, e_w = omega_c - theta_dot. On a drive with its own velocity loop
    (``velocity_loop.mode = "velocity"``) the drive closes it at its own rate on its own rate
    estimate (:func:`~trimule_mj.sim.drive_loop.drive_step`); on the ideal drive, which takes
    torque only, the law closes it at the tick on the encoder rates. The wrist keeps the
    package's wrist PID, as under every law.

    Gains: kv (3,) 1/s; kp_w (3,) N m s/rad; ki_w (3,) N m/rad; inertia (3,) kg m^2;
    model_ff (share, 0..1); integral_limit_Nm (N m).
    """

    name = "cascade"
    command = "velocity"
    integrator = "the velocity loop's integrator"
    shared_bandwidth = False  # loop-shaped by its own rule (docs/tuning.md section 6)
    summary = "Industrial cascade: P position loop with feedforward over a PI velocity loop."
    uses_model = True
    kernel = staticmethod(cascade_law)
    gains = GAINS
    state_layout = STATE

    def velocity_loop_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """K_p (3,) N m s/rad and K_i (3,) N m/rad of the drive's velocity loop."""
        return np.asarray(self.kp_w, dtype=float), np.asarray(self.ki_w, dtype=float)

    @classmethod
    def design(cls, d: DesignInputs) -> dict[str, Any]:
        """Velocity loops by a phase and a gain margin in every mode of the coupled axes, K_v a
        quarter of the slowest mode's crossover, J the identified inertia
        (:mod:`~trimule_mj.control.cascade_design`)."""
        v = designed_loop(d)
        return {
            "kv": np.full(3, v.position_gain),
            "kp_w": v.kp,
            "ki_w": v.ki,
            "inertia": np.asarray(d.motor_inertia, dtype=float),
            "model_ff": 0.0,
            "integral_limit_Nm": d.motor_torque_limit,
        }
