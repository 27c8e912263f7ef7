"""An identified model in use: ``identified.toml`` (``trimule identify``) read back as the
parameters of the laws' analytic model and the screws' friction.

The file holds base parameters beta (docs/identification.md), which fix the torque but not
every standard parameter: beta = pi_b + K pi_d. The model's parameters are taken as the
nominal robot's with the base columns moved so that its base parameters are the identified
ones, pi_b = beta_identified - K pi_d,nominal (the dropped columns keep their nominal values,
which Y cannot see): the analytic model with them gives Y_b beta_identified, the identified
torque, at every state (``tests/test_identified.py``). The friction (FC, FV, OFF per screw
motor) is the identified base parameters' own.

Bad files are an :class:`~trimule_mj.errors.InputError` naming the file and the problem: not
found or not TOML; identified for another robot (its ``parameters_sha256``) or another plant
layout (its ``base_columns``); a base parameter missing or not finite; a mass or the rotor
inertia negative, a friction coefficient whose motor's friction would fall below zero by more
than the fit's residual (:func:`_friction_floor`). Units: each parameter's
(:data:`~trimule_mj.model.regressor.PARAMETER_UNITS`).
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.parameters import RATE_LIMITS, TRIMULE, TriMuleParameters
from trimule_mj.tomlfile import read_toml

if TYPE_CHECKING:
    from trimule_mj.model.regressor import BaseParameters

IDENTIFIED_FILE = "identified.toml"
"""The identified parameters' file ``trimule identify`` writes in ``--out``."""

IDENTIFIED_VARIANT = "exact"
"""The regressor variant identified: the plant is rigid-body dynamics, the exact variant."""

WRIST_MOTION = True
"""The regressor identified holds what the wrist's own motion loads the screws with
(:mod:`trimule_mj.model.wrist_motion`): the excitation turns the wrist by 48 and 24 deg, and
without these columns that load (0.10-0.29 % of the peak torque on the ideal drive's closed
loop) is a systematic error the weakly excited parameters absorb many times over."""

NONNEGATIVE = ("rotor.Ia",)
"""Base parameters besides the masses (names ending in ".M") that cannot be negative."""


def _friction_floor(data: dict[str, object]) -> np.ndarray:
    """Per screw motor the most negative friction torque (N m) an identified file may
    predict: minus its residual standard deviation (``[processing] sigma_motor_N_m``, what
    the fit cannot resolve; zero if the file has none). A drive without friction identifies
    FC and FV about zero, a little below it too (ideal drive: FC2 = -8.7e-6 N m against a
    residual of 1.2e-5 N m)."""
    processing = data.get("processing")
    sigma = processing.get("sigma_motor_N_m") if isinstance(processing, dict) else None
    if isinstance(sigma, list) and len(sigma) == 3 and all(isinstance(x, float) for x in sigma):
        return -np.abs(np.asarray(sigma, dtype=float))
    return np.zeros(3)


