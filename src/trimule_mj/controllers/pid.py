"""PID: the baseline for the active motors and the law of the wrist under every controller."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from trimule_mj.controllers.base import ActiveController, ControlOutput


class PIDLaw:
    """tau = -(K_p e + K_i integral(e) + K_d e_dot), e = theta - theta_r (N m, rad).

    The integrator is clamped so that |K_i integral(e)| never exceeds ``integral_limit`` (N m):
    with drives that saturate, an unclamped integrator winds up.
    """

    def __init__(
        self, kp: npt.ArrayLike, ki: npt.ArrayLike, kd: npt.ArrayLike, integral_limit: float
    ) -> None:
        self.kp, self.ki, self.kd = (np.asarray(x, dtype=float) for x in (kp, ki, kd))
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros_like(self.kp)

    def reset(self) -> None:
        self.integral[:] = 0.0

    def torque(self, e: np.ndarray, e_dot: np.ndarray, dt: float) -> np.ndarray:
        self.integral += e * dt
        with np.errstate(divide="ignore"):
            bound = np.where(self.ki > 0, self.integral_limit / self.ki, np.inf)
        np.clip(self.integral, -bound, bound, out=self.integral)
        return -(self.kp * e + self.ki * self.integral + self.kd * e_dot)


class PID(ActiveController):
    """PID on each active motor: no model, the paper's baseline."""

    name = "pid"
    uses_model = False

    def __init__(self, law: PIDLaw) -> None:
        self.law = law

    def reset(self) -> None:
        self.law.reset()

    def compute(self, e, e_dot, theta_dot, theta_r_ddot, terms, dt) -> ControlOutput:  # noqa: D102
        nan = np.full(3, np.nan)
        return ControlOutput(self.law.torque(e, e_dot, dt), nan, nan)


class WristPID(PIDLaw):
    """The wrist's PID on (theta_C, theta_A), the same under every active-joint controller."""
