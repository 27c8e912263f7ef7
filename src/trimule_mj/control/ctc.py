"""Computed-torque control: the model-based PD a reviewer compares sliding-mode laws against."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import CompiledLaw, model_torque
from trimule_mj.control.observation import O_E, O_E_DOT, O_THETA_R_DDOT, OUT_TAU
from trimule_mj.jit import JIT

G_KP = 0
"""3 entries: position gains K_p (1/s^2): acceleration per rad of error."""
G_KD = 3
"""3 entries: rate gains K_d (1/s)."""
N_GAINS = 6
"""Length of the computed-torque law's gain vector."""


@njit(**JIT)
def ctc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The computed-torque kernel (no state; s and epsilon stay NaN)."""
    acc = np.empty(3)
    for i in range(3):
        acc[i] = (obs[O_THETA_R_DDOT + i] - gains[G_KD + i] * obs[O_E_DOT + i]
                  - gains[G_KP + i] * obs[O_E + i])  # fmt: skip
    model_torque(obs, acc, out[OUT_TAU : OUT_TAU + 3])


class ComputedTorque(CompiledLaw):
    """Computed-torque control (model-based PD), with M_J, C_J, G_J of the analytic model:

    .. math:: \\tau = M_J(\\ddot\\theta^r - K_d \\dot e - K_p e) + C_J\\dot\\theta + G_J

    With the model exact the error obeys e_ddot + K_d e_dot + K_p e = 0; K_d = C + k and
    K_p = C k put its poles at -C and -k, the sliding-mode laws' linear part (eq. 48 with
    epsilon = 0): this is SMC without its switching term.

    Args:
        kp: (3,) K_p (1/s^2); kd: (3,) K_d (1/s).
    """

    name = "ctc"
    uses_model = True
    kernel = staticmethod(ctc_law)

    def __init__(self, kp: npt.ArrayLike, kd: npt.ArrayLike) -> None:
        self.kp, self.kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        super().__init__()

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.kp, self.kd]