def parameters_digest(params: TriMuleParameters = TRIMULE) -> str:
    """A digest (SHA-256, hex) of the robot's parameters: which robot an identified file
    belongs to (its geometry, inertia and drives, as :mod:`trimule_mj.parameters` states
    them)."""
    import hashlib

    return hashlib.sha256(repr(params).encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def identified_base() -> BaseParameters:
    """The base parameters identification estimates and an identified file holds: the exact
    variant's regressor with the wrist's own motion (:mod:`trimule_mj.model.wrist_motion`),
    from 400 seeded states (docs/identification.md)."""
    from trimule_mj.model.regressor import nominal_base  # the regressor only when identifying

    return nominal_base(IDENTIFIED_VARIANT, wrist_motion=WRIST_MOTION)


@dataclass(frozen=True)
class IdentifiedModel:
    """An identified model ready for the laws.

    Attributes:
        params: the robot whose analytic model is the identified one (geometry nominal).
        friction: (3, 3) rows (FC N m, FV N m s/rad, OFF N m) per screw motor.
        source: the file it was read from.
        plant, drive: what it was identified on.
    """

    params: TriMuleParameters
    friction: np.ndarray
    source: str
    plant: str
    drive: str

    def friction_ff(self) -> tuple[tuple[float, float], ...]:
        """(FC, FV) per screw motor, as :class:`~trimule_mj.sim.spec.RunSpec` takes it."""
        return tuple((float(fc), float(fv)) for fc, fv, _ in self.friction)


def load_identified(path: str | os.PathLike[str]) -> IdentifiedModel:
    """Read ``identified.toml`` (or a folder holding it) as an :class:`IdentifiedModel`.

    Raises:
        InputError: the file's problem, named (module docstring).
    """
    from trimule_mj.model.regressor import N_MOTORS, N_RIGID, model_parameters
    from trimule_mj.model.regressor import standard_parameters as standard

    file = Path(path)
    if file.is_dir():
        file = file / IDENTIFIED_FILE
    where = f"model file {str(file)!r}"
    data = read_toml(file, "model file")
    digest = parameters_digest()
    if data.get("robot") != "TriMule" or data.get("parameters_sha256") != digest:
        raise InputError(
            f"{where}: identified for another robot (robot {data.get('robot')!r}, "
            f"parameters_sha256 {data.get('parameters_sha256')!r}; this one's is {digest!r})"
        )
    base = identified_base()
    columns = data.get("base_columns")
    if columns != list(base.names):
        raise InputError(
            f"{where}: its base parameters {columns!r} are not this plant layout's "
            f"{list(base.names)!r}"
        )
    values: dict[str, object] = {}
    for entry in data.get("parameter", []):
        if isinstance(entry, dict) and isinstance(entry.get("name"), str):
            values[entry["name"]] = entry.get("value")
    beta = np.empty(base.rank)
    for k, name in enumerate(base.names):
        value = values.get(name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{where}: base parameter {name!r} is missing")
        if not math.isfinite(value):
            raise InputError(f"{where}: base parameter {name!r} = {value!r} is not finite")
        if (name.endswith(".M") or name in NONNEGATIVE) and value < 0.0:
            raise InputError(f"{where}: base parameter {name!r} = {value!r} is negative")
        beta[k] = float(value)
    named = {name: float(b) for name, b in zip(base.names, beta, strict=True)}
    floor = _friction_floor(data)
    speed = RATE_LIMITS.joint_vectors(TRIMULE)[0]
    for i in range(N_MOTORS):
        fc, fv = named[f"FC{i + 1}"], named[f"FV{i + 1}"]
        for name, value, lowest in ((f"FC{i + 1}", fc, fc), (f"FV{i + 1}", fv, fc + fv * speed[i])):
            if value < 0.0 and lowest < floor[i]:
                raise InputError(
                    f"{where}: base parameter {name!r} = {value!r} is negative (motor "
                    f"{i + 1}'s friction below zero by more than the fit's "
                    f"{-floor[i]:.3g} N m)"
                )
    nominal = standard(TRIMULE)
    pi = nominal.copy()
    pi[base.base] = beta - base.K @ nominal[base.dropped]
    try:
        params = model_parameters(pi, TRIMULE)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    return IdentifiedModel(
        params=params,
        friction=pi[N_RIGID:].reshape(N_MOTORS, 3),
        source=str(file),
        plant=str(data.get("plant", "")),
        drive=str(data.get("drive", "")),
    )


def model_fields(
    model: IdentifiedModel | str | os.PathLike[str] | None, friction_ff: bool = False
) -> dict[str, object]:
    """:class:`~trimule_mj.sim.spec.RunSpec`'s ``model`` and ``friction_ff`` for an
    identified model (a file, a folder holding one, or an :class:`IdentifiedModel`; None:
    the nominal model) and whether its friction is fed forward.

    Raises:
        InputError: a bad model file, or ``friction_ff`` without a model.
    """
    if model is None:
        if friction_ff:
            raise InputError("friction feedforward needs an identified model (--model FILE)")
        return {"model": None, "friction_ff": None}
    m = model if isinstance(model, IdentifiedModel) else load_identified(model)
    return {"model": m.params, "friction_ff": m.friction_ff() if friction_ff else None}
