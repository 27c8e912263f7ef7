"""PID: the baseline for the active motors and the law of the wrist under every controller."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import ActiveController, ControlOutput

LAW_ID = 0


@njit(cache=True, error_model="numpy")
def pid_torque(e, e_dot, integral, kp, ki, kd, integral_limit, dt, tau_out):
    """tau = -(K_p e + K_i integral(e) + K_d e_dot), e = theta - theta_r (N m, rad).

    ``integral`` (rad s) is updated in place and clamped so that |K_i integral| never exceeds
    ``integral_limit`` (N m): with drives that saturate, an unclamped integrator winds up.
    """
    for i in range(e.shape[0]):
        integral[i] += e[i] * dt
        if ki[i] > 0.0:
            bound = integral_limit / ki[i]
            integral[i] = min(max(integral[i], -bound), bound)
        tau_out[i] = -(kp[i] * e[i] + ki[i] * integral[i] + kd[i] * e_dot[i])


class PIDLaw:
    """A PID on n axes with its integrator state (gains N m/rad, N m/(rad s), N m s/rad)."""

    def __init__(
        self, kp: npt.ArrayLike, ki: npt.ArrayLike, kd: npt.ArrayLike, integral_limit: float
    ) -> None:
        self.kp, self.ki, self.kd = (np.asarray(x, dtype=float) for x in (kp, ki, kd))
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros_like(self.kp)

    def reset(self) -> None:
        self.integral[:] = 0.0

    def torque(self, e: np.ndarray, e_dot: np.ndarray, dt: float) -> np.ndarray:
        out = np.empty_like(self.kp)
        pid_torque(np.asarray(e, float), np.asarray(e_dot, float), self.integral, self.kp,
                   self.ki, self.kd, self.integral_limit, dt, out)  # fmt: skip
        return out

    def kernel_gains(self) -> np.ndarray:
        """(kp, ki, kd, integral_limit) flattened, as the compiled control tick reads them."""
        return np.r_[self.kp, self.ki, self.kd, self.integral_limit]


class PID(ActiveController):
    """PID on each active motor: no model, the paper's baseline."""

    name = "pid"
    law_id = LAW_ID
    uses_model = False

    def __init__(self, law: PIDLaw) -> None:
        self.law = law

    def reset(self) -> None:
        self.law.reset()

    def compute(self, e, e_dot, theta_dot, theta_r_ddot, terms, dt) -> ControlOutput:  # noqa: D102
        nan = np.full(3, np.nan)
        return ControlOutput(self.law.torque(e, e_dot, dt), nan, nan)

    def kernel_gains(self) -> np.ndarray:  # noqa: D102
        return self.law.kernel_gains()


class WristPID(PIDLaw):
    """The wrist's PID on (theta_C, theta_A), the same under every active-joint controller."""
