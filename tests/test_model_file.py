"""The bundled MJCF files: no drift from the parameters; they compile, simulate cleanly, close."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.plant.mjcf import ROBOT_FILE, SCENE_FILE, build_scene, floor_height
from trimule_mj.plant.probe import PlantProbe
from trimule_mj.plant.robot import (
    bundled_model_path,
    plant_model,
    repo_models_dir,
    robot_xml,
    write_models,
)

MODEL_FILES = (ROBOT_FILE, SCENE_FILE)


@pytest.mark.parametrize(("name", "generate"), [(ROBOT_FILE, robot_xml), (SCENE_FILE, build_scene)])
def test_bundled_mjcf_is_generated_from_parameters(name: str, generate) -> None:
    # One source of numbers: the committed file must be what the parameters generate.
    assert (repo_models_dir() / name).read_text() == generate(tm.TRIMULE), (
        f"models/{name} drifted from trimule_mj.parameters; run python scripts/generate_models.py"
    )


def test_write_models_writes_both_files(tmp_path: Path) -> None:
    robot_path, scene_path = write_models(tmp_path)
    assert robot_path.read_text() == robot_xml() and scene_path.read_text() == build_scene()
    assert f'<include file="{ROBOT_FILE}"/>' in scene_path.read_text()


def _numeric_arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(model):
        value = getattr(model, name) if not name.startswith("_") else None
        if isinstance(value, np.ndarray):
            out[name] = value
    return out


def test_load_robot_loads_the_scene_and_it_adds_only_the_floor_and_light() -> None:
    assert bundled_model_path().name == SCENE_FILE
    scene = tm.load_robot().model
    alone = tm.load_robot(repo_models_dir() / ROBOT_FILE).model
    assert scene.ngeom == alone.ngeom + 1 and scene.nlight == alone.nlight + 1
    floor = scene.geom("floor")
    assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    np.testing.assert_array_equal(floor.pos, [0.0, floor_height(), 0.0])
    # Every simulated quantity is the robot file's alone; the floor is one more world geom.
    geom_count = {"body_geomadr", "body_geomnum"}
    robot_geoms = np.delete(np.arange(scene.ngeom), floor.id)
    for name, value in _numeric_arrays(alone).items():
        if name.startswith(("body_", "jnt_", "dof_", "eq_", "actuator_", "key_", "site_")):
            if name not in geom_count:
                assert np.array_equal(getattr(scene, name), value), name
        elif name.startswith("geom_") and name != "geom_matid":  # the floor has a material
            assert np.array_equal(getattr(scene, name)[robot_geoms], value), name
    for stat in ("meaninertia", "meanmass", "meansize", "extent"):
        assert getattr(scene.stat, stat) == getattr(alone.stat, stat), stat
    assert scene.opt.timestep == alone.opt.timestep
    np.testing.assert_array_equal(scene.opt.gravity, alone.opt.gravity)


def test_plant_model_in_memory_is_the_bundled_scene() -> None:
    # Perturbed-parameter plants are built this way: for the nominal parameters it must be
    # the committed file's model, array for array.
    built, loaded = plant_model(tm.TRIMULE, keyframe=True), tm.load_robot().model
    arrays = _numeric_arrays(loaded)
    assert arrays.keys() == _numeric_arrays(built).keys()
    for name, value in arrays.items():
        assert np.array_equal(getattr(built, name), value), name
    assert plant_model(tm.TRIMULE).nkey == 0


def test_connect_impedance_comes_from_the_default_class(robot: tm.Robot) -> None:
    from trimule_mj.plant.mjcf import EQUALITY_SOLIMP, EQUALITY_SOLREF

    text = (repo_models_dir() / ROBOT_FILE).read_text()
    assert text.count(f'solref="{EQUALITY_SOLREF}"') == 1
    m = robot.model
    assert m.neq == 3
    for compiled, text in ((m.eq_solref, EQUALITY_SOLREF), (m.eq_solimp, EQUALITY_SOLIMP)):
        np.testing.assert_array_equal(compiled, np.tile(np.array(text.split(), float), (3, 1)))


def test_compiled_inertia_matches_parameters(robot: tm.Robot) -> None:
    m, p = robot.model, tm.TRIMULE
    parts = {
        "osc1": p.osc,
        "rod2": p.rod,
        "passive": p.passive,
        "platform": p.platform,
        "a_axis": p.a_axis,
        "c_axis": p.c_axis,
    }
    for body, part in parts.items():
        assert m.body(body).mass[0] == part.mass
        assert sorted(m.body(body).inertia) == sorted(part.inertia)
    coms = {
        "osc1": (0, 0, p.d_osc),
        "rod3": (0, 0, -p.d_rod),
        "passive": (0, 0, -p.d4),
        "platform": (0, 0, 0),
        "c_axis": (0, 0, -p.c_axis_com),
        "a_axis": (0, 0, p.a_axis_com),
    }
    for body, com in coms.items():
        np.testing.assert_array_equal(m.body(body).ipos, com)
        np.testing.assert_array_equal(m.body(body).iquat, [1, 0, 0, 0])  # axes not reordered
        np.testing.assert_array_equal(
            m.body(body).inertia,
            parts.get(body, p.rod).inertia if body != "rod3" else p.rod.inertia,
        )
    slide = m.joint("q1").dofadr[0]
    assert m.dof_armature[slide] == p.reflected_rotor_mass
    assert np.allclose(m.actuator_gear[:3, 0], p.screw_ratio, rtol=0, atol=0)


def _hold_torques(robot: tm.Robot, qpos: np.ndarray) -> np.ndarray:
    probe = PlantProbe(robot)
    probe.set_state(qpos)
    tau, _ = probe.inverse_dynamics(np.zeros(robot.model.nv))
    return tau


@pytest.mark.parametrize("name", [*MODEL_FILES, "cad plant"])
def test_one_second_of_small_random_control_raises_no_warning(name: str) -> None:
    # Menagerie's model test, for every model file and the in-memory cad plant: compile, one
    # second from the home keyframe under small random control, and no MuJoCo warning.
    robot = (
        tm.load_robot(plant="cad")
        if name == "cad plant"
        else tm.load_robot(repo_models_dir() / name)
    )
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    hold = _hold_torques(robot, d.qpos.copy())
    rng = np.random.default_rng(7)
    probe = PlantProbe(robot)
    worst = 0.0
    for _ in range(round(1.0 / m.opt.timestep)):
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


def test_constraint_islands_are_off_and_change_no_bit() -> None:
    """The bundled plant disables MuJoCo's constraint islands (its three loops are one island;
    finding it every step costs about 2.5 % of the step): a replay of the same torques with
    them on gives the same motion bit for bit (docs/design.md, Speed)."""
    import copy

    import mujoco.rollout
    import numpy as np

    import trimule_mj as tm

    r = tm.simulate("msmc", disturbance="dis1", duration=0.1)
    off = tm.load_robot().model
    assert off.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND
    on = copy.copy(off)
    on.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    steps = round(1e-3 / off.opt.timestep)
    ctrl = np.repeat(r.traces["tau"], steps, axis=0)[None]
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = []
    for m in (off, on):
        d = mujoco.MjData(m)
        d.qpos[:] = r.traces["qpos"][0]
        state = np.empty(mujoco.mj_stateSize(m, full))
        mujoco.mj_getState(m, d, state, full)
        states.append(mujoco.rollout.rollout(m, d, state[None], ctrl)[0])
    assert np.array_equal(states[0], states[1])
