"""SMC: sliding-mode control with a fixed switching gain (eqs. 42-48)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from trimule_mj.controllers.base import ActiveController, ControlOutput


class SMC(ActiveController):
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

    def __init__(self, C: npt.ArrayLike, k: npt.ArrayLike, epsilon: npt.ArrayLike) -> None:
        self.C, self.k = np.asarray(C, dtype=float), np.asarray(k, dtype=float)
        self._epsilon = np.asarray(epsilon, dtype=float)

    def epsilon(self, e: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Switching gain (rad/s^2) for errors e and sliding variable s: fixed here."""
        return self._epsilon

    def compute(self, e, e_dot, theta_dot, theta_r_ddot, terms, dt) -> ControlOutput:  # noqa: D102
        M_J, C_J, G_J = terms
        s = self.C * e + e_dot
        eps = self.epsilon(e, s)
        accel = theta_r_ddot - eps * np.sign(s) - self.k * s - self.C * e_dot
        return ControlOutput(M_J @ accel + C_J @ theta_dot + G_J, s, np.array(eps, dtype=float))
