"""A settled start: the path's first pose held, the law running, before the motion; the hold
in the traces (negative times, marked) and out of the metrics; steady metrics after 0.5 s."""

from __future__ import annotations

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
from trimule_mj.sim.metrics import STEADY_AFTER

SETTLE = 0.5
DURATION = 1.0


@pytest.fixture(scope="module")
def pair() -> tuple[tm.RunResult, tm.RunResult]:
    rest = tm.simulate("pid", disturbance="dis1", seed=4, duration=DURATION)
    settled = tm.simulate("pid", disturbance="dis1", seed=4, duration=DURATION, settle=SETTLE)
    return rest, settled


def test_the_hold_comes_first_at_negative_times_and_is_marked(pair) -> None:
    rest, settled = pair
    tr, hold = settled.traces, int(round(SETTLE / 1e-3))
    assert len(tr["t"]) == hold + len(rest.traces["t"])
    np.testing.assert_allclose(tr["t"][:hold], (np.arange(hold) - hold) * 1e-3, atol=1e-15)
    assert np.array_equal(tr["t"][hold:], rest.traces["t"])
    assert tr["settling"].sum() == hold and tr["settling"][:hold].all()
    # Held at the first pose, at rest; the motion's reference is the unsettled run's.
    assert np.all(tr["theta_r"][:hold] == rest.traces["theta_r"][0])
    assert not tr["theta_r_dot"][:hold].any() and not tr["theta_r_ddot"][:hold].any()
    assert np.array_equal(tr["theta_r"][hold:], rest.traces["theta_r"])
    # The motion meets the same noise with or without the hold (paired comparisons hold).
    assert np.array_equal(tr["disturbance"][hold:], rest.traces["disturbance"])
    assert tr["disturbance"][:hold].std() > 0  # the noise acts through the hold too
    assert settled.spec.label() == "pid-dis1-settle0.5s-seed4"


def test_the_metrics_judge_the_motion_only(pair) -> None:
    rest, settled = pair
    m, tr = settled.metrics, settled.traces
    motion = ~tr["settling"]
    e = tr["e"][motion, :3]
    assert m["rmse_rad_all"] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    assert m["max_abs_err_rad"] == np.max(np.abs(e), axis=0).tolist()
    assert m["sim_time_s"] == pytest.approx(DURATION) and m["settle_s"] == SETTLE
    assert rest.metrics["settle_s"] == 0.0


def test_the_hold_takes_up_gravity_so_pids_start_transient_goes(pair) -> None:
    """PID has no gravity model: from rest its integrator must first take up the load, a
    transient of 0.06 rad; held first, it has. Measured 2026-12-18 (dis1, seed 4, 1 s): max |e|
    6.2e-2 rad from rest, 7.8e-3 settled; after 0.5 s the two runs agree to 1e-11 rad RMSE."""
    rest, settled = pair
    assert max(settled.metrics["max_abs_err_rad"]) < 0.25 * max(rest.metrics["max_abs_err_rad"])
    assert settled.metrics["rmse_rad_all_steady"] == pytest.approx(
        rest.metrics["rmse_rad_all_steady"], rel=1e-6
    )


def test_steady_metrics_are_defined_after_their_window_only(pair) -> None:
    rest, _ = pair
    m, tr = rest.metrics, rest.traces
    late = tr["t"] >= STEADY_AFTER
    assert m["rmse_rad_all_steady"] == pytest.approx(
        np.sqrt(np.mean(tr["e"][late, :3] ** 2)), rel=1e-12
    )
    assert m["max_abs_err_rad_steady"] == np.max(np.abs(tr["e"][late, :3]), axis=0).tolist()
    assert 0.0 < m["tip_max_um_steady"] < m["tip_max_um"]
    short = tm.simulate("msmc", duration=0.3).metrics
    assert "rmse_rad_all_steady" not in short and "tip_max_um_steady" not in short
    assert "shorter than the 0.5 s" in short["undefined"]["steady metrics"]


def test_the_law_sees_the_paths_time_and_the_callbacks_agree() -> None:
    seen: list[float] = []

    class Recorder:
        name = "recorder"

        def __call__(self, obs: tm.Observation) -> np.ndarray:
            seen.append(obs.t)
            return -20.0 * obs.e - 0.2 * obs.e_dot

    tm.simulate(Recorder(), duration=0.01, settle=0.02)
    assert seen[0] == pytest.approx(-0.02) and seen[20] == 0.0 and len(seen) == 30
    robot, path = tm.load_robot(), tm.s_path()
    spec = RunSpec("st_smc", "cut", 1, duration=0.3, settle=0.2)
    native = run_closed_loop(robot, path, spec)
    python = run_closed_loop(robot, path, spec, native=False)
    for key in native.traces:
        assert np.array_equal(native.traces[key], python.traces[key], equal_nan=True), key
    assert not native.traces["tool_force"][:200].any()  # the tool at rest cuts nothing
    assert native.traces["tool_force"][200:].any()


@pytest.mark.parametrize(
    ("settle", "message"),
    [
        (-0.1, r"settle = -0.1: expected seconds in \[0, 10\]"),
        (11.0, r"settle = 11.0: expected seconds in \[0, 10\]"),
        (0.0005, r"settle = 0.0005: expected a whole number of control ticks"),
        (True, r"settle = True: expected seconds"),
    ],
)
def test_a_bad_settle_is_refused_naming_it(settle: object, message: str) -> None:
    with pytest.raises(tm.InputError, match=message):
        tm.simulate("msmc", duration=0.1, settle=settle)  # type: ignore[arg-type]


def test_the_command_line_takes_settle(tmp_path, capsys) -> None:
    import json

    from trimule_mj.cli import main

    out = tmp_path / "run"
    argv = ["run", "--controller", "pid", "--duration", "0.2", "--settle", "0.1", "--no-rrd"]
    assert main([*argv, "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["settle_s"] == 0.1 and metrics["sim_time_s"] == pytest.approx(0.2)
    assert np.load(out / "traces.npz")["settling"].sum() == 100
    with pytest.raises(SystemExit) as exited:  # argparse: exit 2 naming the option
        main(["run", "--settle", "-1", "--out", str(tmp_path / "bad")])
    assert exited.value.code == 2
    assert "--settle: must be zero or more seconds, got -1" in capsys.readouterr().err
