"""What a law sees at one tick (the observation) and what it returns (the output).

Both are flat float64 vectors declared once, as :class:`~trimule_mj.layout.Layout` s: a
compiled law reads ``obs[O.e + i]`` or ``obs[O.M_J + 3 * i + j]`` and writes
``out[OUT.tau + i]`` (``O`` and ``OUT`` are the layouts' offsets); a Python law gets the same
numbers as an :class:`Observation` of named arrays. Everything is in motor-angle coordinates
of the three active motors (theta_i = 2 pi q_i / p): rad, rad/s, rad/s^2, N m.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from trimule_mj.layout import Layout, slot

OBS = Layout(
    "obs",
    [
        slot("t", (), "s", "time of the tick"),
        slot("dt", (), "s", "control period"),
        slot("theta", 3, "rad", "encoder angles theta"),
        slot("theta_dot", 3, "rad/s", "encoder rates theta_dot"),
        slot("theta_r", 3, "rad", "reference theta_r"),
        slot("theta_r_dot", 3, "rad/s", "reference rate"),
        slot("theta_r_ddot", 3, "rad/s^2", "reference acceleration"),
        slot("e", 3, "rad", "e = theta - theta_r, eq. (43)"),
        slot("e_dot", 3, "rad/s", "e_dot = theta_dot - theta_r_dot"),
        slot("M_J", (3, 3), "kg m^2", "the analytic model's M_J (row-major); NaN without a model"),
        slot("C_J", (3, 3), "kg m^2/s", "the analytic model's C_J; NaN without a model"),
        slot("G_J", 3, "N m", "the analytic model's G_J; NaN without a model"),
    ],
)
"""The observation vector of one tick."""
O = OBS.at  # noqa: E741 - short, as the kernels read it: obs[O.e + i]
"""Offsets of the observation's slots (``O.e``, ``O.M_J``, ...), for compiled code."""
N_OBS = OBS.size
"""Length of the observation vector."""
MODEL_SLOTS = ("M_J", "C_J", "G_J")
"""The slots a law sees only when it declares ``uses_model = True``."""

OUTPUT = Layout(
    "out",
    [
        slot("tau", 3, "N m", "the law's motor torques, before the package saturates them"),
        slot("s", 3, "rad/s", "the sliding variable, for the trace; NaN (as given) if none"),
        slot("epsilon", 3, "rad/s^2", "the switching gain in use, for the trace; NaN if none"),
        slot("omega_cmd", 3, "rad/s", "a velocity law's velocity command; NaN (as given) if none"),
        slot("tau_ff", 3, "N m", "a velocity law's torque feedforward; NaN (as given) if none"),
    ],
)
"""The output vector of one tick."""
OUT = OUTPUT.at
"""Offsets of the output's slots (``OUT.tau``, ``OUT.s``, ``OUT.epsilon``)."""
N_OUT = OUTPUT.size
"""Length of the output vector."""


class ModelNotDeclared(AttributeError):
    """A law read M_J, C_J or G_J without declaring ``uses_model = True``."""


@dataclass(frozen=True, repr=False, eq=False)
class Observation:
    """One tick as a Python law sees it: named read-only arrays of the observation's slots.

    Attributes:
        t: time (s); dt: control period (s).
        theta, theta_dot: encoder angles (rad) and rates (rad/s) of the three motors.
        theta_r, theta_r_dot, theta_r_ddot: the reference (rad, rad/s, rad/s^2).
        e, e_dot: theta - theta_r (rad), theta_dot - theta_r_dot (rad/s).
        M_J, C_J, G_J: the analytic model at the encoder state ((3, 3) kg m^2, (3, 3)
            kg m^2/s, (3,) N m). Only a law that declares ``uses_model = True`` gets them;
            in the observation of any other, reading one raises :class:`ModelNotDeclared`
            saying so (an AttributeError: ``getattr(obs, "M_J", None)`` is None).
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

    def __repr__(self) -> str:
        shown = ", ".join(
            f"{f.name}={object.__getattribute__(self, f.name)!r}" for f in fields(self)
        )
        return f"Observation({shown})"

    @classmethod
    def from_vector(cls, obs: np.ndarray, with_model: bool) -> Observation:
        """Read-only copies of the slots of ``obs`` (a law cannot write into the plant's side).

        Called at every tick of a Python law: the slots' spans are looked up once
        (:data:`_SPANS`), not per call."""
        v = np.array(obs, dtype=float)
        v.setflags(write=False)
        values: list[object] = []  # in field order, which is the slots' (a test holds it)
        for _, span, shape in _SPANS if with_model else _SPANS_WITHOUT_MODEL:
            if not shape:
                values.append(float(v[span.start]))
            else:
                values.append(v[span] if len(shape) == 1 else v[span].reshape(shape))
        made = cls if with_model else _WithoutModel
        return made(*values)  # type: ignore[arg-type]

    def to_vector(self) -> np.ndarray:
        """The observation vector of this Observation; NaN model slots if absent."""
        given = {f.name: object.__getattribute__(self, f.name) for f in fields(self)}
        if any(given[name] is None for name in MODEL_SLOTS):
            given = {k: v for k, v in given.items() if k not in MODEL_SLOTS}
        return OBS.pack(given, fill=np.nan)


_SPANS = tuple((s.name, OBS.span(s.name), s.shape) for s in OBS)
"""(name, span, shape) of every observation slot, in order."""
_SPANS_WITHOUT_MODEL = tuple(x for x in _SPANS if x[0] not in MODEL_SLOTS)


class _WithoutModel(Observation):
    """The observation of a law without ``uses_model``: reading M_J, C_J or G_J says to
    declare it (only this class pays for the check on every attribute read)."""

    def __getattribute__(self, name: str) -> object:
        value = object.__getattribute__(self, name)
        if value is None and name in MODEL_SLOTS:
            raise ModelNotDeclared(
                f"obs.{name} is given only to a law that declares uses_model = True "
                "(set uses_model = True on the law to read M_J, C_J and G_J)"
            )
        return value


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
    slots of :data:`OBS`.
    """
    ref = np.zeros(3) if theta_r is None else np.asarray(theta_r, dtype=float)
    e, theta_dot = np.asarray(e, dtype=float), np.asarray(theta_dot, dtype=float)
    values = {
        "t": t,
        "dt": dt,
        "theta": ref + e,
        "theta_dot": theta_dot,
        "theta_r": ref,
        "theta_r_dot": theta_dot - np.asarray(e_dot, dtype=float),
        "theta_r_ddot": theta_r_ddot,
        "e": e,
        "e_dot": e_dot,
    }
    if terms is not None:
        values.update(zip(MODEL_SLOTS, terms, strict=True))
    return OBS.pack(values, fill=np.nan)
