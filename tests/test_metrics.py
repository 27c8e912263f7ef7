"""Tool-tip metrics: the plant's tip from MuJoCo's forward kinematics against the path's."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from trimule_mj.path.motion import s_path
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
from trimule_mj.sim.outputs import write_run_outputs
from trimule_mj.sim.tooltip import axis_angle, distance_to_polyline


@pytest.fixture(scope="module")
def written_run(robot, tmp_path_factory):
    trajectory = s_path()
    result = run_closed_loop(robot, trajectory, RunSpec("smc", "dis1", 3, duration=0.4))
    out = tmp_path_factory.mktemp("run") / "smc"
    write_run_outputs(result, out)
    return trajectory, out


def test_tool_tip_metrics_equal_an_independent_computation(robot, written_run) -> None:
    trajectory, out = written_run
    metrics = json.loads((out / "metrics.json").read_text())
    traces = np.load(out / "traces.npz")
    # Independently: mj_forward (not mj_kinematics) of each recorded qpos on a fresh MjData.
    data = mujoco.MjData(robot.model)
    site = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_SITE, "tool_tip")
    tip = np.empty((len(traces["t"]), 3))
    axis = np.empty_like(tip)
    for k, q in enumerate(traces["qpos"]):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(robot.model, data)
        tip[k] = data.site_xpos[site]
        axis[k] = data.site_xmat[site].reshape(3, 3) @ np.array([0.0, 0.0, 1.0])
    ref = np.array([trajectory.tool_tip(t) for t in traces["t"]]).reshape(-1, 3)
    np.testing.assert_allclose(traces["tip"], tip, atol=1e-12)
    np.testing.assert_allclose(traces["tip_r"], ref, atol=1e-12)
    err = np.linalg.norm(tip - ref, axis=1)
    assert abs(metrics["tip_rmse_um"] * 1e-6 - np.sqrt(np.mean(err**2))) < 1e-9
    assert abs(metrics["tip_max_um"] * 1e-6 - np.max(err)) < 1e-9
    tilt = np.arccos(np.clip(axis @ trajectory.tool_axis, -1.0, 1.0))
    assert abs(metrics["axis_rmse_urad"] * 1e-6 - np.sqrt(np.mean(tilt**2))) < 1e-9
    # The contour error is the distance to the curve: never above the same-instant error.
    assert 0.0 < metrics["contour_rmse_um"] <= metrics["tip_rmse_um"]
    assert metrics["contour_max_um"] <= metrics["tip_max_um"] + 1e-9


def test_contour_error_against_brute_force_on_the_path(written_run) -> None:
    trajectory, out = written_run
    traces = np.load(out / "traces.npz")
    metrics = json.loads((out / "metrics.json").read_text())
    # Brute force: every segment of a finer polyline (0.02 ms) over the run's time span and
    # a margin, no k-d tree.
    fine_t = np.arange(0.0, traces["t"][-1] + 0.05, 2e-5)
    fine = trajectory.tool_tip(fine_t)
    a, b = fine[:-1], fine[1:]
    ab = b - a
    ll = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    dist = np.empty(len(traces["t"]))
    for k, p in enumerate(traces["tip"]):
        u = np.clip(np.einsum("ij,ij->i", p - a, ab) / ll, 0.0, 1.0)
        dist[k] = np.min(np.linalg.norm(p - (a + u[:, None] * ab), axis=1))
    assert abs(metrics["contour_rmse_um"] * 1e-6 - np.sqrt(np.mean(dist**2))) < 1e-9
    assert abs(metrics["contour_max_um"] * 1e-6 - np.max(dist)) < 1e-9


def test_distance_to_polyline_on_a_circle() -> None:
    phi = np.linspace(0.0, np.pi, 20001)
    radius = 0.05
    circle = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros_like(phi)])
    rng = np.random.default_rng(1)
    angles = rng.uniform(0.2, np.pi - 0.2, 200)
    offsets = rng.uniform(-2e-4, 2e-4, 200)
    z = rng.uniform(-1e-4, 1e-4, 200)
    r = radius + offsets
    points = np.column_stack([r * np.cos(angles), r * np.sin(angles), z])
    expected = np.hypot(offsets, z)
    # The chords sit inside the circle by at most their sag, radius (1 - cos(dphi / 2)).
    sag = radius * (1.0 - np.cos(0.5 * (phi[1] - phi[0])))
    np.testing.assert_allclose(distance_to_polyline(points, circle), expected, atol=sag + 1e-15)


def test_axis_angle() -> None:
    t = np.array([0.0, 0.0, 1.0])
    a = np.array([[0.0, np.sin(1e-5), np.cos(1e-5)], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    np.testing.assert_allclose(axis_angle(a, t), [1e-5, np.pi / 2, np.pi], rtol=1e-12)
