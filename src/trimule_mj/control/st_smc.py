"""Super-twisting SMC: a continuous second-order sliding mode on the paper's surface."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import carray, njit

from trimule_mj.control.base import BuiltinLaw, DesignInputs, gain, model_torque, switching_gains
from trimule_mj.control.observation import OUT, O
from trimule_mj.control.smc import C_GAIN, K_GAIN
from trimule_mj.jit import JIT
from trimule_mj.layout import Layout, slot
from trimule_mj.model.compiled.linalg import stack_3

SWITCHING = {"ideal": {"k1": 1000.0, "k2": 1.0e5}, "servo": {"k1": 15.625, "k2": 3000.0}}
"""Super-twisting SMC's square-root gain k_1 (rad^(1/2)/s^(3/2)) and integral gain k_2
(rad/s^3) per gain set: the grid search of
docs/tuning.md (the servo set's under the acceptance limits, section 5)."""

GAINS = Layout(
    "st_smc_gains",
    [
        C_GAIN,
        K_GAIN,
        gain("k1", 3, "rad^0.5/s^1.5", "square-root gain"),
        gain("k2", 3, "rad/s^3", "integral gain"),
    ],
)
"""The super-twisting law's gains, in the order its kernel reads them."""
G = GAINS.at

STATE = Layout("st_smc_state", [slot("z", 3, "rad/s^2", "the integral term z")])
"""The super-twisting law's state."""
Z = STATE.at


@njit(**JIT)
def st_smc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The super-twisting kernel: uses z, then steps it by forward Euler over one period."""
    acc = carray(stack_3(), (3,))  # scratch on the stack: no allocation per tick
    dt = obs[O.dt]
    for i in range(3):
        c, e_dot = gains[G.C + i], obs[O.e_dot + i]
        s = c * obs[O.e + i] + e_dot
        sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        out[OUT.s + i] = s
        v = -gains[G.k1 + i] * math.sqrt(abs(s)) * sgn + state[Z.z + i]
        acc[i] = obs[O.theta_r_ddot + i] + v - gains[G.k + i] * s - c * e_dot
        state[Z.z + i] -= gains[G.k2 + i] * sgn * dt
    model_torque(obs, acc, out[OUT.tau : OUT.tau + 3])


class SuperTwistingSMC(BuiltinLaw):
    """The super-twisting algorithm (Levant) on s = C e + e_dot, with SMC's linear term:

    .. math:: \\tau = M_J[\\ddot\\theta^r + v - k s - C\\dot e] + C_J\\dot\\theta + G_J,
              \\qquad v = -k_1 |s|^{1/2}\\mathrm{sgn}(s) + z, \\qquad
              \\dot z = -k_2\\,\\mathrm{sgn}(s)

    The discontinuity is integrated (z), so the torque is continuous; s and s_dot reach zero
    in finite time against a perturbation whose rate is bounded by L when k_2 > L and k_1 is
    large enough (k_1 = 1.5 sqrt(L), k_2 = 1.1 L is the textbook choice).

    Gains: C, k (3,) as SMC's (1/s); k1 (3,) rad^(1/2)/s^(3/2); k2 (3,) rad/s^3.
    """

    name = "st_smc"
    integrator = "the super-twisting term"
    summary = "Super-twisting SMC on the surface of eq. (42)."
    uses_model = True
    kernel = staticmethod(st_smc_law)
    gains = GAINS
    state_layout = STATE

    @classmethod
    def design(cls, d: DesignInputs) -> dict[str, Any]:
        """C = k = the bandwidth; k1 and k2 from the grid search of docs/tuning.md."""
        return switching_gains(SWITCHING, d)
