"""The law interface: a Python law (``reset`` + ``__call__(obs)``) or a compiled one (a kernel).

Two kinds of law drive the three active motors, and the package gives both the same plant side
(encoders, model evaluation, wrist PID, saturation, disturbances, traces, failure checks):

* a **Python law**: any object with ``reset()`` and ``__call__(obs) -> (3,)`` torques (N m),
  ``obs`` an :class:`~trimule_mj.control.observation.Observation`; it sees M_J, C_J, G_J only
  if it declares ``uses_model = True``. It runs in MuJoCo's control callback at 1 kHz, at
  whatever Python costs.
* a **compiled law** (:class:`CompiledLaw`): a numba ``@njit`` kernel with the signature

  .. code-block:: python

      def kernel(obs, gains, state, out):  # float64[::1] each, returns None
          ...

  ``obs`` is the observation vector (slots ``O_*`` of :mod:`trimule_mj.control.observation`),
  ``gains`` the law's packed gains (its own named layout), ``state`` its internal state
  (integrators; zeroed by ``reset``), ``out`` the output vector: torques in
  ``out[OUT_TAU:OUT_TAU + 3]`` (N m), optionally s and epsilon for the trace. Arrays only, no
  Python objects: the kernel runs inside the compiled tick, and a native (``@cfunc``) control
  callback can call it the same way.

Every built-in law (PID, SMC, MSMC and the baselines) is a :class:`CompiledLaw` and is also a
Python law: calling it on an Observation runs its kernel.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit

from trimule_mj.control.observation import (
    N_OBS,
    N_OUT,
    O_C_J,
    O_DT,
    O_E,
    O_E_DOT,
    O_G_J,
    O_M_J,
    O_T,
    O_THETA,
    O_THETA_DOT,
    O_THETA_R,
    O_THETA_R_DDOT,
    O_THETA_R_DOT,
    OUT_EPS,
    OUT_S,
    OUT_TAU,
    Observation,
    observation_vector,
)
from trimule_mj.jit import JIT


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


class Law(ABC):
    """A control law of the three active motors, in motor-angle coordinates (rad).

    Errors follow the paper (eq. 43): e = theta - theta_r, e_dot = theta_dot - theta_r_dot.
    Any object with ``reset`` and ``__call__`` (and optionally ``name``, ``uses_model``) is
    accepted as a law; this base only documents the interface.
    """

    name: str = ""
    uses_model: bool = False
    """Whether the law needs M_J, C_J, G_J from the analytic model at every tick."""

    def reset(self) -> None:  # noqa: B027 - a no-op for the stateless laws, by design
        """Forget any internal state (integrators) before a new run."""

    @abstractmethod
    def __call__(self, obs: Observation) -> np.ndarray:
        """(3,) motor torques (N m) for one tick's observation."""


class CompiledLaw(Law):
    """A law whose tick is a numba kernel ``kernel(obs, gains, state, out)`` (module docstring).

    Subclasses set ``kernel = staticmethod(their_kernel)`` and ``state_size``, and implement
    :meth:`gain_vector`.
    """

    kernel: Any = None
    state_size: int = 0

    def __init__(self) -> None:
        self.state = np.zeros(self.state_size)

    @abstractmethod
    def gain_vector(self) -> np.ndarray:
        """The gains packed in the layout the kernel reads (the law module's ``G_*`` slots)."""

    def reset(self) -> None:
        """Zero the kernel's state (integrators)."""
        self.state = np.zeros(self.state_size)

    def step(self, obs: np.ndarray) -> np.ndarray:
        """Run the kernel once on an observation vector; returns the (N_OUT,) output vector."""
        out = np.full(N_OUT, np.nan)
        self.kernel(np.ascontiguousarray(obs, dtype=float), self.gain_vector(), self.state, out)
        return out

    def __call__(self, obs: Observation) -> np.ndarray:
        """(3,) motor torques (N m): the kernel run on ``obs``."""
        return self.step(observation_to_vector(obs))[OUT_TAU : OUT_TAU + 3].copy()

    def compute(
        self,
        e: npt.ArrayLike,
        e_dot: npt.ArrayLike,
        theta_dot: npt.ArrayLike,
        theta_r_ddot: npt.ArrayLike,
        terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
        dt: float,
    ) -> ControlOutput:
        """The law at a state given by errors e (rad), e_dot (rad/s), rates (rad/s), command
        accelerations (rad/s^2), model terms (M_J, C_J, G_J) or None, period dt (s)."""
        obs = observation_vector(np.asarray(e, float), np.asarray(e_dot, float),
                                 np.asarray(theta_dot, float), np.asarray(theta_r_ddot, float),
                                 terms, dt)  # fmt: skip
        out = self.step(obs)
        return ControlOutput(out[OUT_TAU : OUT_TAU + 3].copy(), out[OUT_S : OUT_S + 3].copy(),
                             out[OUT_EPS : OUT_EPS + 3].copy())  # fmt: skip


