"""The URDF spanning tree: no drift, loads cleanly in yourdfpy, MuJoCo's frames and inertia."""

from __future__ import annotations

import logging
import math
import warnings
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
import yourdfpy

import trimule_mj as tm
from trimule_mj.plant.robot import LIMB_JOINTS, PASSIVE_JOINTS, WRIST_JOINTS
from trimule_mj.plant.urdf import DRAKE_NS, build_urdf, repo_urdf_path, write_urdf

MJ_JOINTS = tuple(n for limb in LIMB_JOINTS for n in limb) + PASSIVE_JOINTS + WRIST_JOINTS
EXTRA_LINKS = {"cross1", "cross2", "cross3", "cross4", "housing4", "tool_tip"}
"""URDF links with no MJCF body: the massless links that split multi-joint bodies, the tip."""


def _load(path: object) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return _load(repo_urdf_path())


def _urdf_cfg(urdf: yourdfpy.URDF, model: mujoco.MjModel, qpos: np.ndarray) -> None:
    """Set every URDF joint to the MuJoCo qpos of the same-named joint."""
    urdf.update_cfg({n: float(qpos[model.joint(n).qposadr[0]]) for n in MJ_JOINTS})


def _mujoco_frames(model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, np.ndarray]:
    """4x4 world frames of every URDF link, read from MuJoCo after mj_kinematics."""
    frames = {}

    def put(name: str, pos: np.ndarray, rot: np.ndarray) -> None:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rot, pos
        frames[name] = T

    for b in range(model.nbody):
        put(model.body(b).name, data.xpos[b], data.xmat[b].reshape(3, 3))
    for i in range(1, 5):
        # The Hooke cross: at the joint centre, x = the first hinge axis, y = the second's.
        jx, jy = data.joint(f"u{i}x"), data.joint(f"u{i}y")
        rot = np.column_stack([jx.xaxis, jy.xaxis, np.cross(jx.xaxis, jy.xaxis)])
        put(f"cross{i}", jx.xanchor, rot)
    # The slide housing: the passive body's orientation at the slide's anchor (B4).
    put("housing4", data.joint("q4").xanchor, data.body("passive").xmat.reshape(3, 3))
    tip = data.site("tool_tip")
    put("tool_tip", tip.xpos, tip.xmat.reshape(3, 3))
    return frames


def _random_cfg(rng: np.random.Generator, urdf: yourdfpy.URDF) -> dict[str, float]:
    lim = {n: urdf.joint_map[n].limit for n in MJ_JOINTS}
    return {n: float(rng.uniform(lim[n].lower, lim[n].upper)) for n in MJ_JOINTS}


def fk_discrepancy(
    robot: tm.Robot, urdf: yourdfpy.URDF, n: int = 50, seed: int = 2024
) -> tuple[float, float]:
    """Worst position (m) and rotation-matrix entry differences, yourdfpy vs MuJoCo, over n
    seeded random configurations within the joint limits (not loop-consistent)."""
    m = robot.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    worst_pos = worst_rot = 0.0
    for _ in range(n):
        cfg = _random_cfg(rng, urdf)
        d.qpos[:] = m.qpos0
        for name, value in cfg.items():
            d.qpos[m.joint(name).qposadr[0]] = value
        mujoco.mj_kinematics(m, d)
        urdf.update_cfg(cfg)
        frames = _mujoco_frames(m, d)
        assert set(frames) == set(urdf.link_map)
        for link, T_mj in frames.items():
            T = urdf.get_transform(link)
            worst_pos = max(worst_pos, float(np.max(np.abs(T[:3, 3] - T_mj[:3, 3]))))
            worst_rot = max(worst_rot, float(np.max(np.abs(T[:3, :3] - T_mj[:3, :3]))))
    return worst_pos, worst_rot


def test_committed_urdf_is_generated_from_parameters() -> None:
    assert repo_urdf_path().read_text() == build_urdf(tm.TRIMULE), (
        "models/trimule.urdf drifted from trimule_mj.parameters; "
        "run python scripts/generate_models.py"
    )


def test_write_urdf_writes_build_urdf(tmp_path) -> None:
    path = write_urdf(tmp_path / "t.urdf")
    assert path.read_text() == build_urdf()


