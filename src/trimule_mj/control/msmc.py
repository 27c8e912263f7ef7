"""MSMC: sliding-mode control with the self-adaptive switching gain of eq. (52)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.smc import SMC

LAW_ID = 2


@njit(cache=True, error_model="numpy")
def msmc_epsilon(e, s, h, delta, eps_out):
    """Eq. (52): eps_i = h_i |e_i| / (1 + |e_i|) exp(-delta_i |s_i|) (rad/s^2)."""
    for i in range(e.shape[0]):
        ae = abs(e[i])
        eps_out[i] = h[i] * ae / (1.0 + ae) * math.exp(-delta[i] * abs(s[i]))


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
    law_id = LAW_ID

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

    def kernel_gains(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self.h, self.delta]