class NumbaLaw(CompiledLaw):
    """A user's compiled law: any ``@njit`` kernel with the signature of the module docstring.

    Args:
        kernel: the numba dispatcher ``kernel(obs, gains, state, out)``.
        gains: the flat gain vector the kernel reads (units the kernel's).
        state_size: length of the kernel's state vector (zeroed at reset).
        uses_model: whether the kernel reads M_J, C_J, G_J (else those slots are NaN).
        name: the law's name in messages and outputs.
    """

    def __init__(
        self,
        kernel: Any,
        gains: npt.ArrayLike = (),
        state_size: int = 0,
        uses_model: bool = False,
        name: str = "",
    ) -> None:
        self.kernel = kernel
        self.state_size = int(state_size)
        self.uses_model = bool(uses_model)
        self.name = name or getattr(kernel, "__name__", "numba_law")
        self._gains = np.array(gains, dtype=float).reshape(-1)
        super().__init__()

    def gain_vector(self) -> np.ndarray:  # noqa: D102
        return self._gains


def observation_to_vector(obs: Observation) -> np.ndarray:
    """The observation vector (slots ``O_*``) of an Observation; NaN model slots if absent."""
    v = np.full(N_OBS, np.nan)
    v[O_T], v[O_DT] = obs.t, obs.dt
    for slot, x in ((O_THETA, obs.theta), (O_THETA_DOT, obs.theta_dot), (O_THETA_R, obs.theta_r),
                    (O_THETA_R_DOT, obs.theta_r_dot), (O_THETA_R_DDOT, obs.theta_r_ddot),
                    (O_E, obs.e), (O_E_DOT, obs.e_dot)):  # fmt: skip
        v[slot : slot + 3] = x
    if obs.M_J is not None and obs.C_J is not None and obs.G_J is not None:
        v[O_M_J : O_M_J + 9] = np.ravel(obs.M_J)
        v[O_C_J : O_C_J + 9] = np.ravel(obs.C_J)
        v[O_G_J : O_G_J + 3] = obs.G_J
    return v


@njit(**JIT)
def model_torque(obs: np.ndarray, acc: np.ndarray, tau_out: np.ndarray) -> None:
    """tau = M_J acc + C_J theta_dot + G_J (N m) from the model slots of ``obs``.

    The inverse-dynamics step every model-based law ends with (eq. 48's outer form):

    .. math:: \\tau = M_J a + C_J \\dot\\theta + G_J
    """
    m, c, g, td = O_M_J, O_C_J, O_G_J, O_THETA_DOT
    for i in range(3):
        tau_out[i] = (
            obs[m + 3 * i] * acc[0] + obs[m + 3 * i + 1] * acc[1] + obs[m + 3 * i + 2] * acc[2]
            + obs[c + 3 * i] * obs[td] + obs[c + 3 * i + 1] * obs[td + 1]
            + obs[c + 3 * i + 2] * obs[td + 2]
            + obs[g + i]
        )  # fmt: skip
