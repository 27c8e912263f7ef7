"""PID: the baseline for the active motors and the law of the wrist under every controller."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.base import CompiledLaw
from trimule_mj.control.observation import O_DT, O_E, O_E_DOT, OUT_TAU
from trimule_mj.jit import JIT

G_KP = 0
"""3 entries: proportional gains (N m/rad)."""
G_KI = 3
"""3 entries: integral gains (N m/(rad s))."""
G_KD = 6
"""3 entries: derivative gains (N m s/rad)."""
G_INTEGRAL_LIMIT = 9
"""Anti-windup bound on |K_i integral(e)| (N m)."""
N_GAINS = 10
"""Length of the PID's gain vector."""

W_KP = 0
"""2 entries of the wrist's gain vector: proportional gains (N m/rad)."""
W_KI = 2
"""2 entries: integral gains (N m/(rad s))."""
W_KD = 4
"""2 entries: derivative gains (N m s/rad)."""
W_INTEGRAL_LIMIT = 6
"""Anti-windup bound (N m)."""
N_WRIST_GAINS = 7
"""Length of the wrist PID's gain vector."""


@njit(**JIT)
def pid_torque(
    e: np.ndarray,
    e_dot: np.ndarray,
    integral: np.ndarray,
    kp: np.ndarray,
    ki: np.ndarray,
    kd: np.ndarray,
    integral_limit: float,
    dt: float,
    tau_out: np.ndarray,
) -> None:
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


@njit(**JIT)
def pid_law(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """The PID's kernel: :func:`pid_torque` on the motors; ``state`` is the (3,) integral."""
    pid_torque(obs[O_E : O_E + 3], obs[O_E_DOT : O_E_DOT + 3], state, gains[G_KP : G_KP + 3],
               gains[G_KI : G_KI + 3], gains[G_KD : G_KD + 3], gains[G_INTEGRAL_LIMIT],
               obs[O_DT], out[OUT_TAU : OUT_TAU + 3])  # fmt: skip


class PID(CompiledLaw):
    """PID on each active motor: no model, the paper's baseline.

    Args:
        kp: (3,) N m/rad; ki: (3,) N m/(rad s); kd: (3,) N m s/rad.
        integral_limit: anti-windup bound on |K_i integral(e)| (N m).
    """

    name = "pid"
    uses_model = False
    kernel = staticmethod(pid_law)
    state_size = 3

    def __init__(
        self, kp: npt.ArrayLike, ki: npt.ArrayLike, kd: npt.ArrayLike, integral_limit: float
    ) -> None:
        self.kp, self.ki, self.kd = (np.asarray(x, dtype=float) for x in (kp, ki, kd))
        self.integral_limit = float(integral_limit)
        super().__init__()

    @property
    def integral(self) -> np.ndarray:
        """The integrators (rad s): the kernel's state."""
        return self.state

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return np.r_[self.kp, self.ki, self.kd, self.integral_limit]


class WristPID:
    """The wrist's PID on (theta_C, theta_A), the same under every active-joint controller.

    The package runs it (the plant side, not a law's): gains N m/rad, N m/(rad s), N m s/rad.
    """

    def __init__(
        self, kp: npt.ArrayLike, ki: npt.ArrayLike, kd: npt.ArrayLike, integral_limit: float
    ) -> None:
        self.kp, self.ki, self.kd = (np.asarray(x, dtype=float) for x in (kp, ki, kd))
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros_like(self.kp)

    def reset(self) -> None:
        """Zero the integrators."""
        self.integral[:] = 0.0

    def torque(self, e: npt.ArrayLike, e_dot: npt.ArrayLike, dt: float) -> np.ndarray:
        """(2,) wrist torques (N m) for errors e (rad), e_dot (rad/s), period dt (s)."""
        out = np.empty_like(self.kp)
        pid_torque(np.asarray(e, float), np.asarray(e_dot, float), self.integral, self.kp,
                   self.ki, self.kd, self.integral_limit, dt, out)  # fmt: skip
        return out

    def kernel_gains(self) -> np.ndarray:
        """The gain vector in the ``W_*`` layout the plant kernel reads."""
        return np.r_[self.kp, self.ki, self.kd, self.integral_limit]