def test_urdf_loads_without_errors_or_warnings(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = _load(repo_urdf_path())
    assert [r for r in caplog.records if r.levelno >= logging.WARNING] == []
    assert model.validate(), model.errors
    assert model.base_link == "world"
    assert model.actuated_joint_names == list(MJ_JOINTS)


def test_tree_and_joints_match_the_mjcf(robot: tm.Robot, urdf: yourdfpy.URDF) -> None:
    m, p = robot.model, tm.TRIMULE
    bodies = {m.body(b).name for b in range(m.nbody)}
    assert set(urdf.link_map) == bodies | EXTRA_LINKS
    parent_of = {j.child: j.parent for j in urdf.robot.joints}
    for b in range(1, m.nbody):
        # The nearest URDF ancestor that is an MJCF body is the MuJoCo parent body.
        link = parent_of[m.body(b).name]
        while link not in bodies:
            link = parent_of[link]
        assert link == m.body(m.body(b).parentid[0]).name
    hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    kinds = {hinge: "revolute", slide: "prismatic"}
    force = p.motor_torque_limit * p.screw_ratio
    efforts = {"q1": force, "q2": force, "q3": force}
    efforts |= {"theta_C": p.wrist_torque_limit, "theta_A": p.wrist_torque_limit}
    for name in MJ_JOINTS:
        j, jm = urdf.joint_map[name], m.joint(name)
        assert j.type == kinds[int(jm.type[0])]
        assert np.array_equal(j.axis, jm.axis)
        # MJCF ranges are written in degrees and compiled to radians: round-off only.
        assert np.allclose([j.limit.lower, j.limit.upper], jm.range, rtol=0, atol=1e-15)
        assert j.limit.effort == efforts.get(name, 0.0)
    # The slide's force limit: the motor torque limit through the screw, tau 2 pi / p (N).
    assert urdf.joint_map["q1"].limit.effort == pytest.approx(
        2 * math.pi / p.pitch * p.motor_torque_limit, rel=1e-15
    )


def test_forward_kinematics_matches_mujoco(robot: tm.Robot, urdf: yourdfpy.URDF) -> None:
    worst_pos, worst_rot = fk_discrepancy(robot, urdf, n=50, seed=2024)
    assert worst_pos <= 1e-12, worst_pos
    assert worst_rot <= 1e-12, worst_rot


def test_mass_and_inertia_match_mujoco(robot: tm.Robot, urdf: yourdfpy.URDF) -> None:
    m = robot.model
    total = 0.0
    for name, link in urdf.link_map.items():
        if name in EXTRA_LINKS or name == "world":
            assert link.inertial is None, name
            continue
        body = m.body(name)
        inertial = link.inertial
        assert inertial.mass == body.mass[0], name
        assert np.array_equal(np.diag(inertial.inertia), body.inertia), name
        assert np.array_equal(inertial.inertia, np.diag(np.diag(inertial.inertia))), name
        assert np.array_equal(inertial.origin[:3, 3], body.ipos), name
        assert np.array_equal(inertial.origin[:3, :3], np.eye(3)), name
        assert np.array_equal(body.iquat, [1.0, 0.0, 0.0, 0.0]), name
        total += inertial.mass
    assert total == pytest.approx(float(np.sum(m.body_mass)), rel=1e-15)


def test_loop_closures_recorded_as_in_the_mjcf(robot: tm.Robot) -> None:
    m = robot.model
    root = ET.fromstring(repo_urdf_path().read_text())
    constraints = root.findall(f"{{{DRAKE_NS}}}ball_constraint")
    assert len(constraints) == 3

    def child(c: ET.Element, tag: str) -> ET.Element:
        found = c.find(f"{{{DRAKE_NS}}}ball_constraint_{tag}")
        assert found is not None
        return found

    for i, c in enumerate(constraints, start=1):
        body_a, body_b = child(c, "body_A").get("name"), child(c, "body_B").get("name")
        p_ap = np.array(child(c, "p_AP").get("value").split(), dtype=float)
        p_bq = np.array(child(c, "p_BQ").get("value").split(), dtype=float)
        limb, plat = m.site(f"A{i}_limb"), m.site(f"A{i}_platform")
        assert (body_a, body_b) == (m.body(limb.bodyid[0]).name, m.body(plat.bodyid[0]).name)
        assert np.array_equal(p_ap, limb.pos) and np.array_equal(p_bq, plat.pos)
    comment = repo_urdf_path().read_text().split("LOOP CLOSURES")[1]
    for i in (1, 2, 3):
        assert f"A{i}: origin 0.0 0.0 0.0 of rod{i} == point" in comment


def test_drive_transmissions_give_the_mjcf_armature(robot: tm.Robot) -> None:
    m = robot.model
    root = ET.fromstring(repo_urdf_path().read_text())
    seen = set()
    for t in root.findall("transmission"):
        joint = t.find("joint").get("name")
        act = t.find("actuator")
        ratio = float(act.find(f"{{{DRAKE_NS}}}gear_ratio").get("value"))
        rotor = float(act.find(f"{{{DRAKE_NS}}}rotor_inertia").get("value"))
        assert float(act.find("mechanicalReduction").text) == ratio
        assert ratio**2 * rotor == m.dof_armature[m.joint(joint).dofadr[0]]
        assert ratio == m.actuator(act.get("name")).gear[0]
        assert m.actuator(act.get("name")).trnid[0] == m.joint(joint).id
        seen.add(joint)
    assert seen == {"q1", "q2", "q3", "theta_C", "theta_A"}


def test_loop_consistent_state_closes_the_loops_in_the_urdf(
    robot: tm.Robot, urdf: yourdfpy.URDF
) -> None:
    p = tm.TRIMULE
    theta = robot.inverse_kinematics([0.02, -0.25, 0.9], [0.1, -1, 0.15])
    qpos, _ = robot.plant_state(theta, np.zeros(5))
    _urdf_cfg(urdf, robot.model, qpos)
    T_platform = urdf.get_transform("platform")
    worst = 0.0
    for i, a_i in enumerate(p.platform_points, start=1):
        rod_origin = urdf.get_transform(f"rod{i}")[:3, 3]
        a_world = T_platform[:3, :3] @ np.asarray(a_i) + T_platform[:3, 3]
        worst = max(worst, float(np.max(np.abs(rod_origin - a_world))))
    assert worst < 1e-10, worst
    # The spanning tree's tool tip is the task's tool tip, and the tool axis its direction.
    T_tip = urdf.get_transform("tool_tip")
    assert np.allclose(T_tip[:3, 3], [0.02, -0.25, 0.9], rtol=0, atol=1e-9)
    axis = np.array([0.1, -1, 0.15]) / np.linalg.norm([0.1, -1, 0.15])
    assert np.allclose(T_tip[:3, 2], axis, rtol=0, atol=1e-9)
