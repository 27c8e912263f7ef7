"""Tool-tip metrics: the plant's tip from MuJoCo's forward kinematics against the path's."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.path.motion import s_path
from trimule_mj.path.programs import bundled_program_path
from trimule_mj.record.outputs import write_run_outputs
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
from trimule_mj.sim.outputs import TRACE_KEYS
from trimule_mj.sim.run_metrics import compute_metrics
from trimule_mj.sim.tooltip import axis_angle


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
    # The same definitions from independent kinematics: the tips agree to 1e-12 m (above), so
    # the errors to 1e-11 m = 1e-5 um (1e-9 m absolute left room for a scale error of 25 ppm).
    assert metrics["tip_rmse_um"] == pytest.approx(1e6 * np.sqrt(np.mean(err**2)), abs=1e-5)
    assert metrics["tip_max_um"] == pytest.approx(1e6 * np.max(err), abs=1e-5)
    tilt = np.arccos(np.clip(axis @ trajectory.tool_axis, -1.0, 1.0))
    assert metrics["axis_rmse_urad"] == pytest.approx(1e6 * np.sqrt(np.mean(tilt**2)), abs=1e-5)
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
    # Regression bound (2026-12-18): the 0.02 ms polyline and the exact distance agree within
    # 2e-11 m here (its chords sag below the arcs); 1e-9 m let a 25 ppm scale error through.
    assert abs(metrics["contour_rmse_um"] * 1e-6 - np.sqrt(np.mean(dist**2))) < 2e-11
    assert abs(metrics["contour_max_um"] * 1e-6 - np.max(dist)) < 2e-11


def test_exact_distance_to_arcs_and_lines() -> None:
    from trimule_mj.path.geometry import Arc, Line

    rng = np.random.default_rng(1)
    for sweep in (2.5, -2.5):
        arc = Arc((0.01, -0.02), 0.05, 0.3, sweep)
        # Points along rays through the arc: the radial offset is the distance.
        turned = rng.uniform(0.01, 2.49, 200)
        phi = 0.3 + np.sign(sweep) * turned
        r = 0.05 + rng.uniform(-2e-3, 2e-3, 200)
        points = np.asarray(arc.center) + r[:, None] * np.column_stack([np.cos(phi), np.sin(phi)])
        np.testing.assert_allclose(arc.distance(points), np.abs(r - 0.05), atol=1e-15)
        # Beyond either end: the nearer end point.
        phi_out = 0.3 + np.sign(sweep) * rng.uniform(2.6, 6.2, 200)
        points = np.asarray(arc.center) + 0.05 * np.column_stack([np.cos(phi_out), np.sin(phi_out)])
        ends = np.stack([arc.point_at_angle(arc.start_angle), arc.point_at_angle(arc.end_angle)])
        brute = np.min(np.linalg.norm(points[:, None] - ends[None], axis=2), axis=1)
        np.testing.assert_allclose(arc.distance(points), brute, rtol=1e-12)
    line = Line((0.0, 0.0), (0.03, 0.04))
    pts = np.array([[0.015, 0.02], [0.0, 0.01], [-0.03, -0.04], [0.06, 0.08]])
    np.testing.assert_allclose(line.distance(pts), [0.0, 0.006, 0.05, 0.05], atol=1e-15)


def test_contour_distance_against_a_dense_sampling_of_the_path() -> None:
    # Points near the S path, in and out of its plane: the exact distance against the closest
    # of 200 000 curve points (their spacing bounds the brute force's own error).
    trajectory = s_path()
    rng = np.random.default_rng(2)
    s = rng.uniform(0.0, trajectory.length, 100)
    base = trajectory.to_global(trajectory.path.evaluate(s)[0])
    points = base + rng.normal(scale=1e-4, size=base.shape)
    dense_s = np.linspace(0.0, trajectory.length, 200_001)
    dense = trajectory.to_global(trajectory.path.evaluate(dense_s)[0])
    spacing = trajectory.length / 200_000
    brute = np.array([np.min(np.linalg.norm(dense - p, axis=1)) for p in points])
    exact = trajectory.contour_distance(points)
    assert np.all(exact <= brute + 1e-15)
    # The nearest sample is within half a spacing of the closest point.
    assert np.all(brute - exact <= spacing / 2)
    assert np.median(brute - exact) < 1e-8


def test_axis_angle() -> None:
    t = np.array([0.0, 0.0, 1.0])
    a = np.array([[0.0, np.sin(1e-5), np.cos(1e-5)], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    np.testing.assert_allclose(axis_angle(a, t), [1e-5, np.pi / 2, np.pi], rtol=1e-12)


def test_joint_metrics_equal_their_definitions(robot) -> None:
    """RMSE, max |e|, wrist RMSE and chattering recomputed here, motor by motor, from the
    traces with plain loops (docs/metrics.md's definitions), not the package's numpy."""
    from trimule_mj.sim.metrics import CHATTER_SKIP

    run = run_closed_loop(robot, s_path(), RunSpec("smc", "dis1", 3, duration=1.0))
    m, tr = run.metrics, run.traces
    e, tau, t = tr["e"], tr["tau"], tr["t"]
    n = len(t)
    for i in range(3):
        assert m["rmse_rad"][i] == pytest.approx(
            math.sqrt(sum(e[k, i] ** 2 for k in range(n)) / n), rel=1e-12
        )
        assert m["max_abs_err_rad"][i] == max(abs(e[k, i]) for k in range(n))
        kept = [k for k in range(n) if t[k] >= CHATTER_SKIP]
        variation = sum(abs(tau[kept[j + 1], i] - tau[kept[j], i]) for j in range(len(kept) - 1))
        assert m["chattering"][i] == pytest.approx(
            variation / (t[kept[-1]] - t[kept[0]]), rel=1e-12
        )
    for j in range(2):
        assert m["wrist_rmse_rad"][j] == pytest.approx(
            math.sqrt(sum(e[k, 3 + j] ** 2 for k in range(n)) / n), rel=1e-12
        )
    everything = [e[k, i] ** 2 for k in range(n) for i in range(3)]
    assert m["rmse_rad_all"] == pytest.approx(
        math.sqrt(sum(everything) / len(everything)), rel=1e-12
    )
    # The three motors differ (the definitions above are per motor, not a shared number).
    assert len(set(m["rmse_rad"])) == 3 and len(set(m["chattering"])) == 3


def test_a_run_too_short_for_the_chattering_index_has_none_and_says_why(robot, tmp_path) -> None:
    """The index skips the first 0.5 s: a 0.3 s run has no value (not 0.0), and metrics.json
    says why in ``undefined``."""
    from trimule_mj.sim.metrics import CHATTER_SKIP
    from trimule_mj.sim.run_metrics import CHATTERING_UNDEFINED

    run = run_closed_loop(robot, s_path(), RunSpec("smc", "dis1", 3, duration=0.3))
    assert "chattering" not in run.metrics
    assert run.metrics["undefined"]["chattering"] == CHATTERING_UNDEFINED
    assert f"first {CHATTER_SKIP} s" in CHATTERING_UNDEFINED
    write_run_outputs(run, tmp_path / "short")
    written = json.loads((tmp_path / "short" / "metrics.json").read_text())
    assert "chattering" not in written
    assert written["undefined"]["chattering"] == CHATTERING_UNDEFINED
    # traces.npz holds every trace of the run, one row per tick, bit for bit.
    with np.load(tmp_path / "short" / "traces.npz") as traces:
        assert set(traces.files) == {k for k in TRACE_KEYS if k in run.traces}
        for k in traces.files:
            assert len(traces[k]) == len(run.traces["t"]) == 300, k
            assert traces[k].dtype == run.traces[k].dtype, k
            assert traces[k].tobytes() == np.ascontiguousarray(run.traces[k]).tobytes(), k


def test_the_chattering_index_needs_two_ticks_after_its_skip() -> None:
    from trimule_mj.sim.closed_loop import compute_metrics
    from trimule_mj.sim.run_metrics import chattering_index

    rng = np.random.default_rng(4)
    for n, defined in ((500, False), (501, False), (502, True), (503, True)):
        t = np.arange(n) * 1e-3  # t = 0.5 s is tick 500: kept from there on
        tau = rng.normal(size=(n, 5))
        index = chattering_index(tau[:, :3], t)
        traces = {"t": t, "e": np.zeros((n, 5)), "tau": tau, "loop_closure": np.zeros(n)}
        m = compute_metrics(traces, RunSpec("smc", "dis1", 0), wall=0.1)
        assert ("chattering" in m) is defined and (index is not None) is defined
        assert ("chattering" in m.get("undefined", {})) is not defined
        if defined:
            kept = tau[500:, :3]
            expected = np.abs(np.diff(kept, axis=0)).sum(axis=0) / (t[-1] - t[500])
            np.testing.assert_allclose(m["chattering"], expected, rtol=1e-12)


def test_a_run_on_another_plant_is_named_after_it(tmp_path, capsys) -> None:
    """``trimule run --plant cad`` and ``simulate(plant="cad")`` name the run with its plant
    (the nominal plant's name stays out), and metrics.json records it."""
    import trimule_mj as tm
    from trimule_mj.cli import main

    out = tmp_path / "st-cad"
    argv = ["run", "--controller", "st_smc", "--plant", "cad", "--duration", "0.02"]
    assert main([*argv, "--no-rrd", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("st_smc-dis1-cad-seed0: ")
    assert json.loads((out / "metrics.json").read_text())["plant"] == "cad"
    cad = tm.simulate("st_smc", plant="cad", duration=0.02, seed=2)
    assert cad.spec.label() == "st_smc-dis1-cad-seed2" and cad.metrics["plant"] == "cad"
    nominal = tm.simulate("st_smc", duration=0.02, seed=2)
    assert nominal.spec.label() == "st_smc-dis1-seed2"


def test_tool_tip_metrics_from_qpos_equal_the_recorded_tip() -> None:
    """The fallback (stored traces: the tool tip recomputed from qpos by MuJoCo's kinematics)
    gives the tool-tip metrics the run computed from the tip its ticks recorded."""
    robot, path = tm.load_robot(), tm.s_path()
    spec = RunSpec("msmc", "dis1", 0, duration=1.0)
    run = run_closed_loop(robot, path, spec)
    again = compute_metrics(dict(run.traces), spec, 1.0, robot.model, path)
    for key in ("tip_rmse_um", "tip_max_um", "contour_rmse_um", "contour_max_um", "axis_rmse_urad"):
        assert again[key] == pytest.approx(run.metrics[key], rel=1e-12), key


def test_docs_metrics_table_is_the_declaration() -> None:
    """docs/metrics.md's table of keys is :func:`metrics_markdown` of METRICS, line for line
    (``scripts/metrics_table.py`` rewrites it)."""
    from pathlib import Path

    from trimule_mj.sim.metrics import METRICS_TABLE_BEGIN, with_metrics_table

    text = (Path(__file__).resolve().parents[1] / "docs" / "metrics.md").read_text()
    assert text.count(METRICS_TABLE_BEGIN) == 1
    assert with_metrics_table(text) == text


def test_a_key_metrics_json_does_not_declare_is_refused() -> None:
    from trimule_mj.sim.metrics import check_declared

    check_declared({"rmse_rad_all": 0.1, "blocks": []})
    with pytest.raises(AssertionError, match=r"not declared.*'rmse_all'"):
        check_declared({"rmse_rad_all": 0.1, "rmse_all": 0.1})


def test_every_key_of_every_kind_of_run_is_declared_and_every_constant_one_present() -> None:
    """A servo-drive run with a settled start (screw ripple, steady metrics) and a part
    program's short run (blocks, steady metrics undefined): every key is in METRICS, every key
    it declares as always present is there, and the readers derived from the declaration take
    them (the study's flat columns, the seed statistics)."""
    from trimule_mj.experiments.seeds import scalar_metrics
    from trimule_mj.experiments.study.columns import METRIC_COLUMNS
    from trimule_mj.experiments.study.execution import flatten_metrics
    from trimule_mj.sim.metrics import METRIC, METRICS, over_seeds

    servo = tm.simulate("pid", duration=0.6, settle=0.02, drive="servo", progress=False).metrics
    program = tm.simulate(
        "msmc", path=tm.load_program(bundled_program_path("s_path.nc")), duration=0.2
    ).metrics
    always = {m.key for m in METRICS if not m.when}
    for metrics in (servo, program):
        assert set(metrics) <= set(METRIC)
        assert always <= set(metrics), sorted(always - set(metrics))
        flat = flatten_metrics(metrics)
        numbers = [c for c in flat if not c.startswith("mujoco_warnings.")]
        assert set(numbers) <= set(METRIC_COLUMNS), sorted(set(numbers) - set(METRIC_COLUMNS))
        seeds = scalar_metrics(metrics)
        assert list(seeds) == [m.key for m in over_seeds() if m.key in metrics]
    assert "screw_ripple_N" in servo and "screw_ripple_N.3" in flatten_metrics(servo)
    assert "rmse_rad_all_steady" in servo and "blocks" in program
    assert "rmse_rad_all_steady" not in program and "steady metrics" in program["undefined"]
    assert scalar_metrics(servo)["max_abs_err_rad"] == max(servo["max_abs_err_rad"])
    assert scalar_metrics(servo)["screw_ripple_N"] == float(np.mean(servo["screw_ripple_N"]))
