"""Closed-loop runs in MuJoCo's control callback: tracking, determinism, failures, CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.control import bundled_gains_path, load_gains
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

SHORT = 2.0


@pytest.fixture(scope="module")
def s_path() -> tm.Trajectory:
    return tm.s_path()


@pytest.mark.parametrize("controller", ["pid", "smc", "msmc"])
def test_two_second_run_tracks_the_path_start(robot, s_path, controller: str) -> None:
    result = run_closed_loop(robot, s_path, RunSpec(controller, "dis1", 3, duration=SHORT))
    tr, m = result.traces, result.metrics
    assert tr["t"].shape == (2000,) and tr["e"].shape == (2000, 5)
    # Measured 2026-12-18 (dis1, seed 3, 2 s): max |e| PID 5.8e-2 rad (its start transient),
    # SMC 9.4e-3, MSMC 4.7e-3; wrist RMSE 1.8e-5 to 2.8e-5 rad; loops closed to 4.8e-8 m.
    # Bounds: 1.5 times the measured value (the noise is seeded: only a change of the code
    # moves them), so a law tracking twice as badly fails.
    bound = {"pid": 0.087, "smc": 0.014, "msmc": 0.0071}[controller]
    assert max(m["max_abs_err_rad"]) < bound, m["max_abs_err_rad"]
    assert max(m["wrist_rmse_rad"]) < 4.2e-5
    assert m["loop_closure_max_m"] < 1e-7
    assert np.all(np.abs(tr["tau"][:, :3]) <= robot.params.motor_torque_limit)
    assert mujoco.get_mjcb_control() is None


def test_same_seed_same_bits_other_seed_differs(robot, s_path) -> None:
    a = run_closed_loop(robot, s_path, RunSpec("msmc", "dis1", 5, duration=0.3)).traces
    b = run_closed_loop(robot, s_path, RunSpec("msmc", "dis1", 5, duration=0.3)).traces
    c = run_closed_loop(robot, s_path, RunSpec("msmc", "dis1", 6, duration=0.3)).traces
    for key in ("theta", "tau", "e", "disturbance", "qpos"):
        assert np.array_equal(a[key], b[key]), key
    assert not np.array_equal(a["disturbance"], c["disturbance"])
    assert not np.array_equal(a["theta"], c["theta"])


def test_dis2_damping_goes_into_a_copy_of_the_plant(robot, s_path) -> None:
    before = robot.model.dof_damping.copy()
    run_closed_loop(robot, s_path, RunSpec("msmc", "dis2", 0, duration=0.1))
    assert np.array_equal(robot.model.dof_damping, before)


def test_a_result_carries_the_model_it_stepped(robot, s_path) -> None:
    # The plant the run stepped, not the robot's: dis2's damping is in it (the robot's model
    # keeps none), a servo drive's timestep and rotors too; its qpos indexes the traces'.
    dis2 = run_closed_loop(robot, s_path, RunSpec("msmc", "dis2", 0, duration=0.01))
    assert dis2.model is not None and dis2.model is not robot.model
    assert np.any(dis2.model.dof_damping != robot.model.dof_damping)
    servo = tm.simulate("pid", disturbance="dis0", duration=0.01, drive="servo")
    assert servo.model is not None and servo.model.opt.timestep == 6.25e-5
    assert servo.traces["qpos"].shape[1] == servo.model.nq > robot.model.nq


def test_diverging_gains_fail_cleanly_and_remove_the_callback(robot, s_path) -> None:
    # A limp PID cannot hold the platform: it falls under gravity until the error passes the
    # divergence bound (torque saturation keeps every stiff gain set bounded on this plant).
    gains = load_gains(bundled_gains_path("pid")).with_active(
        kp=[1e-6] * 3, ki=[0.0] * 3, kd=[1e-6] * 3
    )
    spec = RunSpec("pid", "dis0", 0, duration=1.0, gains=gains, name="limp")
    message = r"run limp diverged: \|e\| beyond 50.0 rad .* at t = "
    with pytest.raises(tm.SimulationError, match=message):
        run_closed_loop(robot, s_path, spec)
    assert mujoco.get_mjcb_control() is None


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "trimule_mj.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_run_writes_metrics_and_traces(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _cli(
        "run",
        "--controller",
        "smc",
        "--disturbance",
        "dis2",
        "--seed",
        "4",
        "--duration",
        "0.2",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    keys = {
        "controller",
        "disturbance",
        "seed",
        "rmse_rad",
        "rmse_rad_all",
        "max_abs_err_rad",
        "wrist_rmse_rad",
        "loop_closure_max_m",
        "sim_time_s",
        "wall_time_s",
        "realtime_factor",
        "setup_wall_s",
        "stepping_wall_s",
        "startup_s",
        "recording_wall_s",
    }
    assert keys <= set(metrics)
    # 0.2 s is inside the 0.5 s the chattering index skips: absent, with its reason.
    assert "chattering" not in metrics and "chattering" in metrics["undefined"]
    # The run's parts: set-up and stepping inside wall_time_s; start-up and recording outside.
    assert 0 < metrics["setup_wall_s"] + metrics["stepping_wall_s"] < metrics["wall_time_s"]
    assert metrics["startup_s"] >= 0 and metrics["recording_wall_s"] > 0
    assert (metrics["controller"], metrics["disturbance"], metrics["seed"]) == ("smc", "dis2", 4)
    traces = np.load(out / "traces.npz")
    assert traces["t"].shape == (200,)
    assert (out / "run.rrd").stat().st_size > 10_000
    np.testing.assert_allclose(
        np.sqrt(np.mean(traces["e"][:, :3] ** 2)), metrics["rmse_rad_all"], rtol=1e-12
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controller", "lqr"], "invalid choice: 'lqr'"),
        (["--seed", "-1"], "must be non-negative, got -1"),
        (["--duration", "0"], "must be a positive number of seconds, got 0"),
        (["--gains", "missing.toml"], "gain file not found: missing.toml"),
    ],
)
def test_cli_run_bad_arguments_exit_2_and_leave_nothing(tmp_path: Path, args, message) -> None:
    out = tmp_path / "run"
    proc = _cli("run", *args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_cli_run_bad_gain_file_names_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(bundled_gains_path("msmc").read_text().replace("delta = [", "delta = [-"))
    delta = load_gains(bundled_gains_path("msmc")).active["delta"]
    out = tmp_path / "run"
    proc = _cli("run", "--gains", str(bad), "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    expected = f"active.delta = [{-delta[0]}, {delta[1]}, {delta[2]}]: expected 3 positive numbers"
    assert expected in proc.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("duration", "expected"),
    [("0.0004", "expected at least one control tick (0.001 s)"), ("1e9", "would need")],
)
def test_cli_run_duration_outside_its_bounds_is_exit_2(
    tmp_path: Path, duration: str, expected: str
) -> None:
    out = tmp_path / "run"
    proc = _cli("run", "--duration", duration, "--no-rrd", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert expected in proc.stderr and "duration" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists() and not list(tmp_path.glob(".run-partial-*"))


def test_cli_run_no_rrd_and_view(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _cli("run", "--duration", "0.1", "--no-rrd", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        ".trimule-output",
        "metrics.json",
        "traces.npz",
    ]
    proc = _cli("view", str(tmp_path / "missing.rrd"), cwd=tmp_path)
    assert proc.returncode == 2 and "missing.rrd" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_metrics_on_synthetic_traces() -> None:
    from trimule_mj.sim.closed_loop import compute_metrics

    t = np.arange(2000) * 1e-3
    e = np.zeros((2000, 5))
    e[:, 0] = 0.01 * np.sin(2 * np.pi * t)  # rms 0.01 / sqrt(2)
    e[500, 1] = -0.3  # a negative peak
    e[:, 3] = 2e-3  # wrist
    tau = np.zeros((2000, 5))
    tau[:, 0] = np.where((np.arange(2000) // 10) % 2, 1.0, -1.0)  # flips every 10 ms
    tau[:100, 1] = 5.0 * np.arange(100)  # a ramp inside the skipped 0.5 s
    traces = {"t": t, "e": e, "tau": tau, "loop_closure": np.full(2000, 2e-8)}
    m = compute_metrics(traces, RunSpec("smc", "dis1", 0), wall=0.5)
    np.testing.assert_allclose(m["rmse_rad"][0], 0.01 / np.sqrt(2), rtol=1e-3)
    assert m["max_abs_err_rad"] == [pytest.approx(0.01, rel=1e-3), 0.3, 0.0]
    np.testing.assert_allclose(m["rmse_rad_all"], np.sqrt(np.mean(e[:, :3] ** 2)), rtol=1e-15)
    np.testing.assert_allclose(m["wrist_rmse_rad"], [2e-3, 0.0], rtol=1e-12)
    # Motor 1: 150 flips of 2 N m in the 1.499 s after the skip; motor 2's ramp is skipped.
    flips = np.count_nonzero(np.diff(tau[t >= 0.5, 0]))
    assert m["chattering"][0] == pytest.approx(2.0 * flips / (t[-1] - 0.5), rel=1e-12)
    assert m["chattering"][1] == 0.0 and m["chattering"][2] == 0.0
    assert m["loop_closure_max_m"] == 2e-8
    assert m["sim_time_s"] == 2.0 and m["realtime_factor"] == 4.0


def test_dis2_damping_values_on_the_plant_copy(robot) -> None:
    import copy

    from trimule_mj.plant.disturbance import MOTOR_DAMPING, WRIST_DAMPING, make_disturbance

    model = copy.copy(robot.model)
    make_disturbance("dis2", np.zeros(1), 0).apply_to_model(model, robot)
    s = robot.params.screw_ratio
    np.testing.assert_allclose(
        model.dof_damping[robot.actuated_dof[:3]], MOTOR_DAMPING * s**2, rtol=1e-15
    )
    np.testing.assert_array_equal(model.dof_damping[robot.actuated_dof[3:]], WRIST_DAMPING)
    others = np.setdiff1d(np.arange(model.nv), robot.actuated_dof)
    assert np.all(model.dof_damping[others] == 0)
    assert MOTOR_DAMPING == 0.01 and WRIST_DAMPING == 0.5  # docs/specification.md section 6


def test_every_mujoco_warning_is_counted_and_any_fails_the_run(
    robot: tm.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    from trimule_mj.sim import stepping
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    spec = RunSpec("msmc", "dis1", 0, duration=0.3)
    result = run_closed_loop(robot, tm.s_path(), spec)
    names = {w.name for w in stepping.WARNINGS}
    assert "mjWARN_BADCTRL" in names and "mjWARN_INERTIA" in names and len(names) >= 7
    assert result.metrics["mujoco_warnings"] == {w.name: 0 for w in stepping.WARNINGS}
    # A warning other than the bad acceleration (here: a bad control, as MuJoCo would count
    # it) ends the run, named.
    import mujoco

    real_step = mujoco.mj_step

    def step_with_bad_ctrl(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        real_step(m, d, nstep)
        d.warning[mujoco.mjtWarning.mjWARN_BADCTRL].number = 1  # MuJoCo's own counter

    monkeypatch.setattr(stepping.mujoco, "mj_step", step_with_bad_ctrl)
    with pytest.raises(tm.SimulationError, match=r"MuJoCo raised mjWARN_BADCTRL \(1 time\)"):
        run_closed_loop(robot, tm.s_path(), spec)
    monkeypatch.undo()

    assert mujoco.get_mjcb_control() is None


@pytest.mark.parametrize("plant", ["nominal", "cad"])
def test_cli_run_loads_the_robot_once_validates_once_and_records_the_simulated_plant(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, plant: str
) -> None:
    from trimule_mj import cli
    from trimule_mj.plant.robot import plant_model
    from trimule_mj.record import outputs
    from trimule_mj.sim import closed_loop

    calls = {"load_robot": 0, "validate_spec": 0}
    real_load, real_validate = tm.load_robot, closed_loop.validate_spec

    def load_robot(*args, **kwargs):
        calls["load_robot"] += 1
        return real_load(*args, **kwargs)

    def validate_spec(*args, **kwargs):
        calls["validate_spec"] += 1
        return real_validate(*args, **kwargs)

    recorded = []
    monkeypatch.setattr(tm, "load_robot", load_robot)
    monkeypatch.setattr(closed_loop, "validate_spec", validate_spec)
    monkeypatch.setattr(
        outputs,
        "write_run_outputs",
        lambda result, out, model, tips, trajectory: recorded.append(model),
    )
    spec = closed_loop.RunSpec("pid", "dis0", 0, duration=0.01, plant=plant)
    closed_loop.run_closed_loop(real_load(), tm.s_path(), spec)
    assert calls["validate_spec"] == 1  # a run checks its spec once
    calls["validate_spec"] = 0
    argv = [
        "run",
        "--controller",
        "pid",
        "--disturbance",
        "dis0",
        "--duration",
        "0.01",
        "--plant",
        plant,
        "--out",
        str(tmp_path / "run"),
    ]
    assert cli.main(argv) == 0
    assert calls == {"load_robot": 1, "validate_spec": 1}
    (model,) = recorded
    expected = real_load().model if plant == "nominal" else plant_model(tm.TRIMULE, "cad")
    assert model.nbody == expected.nbody
    np.testing.assert_array_equal(model.body_ipos, expected.body_ipos)
    np.testing.assert_array_equal(model.body_mass, expected.body_mass)
