"""The acceptance limits (trimule_mj.sim.acceptance), a run's verdict and the servo gain set
searched under them (docs/tuning.md section 5)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.sim.acceptance import (
    Limit,
    acceptance,
    acceptance_limits,
    limits_markdown,
    s_path_peak_screw_force,
    unjudged,
)

ROOT = Path(__file__).resolve().parents[1]


def passing(disturbance: str = "dis0") -> dict:
    """Hand-made metrics of a run inside every limit: each limited metric at half its bound
    (lists: every entry)."""
    half = {lim.key: lim.bound / 2 for lim in acceptance_limits()}
    return {
        "disturbance": disturbance,
        "screw_ripple_N": [half["screw_ripple_N"]] * 3,
        "tip_vibration_um": half["tip_vibration_um"],
        "torque_rms_ratio": [half["torque_rms_ratio"]] * 5,
        "torque_peak_ratio": [half["torque_peak_ratio"]] * 5,
    }


def test_a_run_inside_every_limit_is_accepted() -> None:
    assert acceptance(passing()) == (True, [])
    assert unjudged(passing()) == []


@pytest.mark.parametrize("key", [lim.key for lim in acceptance_limits()])
def test_each_limit_trips_alone_on_its_worst_entry(key: str) -> None:
    lim = next(lim for lim in acceptance_limits() if lim.key == key)
    m = passing()
    over = lim.bound * 1.01
    if isinstance(m[key], list):
        m[key] = [*m[key][:-1], over]  # one screw or drive over, the others well inside
    else:
        m[key] = over
    ok, failures = acceptance(m)
    assert not ok and len(failures) == 1 and failures[0].startswith(f"{key} ")
    m[key] = [lim.bound] * len(m[key]) if isinstance(m[key], list) else lim.bound
    assert acceptance(m) == (True, [])  # at the bound is within it


def test_a_nan_fails_its_limit() -> None:
    m = passing()
    m["tip_vibration_um"] = math.nan
    ok, failures = acceptance(m)
    assert not ok and failures[0].startswith("tip_vibration_um nan")


def test_the_vibration_limits_judge_dis0_only_and_the_torque_limits_every_case() -> None:
    m = passing("dis1")  # dis1's noise rings the screws by itself (250 N on a PID run)
    m["screw_ripple_N"] = [1e4] * 3
    m["tip_vibration_um"] = 100.0
    assert acceptance(m) == (True, [])
    m["torque_rms_ratio"][0] = 1.5
    assert acceptance(m) == (False, ["torque_rms_ratio 1.5 > 1"])
    assert {lim.key for lim in acceptance_limits() if lim.applies("cut")} == {
        "torque_rms_ratio",
        "torque_peak_ratio",
    }


def test_a_run_without_a_limited_metric_cannot_be_judged() -> None:
    m = passing()
    del m["tip_vibration_um"]
    assert unjudged(m) == ["tip_vibration_um"]
    with pytest.raises(ValueError, match="cannot be judged: it has no tip_vibration_um"):
        acceptance(m)
    del m["screw_ripple_N"]
    assert acceptance({**m, "disturbance": "dis1"}) == (True, [])


def test_limits_given_explicitly_replace_the_bundled_ones() -> None:
    tight = (Limit("tip_vibration_um", 1.0, "µm", (), "1 µm", "a test"),)
    assert acceptance(passing("dis2"), tight) == (False, ["tip_vibration_um 2.5 µm > 1 µm"])


def test_the_ripple_bound_is_5_percent_of_the_peak_screw_force_a_servo_run_carries() -> None:
    """The S path's peak screw force from the analytic model, against the plant's closed-chain
    inverse dynamics with the wrist moving (to 0.05 N) and against the peak of the
    screw-force trace of a PID run on the servo drive (the force the springs carry, with the
    PID's tracking error and friction in it: within 3 %)."""
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop
    from trimule_mj.sim.torque_check import plant_torques

    peak = s_path_peak_screw_force()
    robot, path = tm.load_robot(), tm.s_path()
    t = np.linspace(path.start_time, path.end_time, 801)  # the bound's own 0.02 s step
    theta, theta_dot, theta_ddot = path.sample(t)
    plant = plant_torques(robot, theta, theta_dot, theta_ddot)  # the wrist moving
    load = plant - robot.params.rotor_inertia * theta_ddot[:, :3]
    assert np.max(np.abs(load)) * robot.params.screw_ratio == pytest.approx(peak, abs=0.05)
    spec = RunSpec("pid", "dis0", 0, drive=load_drive("servo"))
    run = run_closed_loop(robot, path, spec)
    np.testing.assert_allclose(np.max(np.abs(run.traces["screw_force"])), peak, rtol=0.03)
    ripple = next(lim for lim in acceptance_limits() if lim.key == "screw_ripple_N")
    assert ripple.bound == pytest.approx(0.05 * peak, rel=1e-12)


def test_docs_carry_the_limits_table() -> None:
    assert limits_markdown() in (ROOT / "docs" / "tuning.md").read_text()


def test_a_servo_run_writes_its_verdict_and_an_ideal_run_none() -> None:
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    robot, path, servo = tm.load_robot(), tm.s_path(), load_drive("servo")
    m = run_closed_loop(robot, path, RunSpec("pid", "dis0", 0, duration=1.0, drive=servo)).metrics
    ok, failures = acceptance(m)
    assert m["accepted"] is ok and m["acceptance_failures"] == "; ".join(failures)
    assert max(m["torque_peak_ratio"]) <= 1.0
    short = RunSpec("pid", "dis0", 0, duration=0.2, drive=servo)
    m = run_closed_loop(robot, path, short).metrics
    assert "accepted" not in m and "tip_vibration_um" in m["undefined"]["accepted"]
    m = run_closed_loop(robot, path, RunSpec("pid", "dis0", 0, duration=1.0)).metrics
    assert "accepted" not in m and "accepted" not in m.get("undefined", {})


def test_the_report_table_shows_the_verdict() -> None:
    from trimule_mj.experiments.report.drive import verdict_cell

    assert verdict_cell({"rmse_rad_all": 0.1}) == "-"
    assert verdict_cell({"accepted": True, "acceptance_failures": ""}) == "yes"
    failures = "screw_ripple_N 2.79e+04 N > 39.6 N; torque_rms_ratio 2.7 > 1"
    assert (
        verdict_cell({"accepted": False, "acceptance_failures": failures})
        == "no: screw ripple, RMS / rated torque"
    )


SEARCH_LOG = ROOT / "docs" / "tuning_servo_accept.txt"
"""The whole output of the last acceptance search (scripts/tune_servo.py, docs/tuning.md
section 5)."""


def searched() -> dict[str, tuple[str, float, dict[str, float]]]:
    """{law: ("chosen" or "unable", bandwidth (rad/s), switching point)} from the search log:
    the chosen point, or for a law the search found unable the point nearest the limits."""
    import ast
    import re

    found = re.finditer(
        r"^(chosen|unable) (\w+): (?:.*?nearest )?w=([\d.]+) (\{[^}]*\})",
        SEARCH_LOG.read_text(),
        re.MULTILINE,
    )
    return {m[2]: (m[1], float(m[3]), ast.literal_eval(m[4])) for m in found}


def test_the_servo_gain_files_are_the_searched_points() -> None:
    """Every law's bundled servo file holds what the search's log chose (its bandwidth, its
    switching parameters), and the laws the log calls unable are those design.SERVO_UNABLE
    names: the tables design.py and the laws' SWITCHING carry are the search's result."""
    from trimule_mj.control import bundled_gains
    from trimule_mj.control.design import SERVO_UNABLE, law_bandwidth
    from trimule_mj.control.registry import searched_laws

    log = searched()
    assert set(log) == set(searched_laws())
    for law, (verdict, w, point) in log.items():
        assert law_bandwidth(law, "servo") == pytest.approx(w, rel=1e-3), law
        active = bundled_gains(law, "servo").active
        for key, value in point.items():
            assert active[key].tolist() == [value] * 3, (law, key)
        assert (verdict == "unable") == (law in SERVO_UNABLE), law


def accepted_laws() -> list[str]:
    from trimule_mj.control.design import SERVO_UNABLE
    from trimule_mj.names import REGISTRY

    return [law for law in REGISTRY if law not in SERVO_UNABLE]


@pytest.mark.parametrize("law", accepted_laws())
def test_the_bundled_servo_gains_meet_the_limits_under_dis0(law: str) -> None:
    """A second of the S path on the servo drive under dis0 (seed 0, the bundled servo gains):
    an axial-mode limit cycle shows within it (the old servo gains' SMC rang at 35 kN in the
    first second), so every law docs/tuning.md calls accepted is accepted by its verdict. The
    RMS torque over the whole path and the whole-path vibration are the search's own check
    (docs/tuning.md section 5's table)."""
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    spec = RunSpec(law, "dis0", 0, duration=1.0, drive=load_drive("servo"))
    m = run_closed_loop(tm.load_robot(), tm.s_path(), spec).metrics
    assert m["accepted"], m["acceptance_failures"]


RATE_FILTER_LOG = ROOT / "docs" / "tuning_rate_filter.txt"
"""The whole output of the last rate filter search (scripts/tune_rate_filter.py, docs/tuning.md
section 7)."""


def test_the_servo_drives_rate_filter_and_bandwidth_are_the_searched_ones() -> None:
    """The bundled servo drive's rate filter cut-off and the servo gain set's bandwidth are
    what the rate filter search at the bundled step chose, over the whole path."""
    import re

    from trimule_mj.control.design import SERVO_BANDWIDTH
    from trimule_mj.plant.drive import load_drive

    text = RATE_FILTER_LOG.read_text()
    chosen = re.search(
        r"^chosen: velocity_filter_hz = ([\d.]+) Hz, bandwidth ([\d.]+) rad/s .*the whole path",
        text,
        re.MULTILINE,
    )
    assert chosen, "the log holds a whole-path search's choice"
    drive = load_drive("servo")
    assert float(chosen[1]) == drive.velocity_filter_hz
    assert float(chosen[2]) == SERVO_BANDWIDTH
    assert drive.physics_dt == 6.25e-5  # searched at the bundled step
