"""The small base every active-joint control law shares."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass
class ControlOutput:
    """What a law returns for the three active motors at one control tick.

    Attributes:
        tau: (3,) motor torques before saturation (N m).
        s: (3,) sliding variable s = C e + e_dot (rad/s); NaN for laws without one.
        epsilon: (3,) switching gain in use (rad/s^2); NaN for laws without one.
    """

    tau: np.ndarray
    s: np.ndarray
    epsilon: np.ndarray


class ActiveController(ABC):
    """A control law for the three active motors, in motor-angle coordinates (rad).

    Errors follow the paper (eq. 43): e = theta - theta_r, e_dot = theta_dot - theta_r_dot.
    """

    name: str = ""
    law_id: int = -1
    """Which compiled law the control tick runs (trimule_mj.control.tick)."""
    uses_model: bool = False
    """Whether the law needs M_J, C_J, G_J from the analytic model at every tick."""

    @abstractmethod
    def kernel_gains(self) -> np.ndarray:
        """The law's gains as one flat vector, in the order its compiled function reads them."""

    def reset(self) -> None:  # noqa: B027 - a no-op for the stateless laws, by design
        """Forget any internal state (integrators) before a new run."""

    @abstractmethod
    def compute(
        self,
        e: np.ndarray,
        e_dot: np.ndarray,
        theta_dot: np.ndarray,
        theta_r_ddot: np.ndarray,
        terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
        dt: float,
    ) -> ControlOutput:
        """Motor torques for errors e (rad), e_dot (rad/s), actual rates (rad/s), command
        accelerations (rad/s^2), model terms (M_J, C_J, G_J) or None, control period dt (s)."""
