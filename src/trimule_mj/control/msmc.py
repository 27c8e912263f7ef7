"""MSMC: sliding-mode control with the self-adaptive switching gain of eq. (52)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.observation import O_E, O_E_DOT, OUT_EPS, OUT_S
from trimule_mj.control.smc import SMC, sliding_torque
from trimule_mj.jit import JIT

G_C = 0
"""3 entries: sliding-surface slopes C (1/s)."""
G_K = 3
"""3 entries: exponential reaching gains k (1/s)."""
G_H = 6
"""3 entries: eq. (52)'s gains h (rad/s^2)."""
G_DELTA = 9
"""3 entries: eq. (52)'s decay rates delta (s/rad)."""
N_GAINS = 12
"""Length of MSMC's gain vector."""


@njit(**JIT)
def msmc_epsilon(e: np.ndarray, s: np.ndarray, h: np.ndarray, delta: np.ndarray,
                 eps_out: np.ndarray) -> None:  # fmt: skip
    """Eq. (52): eps_i = h_i |e_i| / (1 + |e_i|) exp(-delta_i |s_i|) (rad/s^2)."""
    for i in range(e.shape[0]):
        ae = abs(e[i])
        eps_out[i] = h[i] * ae / (1.0 + ae) * math.exp(-delta[i] * abs(s[i]))


@njit(**JIT)
def msmc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """MSMC's kernel: s (eq. 42), epsilon from eq. (52), then eq. (48) (no state)."""
    for i in range(3):
        out[OUT_S + i] = gains[G_C + i] * obs[O_E + i] + obs[O_E_DOT + i]
    eps = out[OUT_EPS : OUT_EPS + 3]
    msmc_epsilon(obs[O_E : O_E + 3], out[OUT_S : OUT_S + 3], gains[G_H : G_H + 3],
                 gains[G_DELTA : G_DELTA + 3], eps)  # fmt: skip
    sliding_torque(obs, gains[G_C : G_C + 3], gains[G_K : G_K + 3], eps, out)


class MSMC(SMC):
    """Eq. (48) with epsilon from the system state (eq. 52):

    .. math:: \\epsilon_i = \\frac{h_i |e_i|}{1 + |e_i|} e^{-\\delta_i |s_i|}

    Far from the surface (|s| large) epsilon vanishes and the reaching is exponential (eq. 49);
    on it (s -> 0) epsilon -> h|e|/(1+|e|), which itself vanishes with the error.

    Args:
        C, k: as for :class:`SMC` (1/s); the same values as SMC's for a fair comparison.
        h: (3,) gains h_i (rad/s^2).
        delta: (3,) decay rates delta_i (s/rad).
    """

    name = "msmc"
    kernel = staticmethod(msmc_law)

    def __init__(
        self, C: npt.ArrayLike, k: npt.ArrayLike, h: npt.ArrayLike, delta: npt.ArrayLike
    ) -> None:
        super().__init__(C, k, np.zeros(3))
        self.h, self.delta = np.asarray(h, dtype=float), np.asarray(delta, dtype=float)

    def epsilon(self, e: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Eq. (52) (rad/s^2) for errors e (rad) and sliding variable s (rad/s)."""
        out = np.empty(len(self.h))
        msmc_epsilon(np.asarray(e, float), np.asarray(s, float), self.h, self.delta, out)
        return out

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self.h, self.delta]
