"""SMC: sliding-mode control with a fixed switching gain (eqs. 42-48)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import CompiledLaw, model_torque
from trimule_mj.control.observation import O_E, O_E_DOT, O_THETA_R_DDOT, OUT_EPS, OUT_S, OUT_TAU
from trimule_mj.jit import JIT

G_C = 0
"""3 entries: sliding-surface slopes C (1/s)."""
G_K = 3
"""3 entries: exponential reaching gains k (1/s)."""
G_EPSILON = 6
"""3 entries: switching gains epsilon (rad/s^2)."""
N_GAINS = 9
"""Length of SMC's gain vector."""


@njit(**JIT)
def sliding_torque(obs: np.ndarray, C: np.ndarray, k: np.ndarray, eps: np.ndarray,
                   out: np.ndarray) -> None:  # fmt: skip
    """Eq. (48) with a given switching gain: s into ``out[OUT_S:]``, tau into ``out[OUT_TAU:]``.

    .. math:: s = C e + \\dot e, \\qquad
              \\tau = M_J [\\ddot\\theta^r - \\epsilon\\,\\mathrm{sgn}(s) - k s - C\\dot e]
              + C_J \\dot\\theta + G_J
    """
    acc = np.empty(3)
    for i in range(3):
        e, e_dot = obs[O_E + i], obs[O_E_DOT + i]
        s = C[i] * e + e_dot
        out[OUT_S + i] = s
        sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        acc[i] = obs[O_THETA_R_DDOT + i] - eps[i] * sgn - k[i] * s - C[i] * e_dot
    model_torque(obs, acc, out[OUT_TAU : OUT_TAU + 3])


@njit(**JIT)
def smc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """SMC's kernel: eq. (48) with the fixed epsilon of the gains (no state)."""
    for i in range(3):
        out[OUT_EPS + i] = gains[G_EPSILON + i]
    sliding_torque(obs, gains[G_C : G_C + 3], gains[G_K : G_K + 3],
                   gains[G_EPSILON : G_EPSILON + 3], out)  # fmt: skip


class SMC(CompiledLaw):
    """Eq. (48) with the exponential reaching law of eq. (44), fixed epsilon.

    .. math:: s = C e + \\dot e, \\qquad
              \\tau = M_J \\ddot\\theta^r + M_J[-\\epsilon\\,\\mathrm{sgn}(s) - k s - C\\dot e]
              + C_J \\dot\\theta + G_J

    Args:
        C: (3,) sliding-surface slopes (1/s).
        k: (3,) exponential reaching gains (1/s).
        epsilon: (3,) switching gains (rad/s^2).
    """

    name = "smc"
    uses_model = True
    kernel = staticmethod(smc_law)

    def __init__(self, C: npt.ArrayLike, k: npt.ArrayLike, epsilon: npt.ArrayLike) -> None:
        self.C, self.k = np.asarray(C, dtype=float), np.asarray(k, dtype=float)
        self._epsilon = np.asarray(epsilon, dtype=float)
        super().__init__()

    def epsilon(self, e: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Switching gain (rad/s^2) for errors e and sliding variable s: fixed here."""
        return self._epsilon

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self._epsilon]
