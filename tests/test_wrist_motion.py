"""The wrist's own motion in the screw torques (trimule_mj.model.wrist_motion) against the
plant's closed-chain inverse dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from trimule_mj.model.regressor import (
    PARAMETER_NAMES,
    random_states,
    regressor,
    standard_parameters,
)
from trimule_mj.model.wrist_motion import WRIST_COLUMNS
from trimule_mj.parameters import TRIMULE
from trimule_mj.plant.robot import load_robot
from trimule_mj.sim.torque_check import plant_torques


def test_eq_40_plus_the_wrist_motion_is_the_plants_inverse_dynamics() -> None:
    """At random states with the wrist turning, eq. (40) misses by about 0.5 % of the peak
    torque; with the wrist's motion it is MuJoCo's closed-chain inverse dynamics to
    round-off."""
    theta, rate, accel = random_states(20, 3)
    plant = plant_torques(load_robot(), theta, rate, accel)
    pi = standard_parameters(TRIMULE)
    lumped = regressor(theta, rate, accel) @ pi
    full = regressor(theta, rate, accel, wrist_motion=True) @ pi
    peak = np.max(np.abs(plant))
    assert np.max(np.abs(plant - lumped)) > 1e-3 * peak
    assert np.max(np.abs(plant - full)) < 1e-12 * peak


def test_it_is_zero_with_the_wrist_still_and_only_in_its_columns() -> None:
    theta, rate, accel = random_states(10, 4)
    rate[:, 3:] = 0.0
    accel[:, 3:] = 0.0
    np.testing.assert_array_equal(
        regressor(theta, rate, accel, wrist_motion=True), regressor(theta, rate, accel)
    )
    theta, rate, accel = random_states(10, 5)
    diff = regressor(theta, rate, accel, wrist_motion=True) - regressor(theta, rate, accel)
    touched = {PARAMETER_NAMES[j] for j in np.flatnonzero(np.any(diff != 0.0, axis=(0, 1)))}
    assert touched == set(WRIST_COLUMNS)


def test_the_paper_variant_has_no_wrist_motion() -> None:
    theta, rate, accel = random_states(2, 6)
    with pytest.raises(ValueError, match="exact variant"):
        regressor(theta, rate, accel, "paper", wrist_motion=True)
