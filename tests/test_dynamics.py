"""The analytic virtual-work model against the MuJoCo plant: inverse dynamics, gravity, energy."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_platform_states

import trimule_mj as tm
import trimule_mj.parameters
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.names import VARIANTS
from trimule_mj.plant.probe import PlantProbe

S = tm.TRIMULE.screw_ratio


def _locked_wrist_cases(n: int, seed: int):
    """n seeded loop-consistent states of the locked-wrist plant with their plant torques."""
    robot = tm.load_robot()
    probe = PlantProbe(robot)
    rng = np.random.default_rng(seed)
    for r_A, v_A in random_platform_states(n, seed):
        a_A = rng.normal(scale=0.5, size=3)
        theta_c, theta_a = rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 2.3)
        mk = kin.module_kinematics(r_A, v_A)
        q_dot, q_ddot = mk.J @ v_A, mk.J @ a_A + mk.J_dot @ v_A
        joints = np.r_[S * mk.q, theta_c, theta_a]
        qpos, qvel = robot.plant_state(joints, np.r_[S * q_dot, 0.0, 0.0])
        probe.set_state(qpos, qvel)
        qacc = probe.consistent_qacc(np.r_[q_ddot, 0.0, 0.0])
        tau_plant, _ = probe.inverse_dynamics(qacc)
        yield r_A, joints, S * q_dot, S * q_ddot, tau_plant[:3]


def _analytic(r_A, joints, theta_dot, theta_ddot, variant):
    terms = dyn.joint_space_terms_at(r_A, theta_dot, joints[3], joints[4], variant)
    return terms.torque(theta_dot, theta_ddot)


def test_exact_model_equals_locked_wrist_plant_to_round_off() -> None:
    worst = 0.0
    for r_A, joints, th_d, th_dd, tau_plant in _locked_wrist_cases(200, seed=11):
        tau = _analytic(r_A, joints, th_d, th_dd, "exact")
        worst = max(worst, float(np.max(np.abs(tau - tau_plant)) / np.max(np.abs(tau_plant))))
    assert worst < 1e-8, worst


def test_paper_variant_differs_from_the_plant_by_the_dropped_spin_terms() -> None:
    gaps = []
    for r_A, joints, th_d, th_dd, tau_plant in _locked_wrist_cases(200, seed=11):
        tau = _analytic(r_A, joints, th_d, th_dd, "paper")
        gaps.append(float(np.max(np.abs(tau - tau_plant)) / np.max(np.abs(tau_plant))))
    # Measured: median 7.5e-4, worst 4.5e-3 of the peak torque at these random states (v_A ~0.1
    # m/s, a_A ~0.5 m/s^2): the Hooke spin is a small but systematic, not a round-off, error.
    assert 1e-4 < float(np.median(gaps)) < 1e-3, np.median(gaps)
    assert 1e-3 < max(gaps) < 2e-2, max(gaps)


def test_at_rest_untilted_the_variants_differ_only_by_the_limbs_axial_inertia() -> None:
    # Untilted, the platform has no spin, but limbs 2 and 3 (w_x != 0) still spin about their
    # axes through their Hooke joints. With the links' axial inertia removed the two variants
    # coincide; with it they differ by ~7e-8 of the torque.
    r_A = np.array([0.0, 0.0, 0.6])
    th_dd = np.array([3.0, -2.0, 1.0])

    def gap(params: tm.TriMuleParameters) -> float:
        e = dyn.joint_space_terms_at(r_A, np.zeros(3), 0.3, 1.2, "exact", params)
        p = dyn.joint_space_terms_at(r_A, np.zeros(3), 0.3, 1.2, "paper", params)
        te, tp = e.torque(np.zeros(3), th_dd), p.torque(np.zeros(3), th_dd)
        return float(np.max(np.abs(te - tp)) / np.max(np.abs(te)))

    P = tm.TRIMULE
    no_axial = tm.TriMuleParameters(
        osc=tm.parameters.Part(P.osc.mass, (*P.osc.inertia[:2], 0.0)),
        rod=tm.parameters.Part(P.rod.mass, (*P.rod.inertia[:2], 0.0)),
    )
    assert gap(no_axial) < 1e-14
    assert 1e-8 < gap(P) < 1e-6


def test_mass_matrix_is_symmetric_positive_definite_over_the_workspace() -> None:
    rng = np.random.default_rng(12)
    for r_A, _ in random_platform_states(200, seed=12):
        for variant in VARIANTS:
            M = dyn.joint_space_terms_at(
                r_A, np.zeros(3), rng.uniform(-3, 3), rng.uniform(0.2, 2.3), variant
            ).M_J
            np.testing.assert_allclose(M, M.T, rtol=1e-12, atol=0)
            assert np.linalg.eigvalsh(M).min() > 0
            # The rotor alone is I_m on the diagonal: the model adds on top of it.
            assert np.linalg.eigvalsh(M - tm.TRIMULE.rotor_inertia * np.eye(3)).min() > 0


def test_gravity_torque_is_the_gradient_of_the_plant_potential(robot: tm.Robot) -> None:
    probe = PlantProbe(robot)
    h = 1e-4  # rad of motor angle = 0.16 um of limb: central FD error ~1e-10 relative

    def potential(joints: np.ndarray) -> float:
        qpos, _ = robot.plant_state(joints, np.zeros(5))
        probe.set_state(qpos)
        return probe.mechanical_energy()

    for r_A, _ in random_platform_states(20, seed=13):
        joints = np.r_[S * kin.limb_lengths(r_A), 0.4, 1.3]
        G = dyn.joint_space_terms_at(r_A, np.zeros(3), 0.4, 1.3).G_J
        grad = np.array(
            [
                (potential(joints + h * e) - potential(joints - h * e)) / (2 * h)
                for e in np.eye(5)[:3]
            ]
        )
        assert np.max(np.abs(G - grad)) / np.max(np.abs(G)) < 1e-6


def test_power_balance_along_a_smooth_motion(robot: tm.Robot) -> None:
    # sum(tau theta_dot) = d/dt (kinetic + potential) of the locked-wrist plant.
    probe = PlantProbe(robot)
    centre = np.array([0.0, 0.0, 0.6])
    amp = np.array([0.04, 0.03, 0.02])
    w = np.array([2.0, 3.0, 1.5])

    def platform(t: float):
        return centre + amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)

    def energy(t: float) -> float:
        r, v, _ = platform(t)
        mk = kin.module_kinematics(r, v)
        qpos, qvel = robot.plant_state(np.r_[S * mk.q, 0.2, 1.4], np.r_[S * mk.J @ v, 0, 0])
        probe.set_state(qpos, qvel)
        return probe.mechanical_energy()

    h = 1e-5
    for t in np.linspace(0.1, 2.0, 12):
        r, v, a = platform(t)
        mk = kin.module_kinematics(r, v)
        th_d, th_dd = S * mk.J @ v, S * (mk.J @ a + mk.J_dot @ v)
        tau = _analytic(r, np.r_[0, 0, 0, 0.2, 1.4], th_d, th_dd, "exact")
        power = float(tau @ th_d)
        dE = (energy(t + h) - energy(t - h)) / (2 * h)
        assert abs(power - dE) < 1e-6 * max(abs(power), 1e-3), (t, power, dE)


def test_robot_joint_space_terms_from_encoders(robot: tm.Robot) -> None:
    r_A = np.array([0.05, -0.04, 0.63])
    joints = np.r_[S * kin.limb_lengths(r_A), -0.5, 1.0]
    rates = np.array([40.0, -25.0, 10.0, 0.3, -0.2])
    M, C, G = robot.joint_space_terms(joints, rates)
    ref = dyn.joint_space_terms_at(r_A, rates[:3], -0.5, 1.0)
    np.testing.assert_allclose(M, ref.M_J, rtol=1e-12)
    np.testing.assert_allclose(C, ref.C_J, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(G, ref.G_J, rtol=1e-12)
    with pytest.raises(ValueError, match="unknown model variant 'printed'"):
        robot.joint_space_terms(joints, rates, variant="printed")


def test_full_plant_difference_is_the_wrist_relative_motion() -> None:
    # With the wrist moving (rates ~1 rad/s, accelerations ~5 rad/s^2) the lumped-wrist model
    # misses the wrist's relative dynamics; with the wrist bodies made massless the same
    # states agree to round-off, so the difference is that motion and nothing else.
    import mujoco

    from trimule_mj.parameters import perturb_parameters
    from trimule_mj.plant.mjcf import build_mjcf

    def worst_gap(params: tm.TriMuleParameters) -> float:
        robot = tm.Robot(mujoco.MjModel.from_xml_string(build_mjcf(params)), params)
        probe = PlantProbe(robot)
        rng = np.random.default_rng(14)
        gap = 0.0
        for r_A, v_A in random_platform_states(30, seed=15):
            a_A = rng.normal(scale=0.5, size=3)
            mk = kin.module_kinematics(r_A, v_A, "exact", params)
            q_dot, q_ddot = mk.J @ v_A, mk.J @ a_A + mk.J_dot @ v_A
            wrist, wrist_dot = [rng.uniform(-2, 2), rng.uniform(0.5, 2.0)], rng.normal(size=2)
            wrist_ddot = rng.normal(scale=5.0, size=2)
            s = params.screw_ratio
            qpos, qvel = robot.plant_state(np.r_[s * mk.q, wrist], np.r_[s * q_dot, wrist_dot])
            probe.set_state(qpos, qvel)
            tau, _ = probe.inverse_dynamics(probe.consistent_qacc(np.r_[q_ddot, wrist_ddot]))
            model = dyn.joint_space_terms_at(r_A, s * q_dot, *wrist, "exact", params)
            tau_model = model.torque(s * q_dot, s * q_ddot)
            gap = max(gap, float(np.max(np.abs(tau_model - tau[:3])) / np.max(np.abs(tau[:3]))))
        return gap

    tiny = {"a_axis": 1e-9, "c_axis": 1e-9}
    massless = perturb_parameters(tm.TRIMULE, mass_scale=tiny, inertia_scale=tiny)
    # Measured: 3e-11 (the 1e-9 residual wrist mass) and 1.3e-2 of the peak torque.
    assert worst_gap(massless) < 1e-8
    assert worst_gap(tm.TRIMULE) > 1e-3
