"""Rerun recordings: written with the SDK, read back with the SDK's own reader (rerun 0.41).

A 0.3 s msmc/dis1 run (300 control ticks) is written once per module; the tests read it back
and compare entity paths, sample counts, times and values with the run's traces, and the 3-D
scene with MuJoCo's own kinematics of the model.
"""

from __future__ import annotations

import os
import socket
import uuid
from pathlib import Path

import mujoco
import numpy as np
import pytest
from support.rrd import arrow_type_mismatches, chunk_ids, read_blueprint, read_recording

import trimule_mj as tm
from trimule_mj import cli, record
from trimule_mj.errors import InputError
from trimule_mj.model.kinematics import forward_module, platform_pose
from trimule_mj.model.wrist import wrist_frames
from trimule_mj.names import JOINT_NAMES
from trimule_mj.parameters import TRIMULE
from trimule_mj.record import view, viewer, write_run_recording, write_torque_recording
from trimule_mj.record.compare import COMPARED, write_compare_recording
from trimule_mj.record.framing import up_vector
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
from trimule_mj.sim.torque_check import TorqueCheck

DURATION = 0.3
N = 300
MOTORS = JOINT_NAMES[:3]
RUN_LEAVES = ("command", "actual", "error", "tau")
MOTOR_LEAVES = ("s", "epsilon", "disturbance")
TRACE_OF = {
    "command": "theta_r",
    "actual": "theta",
    "error": "e",
    "tau": "tau",
    "s": "s",
    "epsilon": "epsilon",
    "disturbance": "disturbance",
}
SHAPES = ("Boxes3D", "Capsules3D", "Cylinders3D", "Ellipsoids3D", "Mesh3D")
REFERENCE_POINTS = 200
"""Tool-tip samples of the reference path the run fixture draws, spread over the run."""


@pytest.fixture(scope="module")
def run(robot):
    return run_closed_loop(robot, tm.s_path(), RunSpec("msmc", "dis1", 0, duration=DURATION))


