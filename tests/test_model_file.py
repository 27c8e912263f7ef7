"""The bundled MJCF: no drift from the parameters, it compiles, simulates cleanly, loops close."""

from __future__ import annotations

import mujoco
import numpy as np

import trimule_mj as tm
from trimule_mj.plant.probe import PlantProbe
from trimule_mj.plant.robot import model_xml, repo_model_path


def test_bundled_mjcf_is_generated_from_parameters() -> None:
    # One source of numbers: the committed file must be what the parameters generate.
    assert repo_model_path().read_text() == model_xml(tm.TRIMULE), (
        "models/trimule.xml drifted from trimule_mj.parameters; "
        "run python -m trimule_mj.plant.robot"
    )


def test_compiled_inertia_matches_parameters(robot: tm.Robot) -> None:
    m, p = robot.model, tm.TRIMULE
    parts = {
        "osc1": p.osc, "rod2": p.rod, "passive": p.passive, "platform": p.platform,
        "a_axis": p.a_axis, "c_axis": p.c_axis,
    }  # fmt: skip
    for body, part in parts.items():
        assert m.body(body).mass[0] == part.mass
        assert sorted(m.body(body).inertia) == sorted(part.inertia)
    coms = {
        "osc1": (0, 0, p.d_osc), "rod3": (0, 0, -p.d_rod), "passive": (0, 0, -p.d4),
        "platform": (0, 0, 0), "c_axis": (0, 0, -p.c_axis_com), "a_axis": (0, 0, p.a_axis_com),
    }  # fmt: skip
    for body, com in coms.items():
        np.testing.assert_array_equal(m.body(body).ipos, com)
        np.testing.assert_array_equal(m.body(body).iquat, [1, 0, 0, 0])  # axes not reordered
        np.testing.assert_array_equal(m.body(body).inertia, parts.get(body, p.rod).inertia
                                      if body != "rod3" else p.rod.inertia)  # fmt: skip
    slide = m.joint("q1").dofadr[0]
    assert m.dof_armature[slide] == p.reflected_rotor_mass
    assert np.allclose(m.actuator_gear[:3, 0], p.screw_ratio, rtol=0, atol=0)


def _hold_torques(robot: tm.Robot, qpos: np.ndarray) -> np.ndarray:
    probe = PlantProbe(robot)
    probe.set_state(qpos)
    tau, _ = probe.inverse_dynamics(np.zeros(robot.model.nv))
    return tau


def test_one_second_of_small_random_control_raises_no_warning(robot: tm.Robot) -> None:
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    hold = _hold_torques(robot, d.qpos.copy())
    rng = np.random.default_rng(7)
    probe = PlantProbe(robot)
    worst = 0.0
    for _ in range(1000):
        d.ctrl[:] = hold + rng.normal(scale=0.05, size=m.nu)
        mujoco.mj_step(m, d)
        worst = max(worst, probe.loop_closure(d.qpos))
    assert np.all(d.warning.number == 0), d.warning.number
    assert np.all(np.isfinite(d.qpos))
    # Stiffest soft loops MuJoCo allows (solref 2 ms): sub-micrometre closure under way.
    assert worst < 1e-6, worst


def test_home_keyframe_is_loop_consistent(robot: tm.Robot) -> None:
    probe = PlantProbe(robot)
    assert probe.loop_closure(robot.model.key("home").qpos) < 1e-12


def test_compiled_limits_match_parameters(robot: tm.Robot) -> None:
    m, p = robot.model, tm.TRIMULE
    rng = lambda name: tuple(m.jnt_range[m.joint(name).id])  # noqa: E731
    hooke = (-p.hooke_limit, p.hooke_limit)
    for name in ("u1x", "u1y", "u2x", "u2y", "u3x", "u3y", "u4x", "u4y"):
        np.testing.assert_allclose(rng(name), hooke, rtol=1e-15)
        assert m.jnt_limited[m.joint(name).id]
    for name in ("q1", "q2", "q3"):
        np.testing.assert_allclose(rng(name), (p.limb_min, p.limb_max), rtol=1e-15)
    np.testing.assert_allclose(rng("q4"), (p.q4_min, p.q4_max), rtol=1e-15)
    np.testing.assert_allclose(rng("theta_C"), (-p.theta_c_limit, p.theta_c_limit), rtol=1e-15)
    np.testing.assert_allclose(rng("theta_A"), (p.theta_a_min, p.theta_a_max), rtol=1e-15)
    limits = [p.motor_torque_limit] * 3 + [p.wrist_torque_limit] * 2
    np.testing.assert_array_equal(m.actuator_ctrlrange, np.c_[-np.array(limits), limits])
    assert np.all(m.actuator_ctrllimited)
    wrist = robot.actuated_dof[3:]
    np.testing.assert_array_equal(m.dof_armature[wrist], p.wrist_armature)
    assert np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)  # ideal joints
