"""The bundled MJCF: no drift from the parameters, it compiles, simulates cleanly, loops close."""

from __future__ import annotations

import mujoco
import numpy as np

import trimule_mj as tm
from trimule_mj.plant import PlantProbe
from trimule_mj.robot import model_xml, repo_model_path


def test_bundled_mjcf_is_generated_from_parameters() -> None:
    # One source of numbers: the committed file must be what the parameters generate.
    assert repo_model_path().read_text() == model_xml(tm.TRIMULE), (
        "models/trimule.xml drifted from trimule_mj.parameters; run python -m trimule_mj.robot"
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
