"""The Fig. 6 check: `trimule torques` along the S path, both plants, both variants."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.sim.torque_check import torque_check

DT = 0.1  # 161 samples along the 16 s path


@pytest.fixture(scope="module")
def check():
    return torque_check(tm.load_robot(), tm.s_path(), dt=DT)


def test_locked_wrist_exact_model_is_the_plant(check) -> None:
    s = check.summary()["locked_wrist"]["exact"]
    # Forward kinematics converges to 1e-12 m, the only error left: torques to ~1e-13.
    assert max(s["rel_rms"]) < 1e-10 and max(s["max_abs_diff_Nm"]) < 1e-10
    assert min(s["peak_torque_Nm"]) > 0.5  # gravity alone holds ~0.6-1.3 N m on each motor


def test_paper_variant_and_full_plant_differ_by_measured_amounts(check) -> None:
    s = check.summary()
    paper = max(s["locked_wrist"]["paper"]["rel_rms"])
    full = max(s["full"]["exact"]["rel_rms"])
    # Measured on the S path: the dropped Hooke spin costs ~7e-5 of the peak torque; the
    # wrist's own motion (not in the lumped model) ~1e-5, as the wrist barely moves here.
    assert 3e-5 < paper < 2e-4, paper
    assert 3e-6 < full < 5e-5, full
    assert max(s["full"]["paper"]["rel_rms"]) > full


def test_cli_torques_writes_the_numbers_the_check_computes(tmp_path: Path, check) -> None:
    out = tmp_path / "tq"
    cmd = [sys.executable, "-m", "trimule_mj.cli", "torques", "--dt", str(DT), "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    written = json.loads((out / "torques.json").read_text())
    expected = check.summary()
    for plant in ("locked_wrist", "full"):
        for variant in ("exact", "paper"):
            for key in ("rms_diff_Nm", "max_abs_diff_Nm", "peak_torque_Nm", "rel_rms"):
                got, want = written[plant][variant][key], expected[plant][variant][key]
                np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-15)
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert len(list(out.glob("torques_*.png"))) == 4


def test_torque_step_bounds_refuse_a_sparse_or_oversized_step(
    check, monkeypatch: pytest.MonkeyPatch
) -> None:
    from trimule_mj import argtypes
    from trimule_mj.errors import InputError
    from trimule_mj.experiments.torque_bounds import (
        MIN_STEPS_PER_SEGMENT,
        floats_per_sample,
        torque_step_bounds,
    )

    path = tm.s_path()
    shortest = float(np.min(np.diff(path.key_times)))
    torque_step_bounds(shortest / MIN_STEPS_PER_SEGMENT, path, ("exact",))  # the largest step
    with pytest.raises(InputError, match=r"^--dt 2\.0: expected at most .* holds 2 steps"):
        torque_step_bounds(2.0, path, ("exact",))
    # The layout covers what the check returns: t, and each plant's and variant's torques.
    n = len(check.t)
    held = n + sum(a.size for a in [*check.plant.values(), *check.analytic.values()])
    assert floats_per_sample(2) == 60 and held <= n * floats_per_sample(2)
    monkeypatch.setattr(argtypes, "available_memory", lambda: 60 * 8 * 1000)
    torque_step_bounds(path.duration / 998, path, ("exact", "paper"))  # 999 samples fit
    with pytest.raises(InputError, match=r"^--dt .*: the torque check's 1e\+03 samples would"):
        torque_step_bounds(path.duration / 1000, path, ("exact", "paper"))  # 1001 do not
