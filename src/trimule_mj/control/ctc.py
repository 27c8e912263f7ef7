"""Computed-torque control: the model-based PD a reviewer compares sliding-mode laws against."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import carray, njit

from trimule_mj.control.base import BuiltinLaw, DesignInputs, gain, model_torque
from trimule_mj.control.observation import OUT, O
from trimule_mj.jit import JIT
from trimule_mj.layout import Layout
from trimule_mj.model.compiled.linalg import stack_3

GAINS = Layout(
    "ctc_gains",
    [
        gain("kp", 3, "1/s^2", "K_p = C k: acceleration per rad of error"),
        gain("kd", 3, "1/s", "K_d = C + k"),
    ],
)
"""The computed-torque law's gains, in the order its kernel reads them."""
G = GAINS.at


@njit(**JIT)
def ctc_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The computed-torque kernel (no state; s and epsilon stay NaN)."""
    acc = carray(stack_3(), (3,))  # scratch on the stack: no allocation per tick
    for i in range(3):
        acc[i] = (
            obs[O.theta_r_ddot + i]
            - gains[G.kd + i] * obs[O.e_dot + i]
            - gains[G.kp + i] * obs[O.e + i]
        )
    model_torque(obs, acc, out[OUT.tau : OUT.tau + 3])


class ComputedTorque(BuiltinLaw):
    """Computed-torque control (model-based PD), with M_J, C_J, G_J of the analytic model:

    .. math:: \\tau = M_J(\\ddot\\theta^r - K_d \\dot e - K_p e) + C_J\\dot\\theta + G_J

    With the model exact the error obeys e_ddot + K_d e_dot + K_p e = 0; K_d = C + k and
    K_p = C k put its poles at -C and -k, the sliding-mode laws' linear part (eq. 48 with
    epsilon = 0): this is SMC without its switching term.

    Gains: kp (3,) K_p (1/s^2); kd (3,) K_d (1/s).
    """

    name = "ctc"
    summary = "Computed-torque control: poles at -C and -k, no switching term."
    uses_model = True
    kernel = staticmethod(ctc_law)
    gains = GAINS

    @classmethod
    def design(cls, d: DesignInputs) -> dict[str, Any]:
        """K_p = C k and K_d = C + k with C = k = BANDWIDTH: the sliding laws' poles."""
        w = d.bandwidth
        return {"kp": np.full(3, w * w), "kd": np.full(3, w + w)}