@pytest.fixture(scope="module")
def rrd(run, robot, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    t = run.traces["t"]
    rows = np.unique(np.linspace(0, len(t) - 1, REFERENCE_POINTS).round().astype(int))
    tip = tm.s_path().tool_tip(t[rows])
    out = write_run_recording(
        path, run.traces, run.metrics, robot.model, "msmc-dis1-seed0", reference_tip=tip
    )
    assert out == path and path.is_file()
    return path


@pytest.fixture(scope="module")
def data(rrd):
    return read_recording(rrd)


def _visual_geoms(model: mujoco.MjModel) -> list[int]:
    """Visual geoms counted straight from the compiled model (MuJoCo shows groups 0-2)."""
    return [g for g in range(model.ngeom) if model.geom_group[g] < 3]


def _geom_entities(data) -> dict[str, object]:
    return {
        p: e
        for p, e in data.under("world").items()
        if any(k.split(":")[0] in SHAPES for k in e.static)
    }


def _quat_matrix(xyzw: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(xyzw, dtype=float)[[3, 0, 1, 2]])
    return m.reshape(3, 3)


def test_recording_identity_and_blueprint(data, rrd) -> None:
    assert data.application_id == "trimule-mj-run"
    assert data.name == "msmc-dis1-seed0"
    assert data.blueprints == 1
    assert data.path == rrd
    assert not list(rrd.parent.glob("*.partial.rrd"))


def _run_entities(joints=JOINT_NAMES, motors=MOTORS, sliding=True) -> set[str]:
    leaves4 = ("command", "actual", "error", "torque")
    out = {f"joints/{j}/{leaf}" for j in joints for leaf in leaves4}
    leaves = ("disturbance", "s", "epsilon") if sliding else ("disturbance",)
    return out | {f"joints/{m}/{leaf}" for m in motors for leaf in leaves} | {"loop_closure"}


def test_expected_entity_paths(data, robot) -> None:
    model = robot.model
    expected = _run_entities()
    expected |= {
        "metrics",
        "world",
        "world/reference_path",
        "world/tool_tip/position",
        "world/tool_tip/trail",
    }
    expected |= {f"world/robot/{model.body(b).name}" for b in range(1, model.nbody)}
    expected |= {record.geom_entity(model, g) for g in _visual_geoms(model)}
    assert set(data) == expected, set(data) ^ expected
    # Named after the bodies: the world body's geoms under world, unnamed geoms <body>_<k>.
    assert "world/base_B4" in data and "world/floor" in data
    assert "world/robot/osc1/osc1_0" in data and "world/robot/osc1/osc1_1" in data
    assert not [p for p in data if "geom_" in p or "world/robot/world" in p]


# Each series: (trace key, column, scale to the logged unit, legend name).
def _series_of(entity: str) -> tuple[str, int | None, float, str]:
    if entity == "loop_closure":
        return "loop_closure", None, 1e9, "loop closure"  # nm
    _, joint, leaf = entity.split("/")
    key = TRACE_OF[leaf if leaf != "torque" else "tau"]
    scale = 1e3 if leaf == "error" else 1.0  # error in mrad
    name = {"torque": "drive torque"}.get(leaf, leaf)
    return key, JOINT_NAMES.index(joint), scale, f"{joint} {name}"


def test_scalar_series_hold_every_tick_exactly(data, run) -> None:
    # One entity per series, each one scalar a row: the trace's column, in its plot's unit.
    t = run.traces["t"]
    entities = _run_entities()
    for entity in sorted(entities):
        e = data[entity]
        key, col, scale, name = _series_of(entity)
        want = run.traces[key] if col is None else run.traces[key][:, col]
        assert len(e.sim_time) == N and e.scalars.shape == (N,)
        np.testing.assert_array_equal(e.sim_time_ns, np.round(t * 1e9).astype(np.int64))
        np.testing.assert_allclose(e.sim_time, t, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(e.scalars, scale * np.asarray(want, dtype=np.float64))
        assert e.static["SeriesLines:names"] == name
        assert int(e.static["SeriesLines:colors"]) & 0xFF == 0xFF  # opaque RGBA8
        assert "SeriesLines:visible_series" not in e.static
    assert len(entities) == 5 * 4 + 3 * 3 + 1
    assert data["joints/theta_2/error"].static["SeriesLines:colors"] == 0xE53935FF  # red
    # The command is drawn wide under the actual angle.
    assert (
        data["joints/theta_1/command"].static["SeriesLines:widths"]
        > data["joints/theta_1/actual"].static["SeriesLines:widths"]
    )


def test_every_component_has_its_archetypes_arrow_type(rrd, robot, tmp_path) -> None:
    # The viewer draws nothing of a column whose arrow type differs from the declared one
    # (a tool-tip trail with nullable inner fields was such a column), though it reads back.
    torques = write_torque_recording(tmp_path / "torques.rrd", _torque_check(), robot.model)
    for path in (rrd, torques):
        checked: list[int] = []
        assert arrow_type_mismatches(path, checked) == [], path
        # The check read the recording's columns: every series, the robot, the path and trail
        # (an empty read would pass the line above).
        assert checked[0] > 30, (path, checked)


def _blueprint_tree(path: Path) -> tuple[dict, dict]:
    """(the blueprint's entities, its root container: the layout of its kind) of an .rrd."""
    bp = read_blueprint(path)
    (viewport,) = [v for k, v in bp.items() if k.startswith("viewport")]
    root_id = uuid.UUID(bytes=bytes(viewport["ViewportBlueprint:root_container"]))
    return bp, bp[f"container/{root_id}"]


def _views_in(bp: dict, container: dict) -> list[str]:
    out = []
    for item in container["ContainerBlueprint:contents"]:
        item = item.lstrip("/")
        out += _views_in(bp, bp[item]) if item.startswith("container") else [item]
    return out


def test_blueprint_opens_on_the_robot_beside_per_joint_error_and_torque(rrd) -> None:
    bp, run_tab = _blueprint_tree(rrd)
    assert run_tab["ContainerBlueprint:display_name"] == "run"
    columns = [bp[c.lstrip("/")] for c in run_tab["ContainerBlueprint:contents"]]
    assert columns[0]["ViewBlueprint:class_identifier"] == "3D"
    eye = bp[f"{run_tab['ContainerBlueprint:contents'][0].lstrip('/')}/EyeControls3D"]
    assert "EyeControls3D:position" in eye and "EyeControls3D:look_target" in eye
    tabs = columns[2]
    assert int(tabs["ContainerBlueprint:container_kind"]) == 1  # Tabs (2 horizontal, 3 vertical)
    shown = tabs["ContainerBlueprint:active_tab"]
    assert shown == tabs["ContainerBlueprint:contents"][0]
    for column, what, unit, leaves in (
        (columns[1], "error", "mrad", ("error",)),
        (bp[shown.lstrip("/")], "torque", "N m", ("torque", "disturbance")),
    ):
        views = _views_in(bp, column)
        assert [bp[v]["ViewBlueprint:display_name"] for v in views] == [
            f"{j} {what} ({unit})" for j in JOINT_NAMES
        ]
        for joint, v in zip(JOINT_NAMES, views, strict=True):
            assert bp[v]["ViewBlueprint:class_identifier"] == "TimeSeries"
            query = bp[f"{v}/ViewContents"]["ViewContents:query"]
            query = [query] if isinstance(query, str) else list(query)
            want = [f"+ /joints/{joint}/{leaf}" for leaf in leaves]
            assert query == (want if joint in MOTORS else want[:1])  # just what it draws


def test_each_kind_has_its_own_application_and_layout(rrd, robot, tmp_path) -> None:
    torques = write_torque_recording(tmp_path / "torques.rrd", _torque_check(), robot.model)
    data = read_recording(torques)
    assert data.application_id == "trimule-mj-torques" and data.blueprints == 1
    _, active = _blueprint_tree(torques)
    assert active["ContainerBlueprint:display_name"] == "torques"
    names = {
        v["ViewBlueprint:display_name"]
        for v in read_blueprint(torques).values()
        if "ViewBlueprint:display_name" in v
    }
    assert "locked_wrist: theta_1 analytic - plant (N m)" in names
    assert not any("error" in n for n in names)  # no run tab in a torque check


def test_each_recording_gets_fresh_chunk_ids_for_the_prepared_scene(rrd, run, robot, tmp_path):
    other = write_run_recording(tmp_path / "again.rrd", run.traces, run.metrics, robot.model, "b")
    ids = [chunk_ids(p) for p in (rrd, other)]
    assert ids[0] and not set(ids[0]) & set(ids[1])


def test_the_prepared_scene_follows_an_edited_model(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(SHAPES_MJCF)
    colours = []
    for rgba in ((1.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0)):
        model.geom_rgba[model.geom("crate").id] = rgba
        with record.recording_file(tmp_path / "s.rrd", "s") as rec:
            record.log_robot_scene(rec, model)
        colours.append(read_recording(tmp_path / "s.rrd")["world/robot/link/crate"].static)
    assert colours[0]["Boxes3D:colors"] == 0xFF0000FF and colours[1]["Boxes3D:colors"] == 0x0000FFFF


FREE_BALL_MJCF = """
<mujoco>
  <worldbody>
    <body name="f" pos="0.1 0.2 0.3" quat="0.9 0.1 0.2 0.3">
      <freejoint/>
      <geom size="0.1"/>
      <body name="b" pos="0.3 0 0">
        <joint type="ball" pos="0.05 0 0.1"/>
        <geom size="0.1"/>
        <site name="s1" pos="0.1 0.2 0"/>
        <body name="h" pos="0 0.2 0" euler="10 20 30">
          <joint type="slide" axis="1 1 0"/>
          <joint type="hinge" axis="0 1 1" pos="0.1 0 0"/>
          <geom size="0.05"/>
          <site name="s2" pos="0 0 0.3"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("which", ["robot", "shapes", "free_ball"])
def test_logged_body_poses_are_mj_kinematics(which, robot, tmp_path) -> None:
    model = {
        "robot": robot.model,
        "shapes": mujoco.MjModel.from_xml_string(SHAPES_MJCF),
        "free_ball": mujoco.MjModel.from_xml_string(FREE_BALL_MJCF),
    }[which]
    rng = np.random.default_rng(3)
    qpos = model.qpos0 + rng.uniform(-2.0, 2.0, size=(64, model.nq))
    t = np.arange(64) * 0.01  # at the pose rate: every row is logged
    with record.recording_file(tmp_path / "poses.rrd", "poses") as rec:
        logged = record.log_body_poses(rec, model, qpos, t)
    np.testing.assert_array_equal(logged, np.arange(64))
    data = read_recording(tmp_path / "poses.rrd")
    d = mujoco.MjData(model)
    for b in range(1, model.nbody):
        e = data[record.body_entity(model, b)]
        np.testing.assert_allclose(e.sim_time, t, rtol=0, atol=1e-12)
        xpos, xquat = np.empty((64, 3)), np.empty((64, 4))
        for k in range(len(qpos)):
            d.qpos[:] = qpos[k]
            mujoco.mj_kinematics(model, d)
            xpos[k], xquat[k] = d.xpos[b], d.xquat[b]
        # The file holds float32: MuJoCo's pose rounded once, exactly.
        np.testing.assert_array_equal(e.values["Transform3D:translation"], xpos.astype(np.float32))
        np.testing.assert_array_equal(
            e.values["Transform3D:quaternion"], xquat[:, [1, 2, 3, 0]].astype(np.float32)
        )


def test_metrics_are_a_markdown_document(data, run) -> None:
    doc = data["metrics"].static
    assert doc["TextDocument:media_type"] == "text/markdown"
    text = doc["TextDocument:text"]
    assert "msmc-dis1-seed0" in text
    for key in run.metrics:
        assert f"`{key}`" in text
    assert f"{run.metrics['rmse_rad_all']:.6g}" in text


def test_scene_has_one_entity_per_visual_geom(data, robot) -> None:
    model = robot.model
    geoms = _visual_geoms(model)
    assert len(geoms) == model.ngeom == 22  # the bundled scene: 21 robot geoms + floor, all visual
    entities = _geom_entities(data)
    assert len(entities) == len(geoms)
    for g in geoms:
        e = entities[record.geom_entity(model, g)]
        assert not len(e.sim_time)  # static
        np.testing.assert_allclose(
            e.static["Transform3D:translation"], model.geom_pos[g], atol=1e-6
        )
    kinds = {k.split(":")[0] for e in entities.values() for k in e.static} & set(SHAPES)
    assert kinds == {"Boxes3D", "Capsules3D", "Cylinders3D", "Ellipsoids3D"}
    cyl = entities["world/robot/platform/platform_disc"].static  # size 0.105 0.02: r, half-length
    np.testing.assert_allclose(cyl["Cylinders3D:radii"], 0.105, rtol=1e-6)
    np.testing.assert_allclose(cyl["Cylinders3D:lengths"], 0.04, rtol=1e-6)
    base = entities["world/base_B4"].static
    np.testing.assert_allclose(base["Boxes3D:half_sizes"], [0.06, 0.06, 0.04], rtol=1e-6)
    assert base["Boxes3D:colors"] == 0xD98C26FF  # rgba 0.85 0.55 0.15 1 as RGBA8


def test_body_poses_at_100_hz_and_the_scene_matches_mujoco(data, robot, run) -> None:
    model = robot.model
    d = mujoco.MjData(model)
    rows = np.arange(0, N, 10)
    for b in range(1, model.nbody):
        e = data[f"world/robot/{model.body(b).name}"]
        assert len(e.sim_time) == N // 10 == 30
        np.testing.assert_allclose(np.diff(e.sim_time), 0.01, atol=1e-12)
        np.testing.assert_allclose(e.sim_time, run.traces["t"][rows], atol=1e-12)
    # Body pose (sim_time) composed with the geom's static transform = MuJoCo's geom pose.
    entities = _geom_entities(data)
    for k in (0, 17, 29):
        d.qpos[:] = run.traces["qpos"][rows[k]]
        mujoco.mj_kinematics(model, d)
        for g in _visual_geoms(model):
            b = model.geom_bodyid[g]
            local = entities[record.geom_entity(model, g)].static
            if b == 0:  # the world body's geoms: world/<geom>
                p_body, R_body = np.zeros(3), np.eye(3)
            else:
                body = data[f"world/robot/{model.body(b).name}"]
                p_body = body.values["Transform3D:translation"][k]
                R_body = _quat_matrix(body.values["Transform3D:quaternion"][k])
            p = p_body + R_body @ local["Transform3D:translation"]
            R = R_body @ _quat_matrix(local["Transform3D:quaternion"])
            np.testing.assert_allclose(p, d.geom_xpos[g], atol=1e-6)
            np.testing.assert_allclose(R, d.geom_xmat[g].reshape(3, 3), atol=1e-6)


def test_tool_tip_trail_and_reference_path(data, robot, run) -> None:
    model = robot.model
    d = mujoco.MjData(model)
    site = model.site("tool_tip").id
    tips = []
    for q in run.traces["qpos"][::10]:
        d.qpos[:] = q
        mujoco.mj_kinematics(model, d)
        tips.append(d.site_xpos[site].copy())
    pos = data["world/tool_tip/position"]
    assert len(pos.sim_time) == 30
    np.testing.assert_allclose(pos.values["Points3D:positions"], tips, atol=1e-6)
    trail = data["world/tool_tip/trail"]  # 20 Hz, each row the whole trail so far
    strips = trail.values["LineStrips3D:strips"]
    assert len(trail.sim_time) == 6
    np.testing.assert_allclose(trail.sim_time, np.arange(6) * 0.05, atol=1e-12)
    for k, strip in enumerate(strips):
        np.testing.assert_allclose(
            np.asarray(strip).reshape(-1, 3), np.array(tips)[: 5 * k + 1 : 5], atol=1e-6
        )
    ref = np.asarray(data["world/reference_path"].static["LineStrips3D:strips"]).reshape(-1, 3)
    commanded = tm.s_path().tool_tip(run.traces["t"])
    assert len(ref) == 200
    np.testing.assert_allclose(ref[0], commanded[0], atol=1e-6)
    np.testing.assert_allclose(ref[-1], commanded[-1], atol=1e-6)
    # Within the run's own largest tool-tip error (every 10th tick of it; measured 2026-12-18:
    # 31.5 um of tip_max_um 36.2 um), plus the float32 the recording stores (1 um at 1 m).
    gap = np.max(np.linalg.norm(np.array(tips) - commanded[::10], axis=1))
    assert gap <= run.metrics["tip_max_um"] * 1e-6 + 1e-6


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance (m) of each point (K, 3) to the polyline through ``line`` (M, 3)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.einsum("mi,mi->m", ab, ab)
    dot = np.einsum("kmi,mi->km", points[:, None] - a[None], ab)
    u = np.divide(dot, length2, out=np.zeros_like(dot), where=length2 > 0)
    foot = a[None] + np.clip(u, 0.0, 1.0)[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None] - foot, axis=-1), axis=1)


def test_the_logged_trail_lies_on_the_logged_reference_path(data, run) -> None:
    # Both as the viewer gets them: the trail's last row (the whole trail) against the static
    # reference strip, within the run's tool-tip tracking error (well under 1 mm).
    trail = np.asarray(data["world/tool_tip/trail"].values["LineStrips3D:strips"][-1])
    ref = np.asarray(data["world/reference_path"].static["LineStrips3D:strips"]).reshape(-1, 3)
    assert len(trail.reshape(-1, 3)) > 1
    # Measured 2026-12-18: 11.0 um, below the run's largest tip error (36.2 um) as it must be
    # (the distance to the path is at most the distance to the commanded point).
    assert np.max(_distance_to_polyline(trail.reshape(-1, 3), ref)) <= (
        run.metrics["tip_max_um"] * 1e-6 + 1e-6
    )


def test_the_floor_lets_the_path_cut_below_it_show(robot) -> None:
    # The S path runs up to a few mm below the floor plane (the workpiece's surface), so the
    # viewer can only show it through a see-through floor.
    model = robot.model
    floor = model.geom("floor").id
    up = up_vector(model)
    tips = tm.s_path().tool_tip(np.linspace(0.0, tm.s_path().duration, 400))
    assert np.any(tips @ up < model.geom_pos[floor] @ up)
    colour = np.asarray(record.geom_archetype(model, floor).colors.as_arrow_array())
    assert (int(colour[0]) & 0xFF) < 255


def test_the_paths_tool_tip_is_where_the_commands_put_the_tool(run) -> None:
    # The recording draws the reference path passed in (the path's tool tip); the commands'
    # tool tip by the package's reference kinematics is the same point.
    rows = np.arange(0, N, 7)
    got = []
    r_A = None
    for theta in run.traces["theta_r"][rows]:
        r_A = forward_module(theta[:3] / TRIMULE.screw_ratio, r_A)
        got.append(wrist_frames(platform_pose(r_A), theta[3], theta[4]).tool_tip)
    want = tm.s_path().tool_tip(run.traces["t"][rows])
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_pid_run_has_no_sliding_entities(run, robot, tmp_path) -> None:
    traces = dict(run.traces)
    traces["s"] = np.full_like(traces["s"], np.nan)
    traces["epsilon"] = np.full_like(traces["epsilon"], np.nan)
    tip = tm.s_path().tool_tip(traces["t"][::30])
    path = write_run_recording(
        tmp_path / "pid.rrd", traces, run.metrics, robot.model, "pid", reference_tip=tip
    )
    data = read_recording(path)
    assert not [p for p in data if p.endswith(("/s", "/epsilon"))]
    assert set(data.under("joints")) | {"loop_closure"} == _run_entities(sliding=False)
    np.testing.assert_array_equal(data["joints/theta_2/torque"].scalars, traces["tau"][:, 1])
    ref = np.asarray(data["world/reference_path"].static["LineStrips3D:strips"]).reshape(-1, 3)
    np.testing.assert_allclose(ref, tip, atol=1e-6)


def test_bad_traces_raise_and_leave_no_file(run, robot, tmp_path) -> None:
    traces = dict(run.traces)
    del traces["tau"]
    with pytest.raises(InputError, match="tau"):
        write_run_recording(tmp_path / "bad.rrd", traces, run.metrics, robot.model, "bad")
    traces = dict(run.traces, qpos=run.traces["qpos"][:, :3])
    with pytest.raises(InputError, match="nq"):
        write_run_recording(tmp_path / "bad.rrd", traces, run.metrics, robot.model, "bad")
    assert not list(tmp_path.iterdir())


def _torque_check() -> TorqueCheck:
    rng = np.random.default_rng(1)
    t = np.arange(101) * 0.01
    plant = {p: rng.normal(size=(101, 3)) for p in ("locked_wrist", "full")}
    analytic = {
        (p, v): plant[p] + 1e-3 * rng.normal(size=(101, 3))
        for p in plant
        for v in ("exact", "paper")
    }
    return TorqueCheck(t, plant, analytic)


def test_torque_recording_holds_its_series(robot, tmp_path, rrd) -> None:
    check = _torque_check()
    path = write_torque_recording(tmp_path / "torques.rrd", check, robot.model)
    data = read_recording(path)
    assert data.application_id == "trimule-mj-torques" and data.name == "torque-check"
    assert data.recording_id != read_recording(rrd).recording_id  # two recordings, one process
    for plant, tau in check.plant.items():
        for i, motor in enumerate(MOTORS):
            e = data[f"torques/{plant}/{motor}/plant"]
            np.testing.assert_allclose(e.sim_time, check.t, atol=1e-12)
            np.testing.assert_array_equal(e.scalars, tau[:, i])
            for variant in ("exact", "paper"):
                analytic = check.analytic[(plant, variant)][:, i]
                np.testing.assert_array_equal(
                    data[f"torques/{plant}/{motor}/{variant}"].scalars, analytic
                )
                np.testing.assert_allclose(
                    data[f"torques/{plant}/{motor}/residual/{variant}"].scalars,
                    analytic - tau[:, i],
                    rtol=0,
                    atol=1e-12,
                )
    text = data["torques/summary"].static["TextDocument:text"]
    assert "locked_wrist" in text and "rel rms" in text
    rows = [line for line in text.splitlines() if line.startswith("| locked_wrist")]
    assert len(rows) == 2 * 3  # a row per variant and motor: a narrow table
    # The plant drawn wide in grey, the analytic torques thin and coloured over it.
    plant = data["torques/full/theta_1/plant"].static
    exact = data["torques/full/theta_1/exact"].static
    assert plant["SeriesLines:widths"] > exact["SeriesLines:widths"]
    assert plant["SeriesLines:colors"] != exact["SeriesLines:colors"]
    # The robot stands still at its keyframe: static body poses, one entity per visual geom.
    assert len(_geom_entities(data)) == len(_visual_geoms(robot.model))
    platform = data["world/robot/platform"]
    assert not len(platform.sim_time) and "Transform3D:translation" in platform.static


def test_torque_recording_without_model(tmp_path) -> None:
    data = read_recording(write_torque_recording(tmp_path / "t.rrd", _torque_check()))
    assert not data.under("world/robot")
    assert len(data["torques/full/theta_3/paper"].scalars) == 101


# ------------------------------------------------------------------------------------------
# trimule view
# ------------------------------------------------------------------------------------------
def _no_launch(*args, **kwargs):
    raise AssertionError(f"the viewer must not be launched: {args}")


def test_view_without_display_prints_the_command(rrd, tmp_path, monkeypatch, capsys) -> None:
    other = tmp_path / "other.rrd"
    other.write_bytes(rrd.read_bytes())
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "CI"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(viewer.subprocess, "call", _no_launch)
    assert view([rrd, other]) == 0
    out = capsys.readouterr().out
    assert "no display" in out
    assert f"rerun {rrd.resolve()} {other.resolve()}" in out
    assert "--web-viewer" in out and "trimule view --web" in out


def test_view_in_ci_never_launches(rrd, monkeypatch, capsys) -> None:
    monkeypatch.setenv("CI", "true")
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(viewer.subprocess, "call", _no_launch)
    assert view([rrd], web=True) == 0
    assert "no display (CI)" in capsys.readouterr().out


def test_view_with_a_display_opens_all_files_in_one_viewer(rrd, tmp_path, monkeypatch) -> None:
    other = tmp_path / "b.rrd"
    other.write_bytes(rrd.read_bytes())
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    calls = []
    monkeypatch.setattr(viewer.subprocess, "call", lambda cmd: calls.append(cmd) or 7)
    serve = viewer.Serve.of(None, _free_port(), _free_port())  # rerun's own may be taken here
    assert view([rrd, other], serve=serve) == 7
    assert view([rrd], web=True, serve=serve) == 7
    native, web = calls
    assert native[-2:] == [str(rrd.resolve()), str(other.resolve())]
    assert "--web-viewer" not in native and "--web-viewer" in web
    assert Path(native[0]).name == "rerun" or native[1:3] == ["-m", "rerun"]


def test_view_missing_file_names_it(rrd, tmp_path) -> None:
    missing = tmp_path / "nope.rrd"
    with pytest.raises(InputError, match="nope.rrd"):
        view([rrd, missing])
    with pytest.raises(InputError, match="no recordings"):
        view([])


def test_view_garbage_and_directories_are_refused(tmp_path) -> None:
    garbage = tmp_path / "garbage.rrd"
    garbage.write_text("this is not a recording\n")
    with pytest.raises(InputError, match="garbage.rrd"):
        view([garbage])
    with pytest.raises(InputError, match="not a recording file"):
        view([tmp_path])
    with pytest.raises(InputError, match="garbage.rrd"):
        read_recording(garbage)


def test_view_unreadable_file_names_it(rrd, tmp_path, monkeypatch) -> None:
    """A file the user may not read is refused naming it. Root (where CI runs) reads any
    file, so a mode of 0 proves nothing there: the operating system's refusal is made to
    happen at the read itself, which is what a user without the right meets."""
    from trimule_mj.record import viewer

    locked = tmp_path / "locked.rrd"
    locked.write_bytes(rrd.read_bytes())

    def refused(path: Path, n: int) -> bytes:
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(viewer, "_read_head", refused)
    with pytest.raises(InputError, match=rf"cannot read recording {locked}: Permission denied"):
        view([locked])
    if os.name == "posix" and os.geteuid() != 0:  # and for real, where the mode is honoured
        monkeypatch.undo()
        locked.chmod(0)
        try:
            with pytest.raises(InputError, match="locked.rrd"):
                view([locked])
        finally:
            locked.chmod(0o644)


def test_view_permission_error_names_the_file(rrd, tmp_path, monkeypatch) -> None:
    locked = tmp_path / "locked.rrd"
    locked.write_bytes(rrd.read_bytes())

    def refuse(path, n):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(viewer, "_read_head", refuse)  # as chmod 000 would (root ignores it)
    with pytest.raises(InputError, match="locked.rrd.*Permission denied"):
        view([locked])


SHAPES_MJCF = """
<mujoco>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
    <hfield name="hf" nrow="3" ncol="3" size="0.5 0.5 0.1 0.05" elevation="0 1 0 1 2 1 0 1 0"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <geom type="hfield" hfield="hf" pos="2 0 0"/>
    <body name="link" pos="0 0 1" euler="30 0 0">
      <joint type="hinge" axis="0 1 0"/>
      <geom name="ball" type="sphere" size="0.1" material="red"/>
      <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3" pos="0.3 0 0"/>
      <geom name="pill" type="capsule" fromto="0 0 0 0 0.4 0" size="0.05"/>
      <geom name="can" type="cylinder" size="0.05 0.2" pos="0 0 0.3"/>
      <geom name="crate" type="box" size="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2"/>
      <geom name="tetra" type="mesh" mesh="tet"/>
      <geom name="hidden" type="box" size="1 1 1" group="3"/>
      <body>
        <joint type="slide"/>
        <geom type="sphere" size="0.02"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_scene_follows_the_model_any_geom_type(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(SHAPES_MJCF)
    qpos = np.array([[0.0, 0.0], [0.3, 0.1], [0.6, 0.2]])
    t = np.array([0.0, 0.01, 0.02])
    with record.recording_file(tmp_path / "shapes.rrd", "shapes") as rec:
        paths = record.log_robot_scene(rec, model)
        record.log_body_poses(rec, model, qpos, t)
    data = read_recording(tmp_path / "shapes.rrd")
    assert len(paths) == len(_visual_geoms(model)) == model.ngeom - 1  # not the group-3 geom
    assert set(_geom_entities(data)) == set(paths)
    assert "world/robot/link/hidden" not in data
    kind = {
        p.rsplit("/", 1)[1]: {k.split(":")[0] for k in data[p].static} - {"Transform3D"}
        for p in paths
    }
    assert kind["floor"] == kind["crate"] == {"Boxes3D"}
    assert kind["ball"] == kind["egg"] == {"Ellipsoids3D"}
    assert kind["pill"] == {"Capsules3D"} and kind["can"] == {"Cylinders3D"}
    assert kind["tetra"] == kind["world_1"] == {"Mesh3D"}  # unnamed geoms: <body>_<k>
    assert "world/robot/body_2/body_2_0" in data  # unnamed body: body_<i>
    assert "world/floor" in data  # the world body's geoms: world/<geom>
    assert data["world/robot/link/ball"].static["Ellipsoids3D:colors"] == 0xFF0000FF  # material
    pill = data["world/robot/link/pill"].static
    np.testing.assert_allclose(pill["Capsules3D:lengths"], 0.4, rtol=1e-6)
    np.testing.assert_allclose(pill["Capsules3D:translations"], [0, 0, -0.2], atol=1e-7)
    np.testing.assert_allclose(
        data["world/robot/link/egg"].static["Ellipsoids3D:half_sizes"], [0.1, 0.2, 0.3], rtol=1e-6
    )
    assert len(data["world/robot/body_2"].sim_time) == 3


# ------------------------------------------------------------------------------------------
# trimule view: servers, ports, --compare
# ------------------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _with_display(monkeypatch) -> list[list[str]]:
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    calls: list[list[str]] = []
    monkeypatch.setattr(viewer.subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    return calls


def _flag(cmd: list[str], name: str) -> str:
    return cmd[cmd.index(name) + 1]


def test_view_command_line_binds_this_machine_unless_told(rrd, monkeypatch) -> None:
    calls = _with_display(monkeypatch)
    grpc, web = _free_port(), _free_port()
    assert cli.main(["view", str(rrd), "--port", str(grpc)]) == 0
    assert (
        cli.main(
            [
                "view",
                str(rrd),
                "--web",
                "--bind",
                "0.0.0.0",
                "--port",
                str(grpc),
                "--web-port",
                str(web),
            ]
        )
        == 0
    )
    native, served = calls
    assert _flag(native, "--bind") == "127.0.0.1" and _flag(native, "--port") == str(grpc)
    assert "--web-viewer-port" not in native and native[-1] == str(rrd.resolve())
    assert _flag(served, "--bind") == "0.0.0.0" and _flag(served, "--port") == str(grpc)
    assert _flag(served, "--web-viewer-port") == str(web) and "--web-viewer" in served


def test_view_refuses_a_busy_port_before_starting_the_viewer(rrd, monkeypatch, capsys) -> None:
    calls = _with_display(monkeypatch)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert cli.main(["view", str(rrd), "--port", str(port)]) == 2
        assert f"port {port} on 127.0.0.1 is in use (--port)" in capsys.readouterr().err
        free = str(_free_port())
        assert cli.main(["view", str(rrd), "--web", "--port", free, "--web-port", str(port)]) == 2
        assert f"port {port} on 127.0.0.1 is in use (--web-port)" in capsys.readouterr().err
    assert cli.main(["view", str(rrd), "--port", "70000"]) == 2
    assert calls == []


def test_compare_recording_overlays_every_runs_errors_and_torques(rrd, run, robot, tmp_path):
    traces = {k: np.asarray(v) for k, v in run.traces.items()}
    traces["e"] = 2.0 * traces["e"]
    other = write_run_recording(tmp_path / "b.rrd", traces, run.metrics, robot.model, "pid-b")
    out = write_compare_recording(tmp_path / "cmp.rrd", [rrd, other])
    data = read_recording(out)
    assert data.application_id == "trimule-mj-compare"
    first, second = read_recording(rrd), read_recording(other)
    for j in JOINT_NAMES:
        for leaf in COMPARED:
            for name, source in (("msmc-dis1-seed0", first), ("pid-b", second)):
                got, want = data[f"runs/{name}/joints/{j}/{leaf}"], source[f"joints/{j}/{leaf}"]
                np.testing.assert_array_equal(got.scalars, want.scalars)
                np.testing.assert_array_equal(got.sim_time_ns, want.sim_time_ns)
                assert got.static["SeriesLines:names"] == name
    assert not data.under("world") and not data.under("joints")
    bp = read_blueprint(out)
    views = {
        v["ViewBlueprint:display_name"]: k
        for k, v in bp.items()
        if "ViewBlueprint:display_name" in v
    }
    for j in JOINT_NAMES:
        for leaf, unit in (("error", "mrad"), ("torque", "N m")):
            query = bp[f"{views[f'{j} {leaf} ({unit})']}/ViewContents"]["ViewContents:query"]
            assert list(query) == [
                f"+ /runs/{r}/joints/{j}/{leaf}" for r in ("msmc-dis1-seed0", "pid-b")
            ]


def test_compare_refuses_what_is_not_two_runs(rrd, robot, tmp_path, monkeypatch, capsys) -> None:
    torques = write_torque_recording(tmp_path / "t.rrd", _torque_check())
    with pytest.raises(InputError, match="two or more"):
        write_compare_recording(tmp_path / "c.rrd", [rrd])
    with pytest.raises(InputError, match="not a run recording.*t.rrd"):
        write_compare_recording(tmp_path / "c.rrd", [rrd, torques])
    assert not (tmp_path / "c.rrd").exists()
    calls = _with_display(monkeypatch)
    out = tmp_path / "given.rrd"
    assert (
        cli.main(
            [
                "view",
                "--compare",
                str(rrd),
                str(rrd),
                "--out",
                str(out),
                "--port",
                str(_free_port()),
            ]
        )
        == 0
    )
    assert calls[0][-1] == str(out.resolve())
    assert set(read_recording(out).under("runs")) >= {
        "runs/msmc-dis1-seed0/joints/theta_1/error",
        "runs/msmc-dis1-seed0-2/joints/theta_1/error",
    }
    assert cli.main(["view", str(rrd), "--out", str(out)]) == 2
