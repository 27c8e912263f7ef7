"""Boundary-layer SMC: eq. (48) with sat(s / phi) in place of sgn(s), the classic remedy."""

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
G_PHI = 9
"""3 entries: boundary-layer half-widths phi (rad/s, in units of s)."""
N_GAINS = 12
"""Length of the boundary-layer law's gain vector."""


@njit(**JIT)
def bl_smc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The boundary-layer kernel (no state): s and the fixed epsilon go to the trace."""
    acc = np.empty(3)
    for i in range(3):
        c, e_dot = gains[G_C + i], obs[O_E_DOT + i]
        s = c * obs[O_E + i] + e_dot
        ratio = s / gains[G_PHI + i]
        sat = min(max(ratio, -1.0), 1.0)
        eps = gains[G_EPSILON + i]
        out[OUT_S + i] = s
        out[OUT_EPS + i] = eps
        acc[i] = obs[O_THETA_R_DDOT + i] - eps * sat - gains[G_K + i] * s - c * e_dot
    model_torque(obs, acc, out[OUT_TAU : OUT_TAU + 3])


class BoundaryLayerSMC(CompiledLaw):
    """Eq. (48) with a boundary layer of half-width phi around the sliding surface:

    .. math:: \\tau = M_J[\\ddot\\theta^r - \\epsilon\\,\\mathrm{sat}(s/\\phi) - k s - C\\dot e]
              + C_J\\dot\\theta + G_J, \\qquad
              \\mathrm{sat}(x) = \\max(-1, \\min(1, x))

    Outside the layer (|s| > phi) it is SMC; inside, the switching term is the linear gain
    epsilon / phi on s, so the torque is continuous and the error settles in the layer.

    Args:
        C, k: (3,) as SMC's (1/s). epsilon: (3,) rad/s^2. phi: (3,) rad/s.
    """

    name = "bl_smc"
    uses_model = True
    kernel = staticmethod(bl_smc_law)

    def __init__(self, C: npt.ArrayLike, k: npt.ArrayLike, epsilon: npt.ArrayLike,
                 phi: npt.ArrayLike) -> None:  # fmt: skip
        self.C, self.k = np.asarray(C, dtype=float), np.asarray(k, dtype=float)
        self.epsilon, self.phi = np.asarray(epsilon, dtype=float), np.asarray(phi, dtype=float)
        super().__init__()

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.C, self.k, self.epsilon, self.phi]
