"""Super-twisting SMC: a continuous second-order sliding mode on the paper's surface."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import CompiledLaw, model_torque
from trimule_mj.control.observation import O_DT, O_E, O_E_DOT, O_THETA_R_DDOT, OUT_S, OUT_TAU
from trimule_mj.jit import JIT

G_C = 0
"""3 entries: sliding-surface slopes C (1/s)."""
G_K = 3
"""3 entries: linear reaching gains k (1/s)."""
G_K1 = 6
"""3 entries: the square-root gain k_1 (rad^(1/2)/s^(3/2))."""
G_K2 = 9
"""3 entries: the integral gain k_2 (rad/s^3)."""
N_GAINS = 12
"""Length of the super-twisting law's gain vector."""

S_Z = 0
"""3 entries of the state: the integral term z (rad/s^2)."""
N_STATE = 3
"""Length of the super-twisting law's state."""


@njit(**JIT)
def st_smc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The super-twisting kernel: uses z, then steps it by forward Euler over one period."""
    acc = np.empty(3)
    dt = obs[O_DT]
    for i in range(3):
        c, e_dot = gains[G_C + i], obs[O_E_DOT + i]
        s = c * obs[O_E + i] + e_dot
        sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        out[OUT_S + i] = s
        v = -gains[G_K1 + i] * math.sqrt(abs(s)) * sgn + state[S_Z + i]
        acc[i] = obs[O_THETA_R_DDOT + i] + v - gains[G_K + i] * s - c * e_dot
        state[S_Z + i] -= gains[G_K2 + i] * sgn * dt
    model_torque(obs, acc, out[OUT_TAU : OUT_TAU + 3])


class SuperTwistingSMC(CompiledLaw):
    """The super-twisting algorithm (Levant) on s = C e + e_dot, with SMC's linear term:

    .. math:: \\tau = M_J[\\ddot\\theta^r + v - k s - C\\dot e] + C_J\\dot\\theta + G_J,
              \\qquad v = -k_1 |s|^{1/2}\\mathrm{sgn}(s) + z, \\qquad
              \\dot z = -k_2\\,\\mathrm{sgn}(s)

    The discontinuity is integrated (z), so the torque is continuous; s and s_dot reach zero
    in finite time against a perturbation whose rate is bounded by L when k_2 > L and k_1 is
    large enough (k_1 = 1.5 sqrt(L), k_2 = 1.1 L is the textbook choice).

    Args:
        C, k: (3,) as SMC's (1/s). k1: (3,) rad^(1/2)/s^(3/2). k2: (3,) rad/s^3.
    """

    name = "st_smc"
    uses_model = True
    kernel = staticmethod(st_smc_law)
    state_size = N_STATE

    def __init__(self, C: npt.ArrayLike, k: npt.ArrayLike, k1: npt.ArrayLike,
                 k2: npt.ArrayLike) -> None:  # fmt: skip
        self.C, self.k = np.asarray(C, dtype=float), np.asarray(k, dtype=float)
        self.k1, self.k2 = np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
        super().__init__()

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self.k1, self.k2]
