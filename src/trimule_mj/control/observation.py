"""What a law sees at one tick (the observation vector) and what it returns (the output vector).

Both are flat float64 arrays with named slots, as ``model/compiled.py``'s ``P_*`` are: a
compiled law reads ``obs[O_E + i]`` and writes ``out[OUT_TAU + i]``, a Python law gets the same
numbers as an :class:`Observation` of named (3,) arrays. Everything is in motor-angle
coordinates of the three active motors (theta_i = 2 pi q_i / p): rad, rad/s, rad/s^2, N m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

O_T = 0
"""Time of the tick (s)."""
O_DT = 1
"""Control period (s)."""
O_THETA = 2
"""3 entries: encoder angles theta (rad)."""
O_THETA_DOT = 5
"""3 entries: encoder rates theta_dot (rad/s)."""
O_THETA_R = 8
"""3 entries: reference theta_r (rad)."""
O_THETA_R_DOT = 11
"""3 entries: reference rate (rad/s)."""
O_THETA_R_DDOT = 14
"""3 entries: reference acceleration (rad/s^2)."""
O_E = 17
"""3 entries: e = theta - theta_r (rad), eq. (43)."""
O_E_DOT = 20
"""3 entries: e_dot = theta_dot - theta_r_dot (rad/s)."""
O_M_J = 23
"""9 entries, row-major: M_J (kg m^2) of the analytic model; NaN for a law without a model."""
O_C_J = 32
"""9 entries, row-major: C_J (kg m^2/s); NaN for a law without a model."""
O_G_J = 41
"""3 entries: G_J (N m); NaN for a law without a model."""
N_OBS = 44
"""Length of the observation vector."""

OUT_TAU = 0
"""3 entries: the law's motor torques (N m), before the package saturates them."""
OUT_S = 3
"""3 entries: the sliding variable (rad/s) for the trace; NaN (left as given) if none."""
OUT_EPS = 6
"""3 entries: the switching gain in use (rad/s^2) for the trace; NaN (left as given) if none."""
N_OUT = 9
"""Length of the output vector."""


@dataclass(frozen=True)
class Observation:
    """One tick as a Python law sees it: named (3,) views into the observation vector.

    Attributes:
        t: time (s); dt: control period (s).
        theta, theta_dot: encoder angles (rad) and rates (rad/s) of the three motors.
        theta_r, theta_r_dot, theta_r_ddot: the reference (rad, rad/s, rad/s^2).
        e, e_dot: theta - theta_r (rad), theta_dot - theta_r_dot (rad/s).
        M_J, C_J, G_J: the analytic model at the encoder state ((3, 3) kg m^2, (3, 3)
            kg m^2/s, (3,) N m), or None unless the law declares ``uses_model = True``.
    """

    t: float
    dt: float
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_r: np.ndarray
    theta_r_dot: np.ndarray
    theta_r_ddot: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    M_J: np.ndarray | None = None
    C_J: np.ndarray | None = None
    G_J: np.ndarray | None = None

    @classmethod
    def from_vector(cls, obs: np.ndarray, with_model: bool) -> Observation:
        """Read-only copies of the slots of ``obs`` (a law cannot write into the plant's side)."""
        v = np.array(obs, dtype=float)
        v.setflags(write=False)
        model = (
            (v[O_M_J : O_M_J + 9].reshape(3, 3), v[O_C_J : O_C_J + 9].reshape(3, 3),
             v[O_G_J : O_G_J + 3])
            if with_model
            else (None, None, None)
        )  # fmt: skip
        return cls(float(v[O_T]), float(v[O_DT]), v[O_THETA : O_THETA + 3],
                   v[O_THETA_DOT : O_THETA_DOT + 3], v[O_THETA_R : O_THETA_R + 3],
                   v[O_THETA_R_DOT : O_THETA_R_DOT + 3], v[O_THETA_R_DDOT : O_THETA_R_DDOT + 3],
                   v[O_E : O_E + 3], v[O_E_DOT : O_E_DOT + 3], *model)  # fmt: skip


def observation_vector(
    e: np.ndarray,
    e_dot: np.ndarray,
    theta_dot: np.ndarray,
    theta_r_ddot: np.ndarray,
    terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    dt: float = 1e-3,
    t: float = 0.0,
    theta_r: np.ndarray | None = None,
) -> np.ndarray:
    """An observation vector from a state given by errors (for tests and worked examples).

    theta_r defaults to zero (then theta = e); theta_r_dot is theta_dot - e_dot. Units as the
    slots above.
    """
    obs = np.full(N_OBS, np.nan)
    ref = np.zeros(3) if theta_r is None else np.asarray(theta_r, dtype=float)
    obs[O_T], obs[O_DT] = t, dt
    obs[O_THETA_R : O_THETA_R + 3] = ref
    obs[O_E : O_E + 3] = e
    obs[O_E_DOT : O_E_DOT + 3] = e_dot
    obs[O_THETA : O_THETA + 3] = ref + np.asarray(e, dtype=float)
    obs[O_THETA_DOT : O_THETA_DOT + 3] = theta_dot
    obs[O_THETA_R_DOT : O_THETA_R_DOT + 3] = np.asarray(theta_dot) - np.asarray(e_dot)
    obs[O_THETA_R_DDOT : O_THETA_R_DDOT + 3] = theta_r_ddot
    if terms is not None:
        obs[O_M_J : O_M_J + 9] = np.ravel(terms[0])
        obs[O_C_J : O_C_J + 9] = np.ravel(terms[1])
        obs[O_G_J : O_G_J + 3] = terms[2]
    return obs
