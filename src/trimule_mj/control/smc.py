"""SMC: sliding-mode control with a fixed switching gain (eqs. 42-48)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import carray, njit

from trimule_mj.control.base import BuiltinLaw, DesignInputs, gain, model_torque, switching_gains
from trimule_mj.control.observation import OUT, O
from trimule_mj.jit import JIT
from trimule_mj.layout import Layout
from trimule_mj.model.compiled.linalg import stack_3

SWITCHING = {"ideal": {"epsilon": 2000.0}, "servo": {"epsilon": 62.5}}
"""SMC's fixed switching gain epsilon (rad/s^2) per gain set: the grid search of
docs/tuning.md (the servo set's under the acceptance limits, section 5)."""

C_GAIN = gain("C", 3, "1/s", "sliding-surface slope, shared by the sliding-mode laws")
"""The sliding-surface slopes C of eq. (42)."""
K_GAIN = gain("k", 3, "1/s", "reaching gain, shared by the sliding-mode laws")
"""The exponential reaching gains k of eq. (44)."""

GAINS = Layout("smc_gains", [C_GAIN, K_GAIN, gain("epsilon", 3, "rad/s^2", "switching gain")])
"""SMC's gains, in the order its kernel reads them."""
G = GAINS.at


@njit(**JIT)
def sliding_torque(
    obs: np.ndarray, C: np.ndarray, k: np.ndarray, eps: np.ndarray, out: np.ndarray
) -> None:
    """Eq. (48) with a given switching gain: s into ``out[OUT.s:]``, tau into ``out[OUT.tau:]``.

    .. math:: s = C e + \\dot e, \\qquad
              \\tau = M_J [\\ddot\\theta^r - \\epsilon\\,\\mathrm{sgn}(s) - k s - C\\dot e]
              + C_J \\dot\\theta + G_J
    """
    acc = carray(stack_3(), (3,))  # scratch on the stack: no allocation per tick
    for i in range(3):
        e, e_dot = obs[O.e + i], obs[O.e_dot + i]
        s = C[i] * e + e_dot
        out[OUT.s + i] = s
        sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        acc[i] = obs[O.theta_r_ddot + i] - eps[i] * sgn - k[i] * s - C[i] * e_dot
    model_torque(obs, acc, out[OUT.tau : OUT.tau + 3])


@njit(**JIT)
def smc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """SMC's kernel: eq. (48) with the fixed epsilon of the gains (no state)."""
    for i in range(3):
        out[OUT.epsilon + i] = gains[G.epsilon + i]
    sliding_torque(
        obs, gains[G.C : G.C + 3], gains[G.k : G.k + 3], gains[G.epsilon : G.epsilon + 3], out
    )


class SMC(BuiltinLaw):
    """Eq. (48) with the exponential reaching law of eq. (44), fixed epsilon.

    .. math:: s = C e + \\dot e, \\qquad
              \\tau = M_J \\ddot\\theta^r + M_J[-\\epsilon\\,\\mathrm{sgn}(s) - k s - C\\dot e]
              + C_J \\dot\\theta + G_J

    Gains: C (3,) sliding-surface slopes (1/s); k (3,) exponential reaching gains (1/s);
    epsilon (3,) switching gains (rad/s^2).
    """

    name = "smc"
    paper = True
    summary = "SMC (eqs. 42-48) with a fixed switching gain."
    uses_model = True
    kernel = staticmethod(smc_law)
    gains = GAINS

    def epsilon(self, e: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Switching gain (rad/s^2) for errors e and sliding variable s: fixed here."""
        return np.asarray(self.gain_values["epsilon"])

    @classmethod
    def design(cls, d: DesignInputs) -> dict[str, Any]:
        """C = k = the bandwidth; epsilon from the grid search of docs/tuning.md."""
        return switching_gains(SWITCHING, d)
