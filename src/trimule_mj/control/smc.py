"""SMC: sliding-mode control with a fixed switching gain (eqs. 42-48)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import ActiveController, ControlOutput

LAW_ID = 1


@njit(cache=True, error_model="numpy")
def smc_torque(e, e_dot, theta_dot, theta_r_ddot, M_J, C_J, G_J, C, k, eps, s_out, tau_out):
    """Eq. (48): tau = M_J (theta_r_ddot - eps sgn(s) - k s - C e_dot) + C_J theta_dot + G_J.

    s = C e + e_dot (eq. 42) is written to ``s_out``; tau (N m) to ``tau_out``.
    """
    acc = np.empty(3)
    for i in range(3):
        s = C[i] * e[i] + e_dot[i]
        s_out[i] = s
        sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        acc[i] = theta_r_ddot[i] - eps[i] * sgn - k[i] * s - C[i] * e_dot[i]
    for i in range(3):
        tau_out[i] = (
            M_J[i, 0] * acc[0] + M_J[i, 1] * acc[1] + M_J[i, 2] * acc[2]
            + C_J[i, 0] * theta_dot[0] + C_J[i, 1] * theta_dot[1] + C_J[i, 2] * theta_dot[2]
            + G_J[i]
        )  # fmt: skip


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
    law_id = LAW_ID
    uses_model = True

    def __init__(self, C: npt.ArrayLike, k: npt.ArrayLike, epsilon: npt.ArrayLike) -> None:
        self.C, self.k = np.asarray(C, dtype=float), np.asarray(k, dtype=float)
        self._epsilon = np.asarray(epsilon, dtype=float)

    def epsilon(self, e: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Switching gain (rad/s^2) for errors e and sliding variable s: fixed here."""
        return self._epsilon

    def compute(self, e, e_dot, theta_dot, theta_r_ddot, terms, dt) -> ControlOutput:  # noqa: D102
        M_J, C_J, G_J = (np.asarray(x, dtype=float) for x in terms)
        e, e_dot = np.asarray(e, float), np.asarray(e_dot, float)
        eps = np.asarray(self.epsilon(e, self.C * e + e_dot), dtype=float)
        s, tau = np.empty(3), np.empty(3)
        smc_torque(e, e_dot, np.asarray(theta_dot, float), np.asarray(theta_r_ddot, float),
                   M_J, C_J, G_J, self.C, self.k, eps, s, tau)  # fmt: skip
        return ControlOutput(tau, s, eps.copy())

    def kernel_gains(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self._epsilon]
