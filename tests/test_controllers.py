"""Control laws against hand-worked examples, eq. (52)'s limits, and gain-file validation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.control import MSMC, PID, SMC, bundled_gains_path, load_gains

TERMS = (np.diag([2.0, 3.0, 4.0]), 0.5 * np.eye(3), np.array([0.1, 0.2, 0.3]))
E = np.array([0.1, -0.2, 0.0])
E_DOT = np.array([0.05, 0.1, -0.3])
THETA_DOT = np.array([1.0, 2.0, 3.0])
REF_DDOT = np.array([1.0, 0.0, 0.0])


def test_smc_law_by_hand() -> None:
    law = SMC(C=[2.0] * 3, k=[3.0] * 3, epsilon=[1.0] * 3)
    out = law.compute(E, E_DOT, THETA_DOT, REF_DDOT, TERMS, 1e-3)
    # s = 2 e + e_dot = (0.25, -0.3, -0.3); sgn(s) = (1, -1, -1)
    # accel = ref_ddot - eps sgn(s) - k s - C e_dot = (-0.85, 1.7, 2.5)
    # tau = diag(2, 3, 4) accel + 0.5 theta_dot + G = (-1.1, 6.3, 11.8)
    np.testing.assert_allclose(out.s, [0.25, -0.3, -0.3], rtol=1e-15)
    np.testing.assert_allclose(out.tau, [-1.1, 6.3, 11.8], rtol=1e-14)
    np.testing.assert_allclose(out.epsilon, [1.0, 1.0, 1.0])


def test_msmc_law_by_hand() -> None:
    law = MSMC(C=[2.0] * 3, k=[3.0] * 3, h=[10.0] * 3, delta=[2.0] * 3)
    out = law.compute(E, E_DOT, THETA_DOT, REF_DDOT, TERMS, 1e-3)
    # eps_i = 10 |e_i| / (1 + |e_i|) exp(-2 |s_i|)
    eps = [10 * 0.1 / 1.1 * math.exp(-0.5), 10 * 0.2 / 1.2 * math.exp(-0.6), 0.0]
    np.testing.assert_allclose(out.epsilon, eps, rtol=1e-14)
    accel = REF_DDOT - np.array(eps) * [1, -1, -1] - 3 * out.s - 2 * E_DOT
    np.testing.assert_allclose(out.tau, TERMS[0] @ accel + 0.5 * THETA_DOT + TERMS[2], rtol=1e-14)


def test_msmc_epsilon_limits_of_eq52() -> None:
    law = MSMC(C=[1.0] * 3, k=[1.0] * 3, h=[7.0, 8.0, 9.0], delta=[0.5, 1.0, 2.0])
    e = np.array([0.3, -0.02, 1.5])
    far = law.epsilon(e, np.full(3, 1e3))
    assert np.all(far < 1e-200)  # |s| -> infinity: epsilon -> 0, reaching is exponential
    near = law.epsilon(e, np.full(3, 1e-12))
    np.testing.assert_allclose(
        near, np.array([7.0, 8.0, 9.0]) * np.abs(e) / (1 + np.abs(e)), rtol=1e-11
    )
    assert np.all(np.diff([law.epsilon(e, np.full(3, s))[0] for s in (0, 0.1, 1, 10)]) < 0)
    np.testing.assert_array_equal(law.epsilon(np.zeros(3), np.zeros(3)), 0.0)


def test_pid_law_by_hand_with_clamped_integrator() -> None:
    law = PID(kp=[2.0] * 3, ki=[10.0] * 3, kd=[0.5] * 3, integral_limit_Nm=1.0)
    out = law.compute(E, E_DOT, THETA_DOT, REF_DDOT, None, 0.01)
    # integral = e dt = (0.001, -0.002, 0); tau = -(2 e + 10 integral + 0.5 e_dot)
    np.testing.assert_allclose(out.tau, -(2 * E + 10 * E * 0.01 + 0.5 * E_DOT), rtol=1e-14)
    assert np.all(np.isnan(out.s)) and np.all(np.isnan(out.epsilon))
    for _ in range(10000):
        law.compute(E, np.zeros(3), THETA_DOT, REF_DDOT, None, 0.01)
    np.testing.assert_allclose(law.ki * law.integral, [1.0, -1.0, 0.0], rtol=1e-14)
    law.reset()
    assert np.all(law.integral == 0)


def test_bundled_gain_files_load_and_share_c_and_k() -> None:
    sets = {c: load_gains(bundled_gains_path(c), c) for c in ("pid", "smc", "msmc")}
    np.testing.assert_array_equal(sets["smc"].active["C"], sets["msmc"].active["C"])
    np.testing.assert_array_equal(sets["smc"].active["k"], sets["msmc"].active["k"])
    for c in ("smc", "msmc"):  # the wrist's PID is the same under every controller
        for key in ("kp", "ki", "kd"):
            np.testing.assert_array_equal(sets[c].wrist[key], sets["pid"].wrist[key])


GOOD = """version = 1
controller = "smc"
[active]
C = [1.0, 1.0, 1.0]
k = [2.0, 2.0, 2.0]
epsilon = [3.0, 3.0, 3.0]
[wrist]
kp = [1.0, 1.0]
ki = [0.0, 0.0]
kd = [1.0, 1.0]
integral_limit_Nm = 5.0
"""


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("k = [2.0, 2.0, 2.0]\n", ""), r"missing key active\.k"),
        (
            ("k = [2.0, 2.0, 2.0]", "k = [2.0, -2.0, 2.0]"),
            r"active\.k = \[2\.0, -2\.0, 2\.0\]: expected 3 positive numbers",
        ),
        (
            ("C = [1.0, 1.0, 1.0]", "C = [1.0, 0.0, 1.0]"),
            r"active\.C = \[1\.0, 0\.0, 1\.0\]: expected 3 positive numbers",
        ),
        (
            ("epsilon = [3.0, 3.0, 3.0]", "epsilon = [3.0, 3.0]"),
            r"active\.epsilon = \[3\.0, 3\.0\]: expected a list of 3 finite numbers",
        ),
        (
            ("ki = [0.0, 0.0]", "ki = [0.0, -1.0]"),
            r"wrist\.ki = \[0\.0, -1\.0\]: expected 2 non-negative numbers",
        ),
        (
            ("kd = [1.0, 1.0]", 'kd = [1.0, "x"]'),
            r"wrist\.kd = \[1\.0, 'x'\]: expected a list of 2 finite numbers",
        ),
        (("epsilon", "epsilom"), r"unknown key active\.epsilom \(= \[3\.0, 3\.0, 3\.0\]\)"),
        (("version = 1", "version = 2"), r"version = 2: expected 1 \(not supported\)"),
        (('controller = "smc"', 'controller = "lqr"'), r"controller = 'lqr': expected one of"),
        (("[active]", "[active"), r"not valid TOML"),
    ],
)
def test_bad_gain_files_name_the_key_and_value(tmp_path: Path, edit, message: str) -> None:
    path = tmp_path / "gains.toml"
    path.write_text(GOOD.replace(*edit, 1))
    with pytest.raises(tm.InputError, match=message):
        load_gains(path)


def test_gain_file_for_another_controller_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "gains.toml"
    path.write_text(GOOD)
    assert load_gains(path, "smc").controller == "smc"
    with pytest.raises(tm.InputError, match=r"controller = 'smc' but 'msmc' was asked for"):
        load_gains(path, "msmc")
    with pytest.raises(tm.InputError, match="gain file not found"):
        load_gains(tmp_path / "missing.toml")


@pytest.mark.parametrize("gain_set", ["ideal", "servo"])
def test_bundled_gain_files_are_the_documented_design(robot: tm.Robot, gain_set: str) -> None:
    from trimule_mj.control.design import GAIN_SETS, gain_files, identified_inertias, law_bandwidth
    from trimule_mj.control.registry import REGISTRY, gain_set_dir

    for name, text in gain_files(robot, gain_set).items():
        assert (gain_set_dir(gain_set) / f"{name}.toml").read_text() == text, (
            f"{name}.toml of the {gain_set} set drifted; run python -m trimule_mj.control.design"
        )
    # The PID's triple pole: I s^3 + kd s^2 + kp s + ki = I (s + w)^3 on each drive, motors
    # at the PID's bandwidth in the set and wrist at the set's; the sliding laws' C = k at
    # theirs (the ideal set: one for all; the servo set: each law's acceptance search).
    pid = load_gains(bundled_gains_path("pid", gain_set))
    inertia = identified_inertias(robot)
    for i in range(5):
        g = pid.active if i < 3 else pid.wrist
        j = i if i < 3 else i - 3
        w = law_bandwidth("pid", gain_set) if i < 3 else GAIN_SETS[gain_set]
        poly = [inertia[i], g["kd"][j], g["kp"][j], g["ki"][j]]
        np.testing.assert_allclose(np.roots(poly), -w, rtol=1e-4)
    for name in REGISTRY:
        gains = load_gains(bundled_gains_path(name, gain_set))
        if "C" in gains.active:
            w = law_bandwidth(name, gain_set)
            assert gains.active["C"].tolist() == gains.active["k"].tolist() == [w] * 3, name
        if gain_set == "ideal":
            assert law_bandwidth(name, gain_set) == GAIN_SETS["ideal"]


def test_a_servo_run_takes_the_servo_gain_set_unless_given_gains() -> None:
    from trimule_mj.control import bundled_gains
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.spec import RunSpec, resolve_gains

    servo = load_drive("servo")
    assert resolve_gains(RunSpec("smc", drive=servo)).source == str(
        bundled_gains_path("smc", "servo")
    )
    assert resolve_gains(RunSpec("smc")).source == str(bundled_gains_path("smc"))
    ideal = bundled_gains("smc")
    assert resolve_gains(RunSpec("smc", gains=ideal, drive=servo)) is ideal
    assert bundled_gains("smc", "servo").active["C"].tolist() != ideal.active["C"].tolist()


def test_computed_torque_by_hand() -> None:
    from trimule_mj.control import ComputedTorque

    law = ComputedTorque(kp=[4.0] * 3, kd=[3.0] * 3)
    out = law.compute(E, E_DOT, THETA_DOT, REF_DDOT, TERMS, 1e-3)
    # accel = ref_ddot - 3 e_dot - 4 e = (1 - 0.15 - 0.4, -0.3 + 0.8, 0.9) = (0.45, 0.5, 0.9)
    # tau = diag(2, 3, 4) accel + 0.5 theta_dot + G = (0.9 + 0.5 + 0.1, 1.5 + 1.0 + 0.2,
    #       3.6 + 1.5 + 0.3) = (1.5, 2.7, 5.4)
    np.testing.assert_allclose(out.tau, [1.5, 2.7, 5.4], rtol=1e-14)
    assert np.all(np.isnan(out.s)) and np.all(np.isnan(out.epsilon))


def test_boundary_layer_smc_by_hand() -> None:
    from trimule_mj.control import BoundaryLayerSMC

    law = BoundaryLayerSMC(C=[2.0] * 3, k=[3.0] * 3, epsilon=[1.0] * 3, phi=[0.5, 0.5, 0.2])
    out = law.compute(E, E_DOT, THETA_DOT, REF_DDOT, TERMS, 1e-3)
    # s = (0.25, -0.3, -0.3); sat(s / phi) = (0.5, -0.6, -1): inside, inside, outside the layer
    # accel = ref_ddot - sat - 3 s - 2 e_dot = (1 - 0.5 - 0.75 - 0.1, 0.6 + 0.9 - 0.2,
    #         1 + 0.9 + 0.6) = (-0.35, 1.3, 2.5)
    # tau = (-0.7 + 0.5 + 0.1, 3.9 + 1.0 + 0.2, 10 + 1.5 + 0.3) = (-0.1, 5.1, 11.8)
    np.testing.assert_allclose(out.s, [0.25, -0.3, -0.3], rtol=1e-15)
    np.testing.assert_allclose(out.tau, [-0.1, 5.1, 11.8], rtol=1e-13)
    np.testing.assert_allclose(out.epsilon, [1.0, 1.0, 1.0])


def test_super_twisting_smc_by_hand_over_two_ticks() -> None:
    from trimule_mj.control import SuperTwistingSMC

    law = SuperTwistingSMC(C=[2.0] * 3, k=[3.0] * 3, k1=[2.0] * 3, k2=[100.0] * 3)
    e, e_dot = np.array([0.1, -0.2, 0.0]), np.array([0.05, 0.39, -0.04])
    out = law.compute(e, e_dot, THETA_DOT, REF_DDOT, TERMS, 0.01)
    # s = 2 e + e_dot = (0.25, -0.01, -0.04); sqrt|s| = (0.5, 0.1, 0.2); z = 0 at first
    # v = -2 sqrt|s| sgn(s) + z = (-1, 0.2, 0.4)
    # accel = ref_ddot + v - 3 s - 2 e_dot = (1 - 1 - 0.75 - 0.1, 0.2 + 0.03 - 0.78,
    #         0.4 + 0.12 + 0.08) = (-0.85, -0.55, 0.6)
    # tau = (-1.7 + 0.5 + 0.1, -1.65 + 1.0 + 0.2, 2.4 + 1.5 + 0.3) = (-1.1, -0.45, 4.2)
    np.testing.assert_allclose(out.s, [0.25, -0.01, -0.04], rtol=1e-13)
    np.testing.assert_allclose(out.tau, [-1.1, -0.45, 4.2], rtol=1e-13)
    # z -= k2 sgn(s) dt = (-1, 1, 1): the second tick at the same state adds it to v
    np.testing.assert_allclose(law.state, [-1.0, 1.0, 1.0], rtol=1e-15)
    again = law.compute(e, e_dot, THETA_DOT, REF_DDOT, TERMS, 0.01)
    # accel changes by z: (-1.85, 0.45, 1.6); tau = (-3.7 + 0.6, 1.35 + 1.2, 6.4 + 1.8)
    np.testing.assert_allclose(again.tau, [-3.1, 2.55, 8.2], rtol=1e-13)
    law.reset()
    assert np.all(law.state == 0)
