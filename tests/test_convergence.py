"""The ideal plant's physics step: the plant converges in its step at 62.5 us (16 steps a tick,
the loops' solref at twice the step), every law's RMSE moving by under 1 % when the step halves
again (MSMC, whose runs vary by about 2 % from seed to seed, under 2 %); docs/design.md ("The
ideal plant's step") gives the whole study (scripts/step_convergence.py)."""

from __future__ import annotations

import pytest

from trimule_mj.errors import InputError
from trimule_mj.experiments.convergence import seed_mean
from trimule_mj.names import LAWS
from trimule_mj.parameters import TRIMULE
from trimule_mj.plant.mjcf import build_mjcf
from trimule_mj.plant.robot import Robot, plant_model

STEP = 6.25e-5
"""The converged step (s)."""
SEEDS = 3
DURATION = 4.0
"""Seeds and seconds of the S path per law and step: the study's runs, fewer seeds."""
TOLERANCE = {law: 0.02 if law == "msmc" else 0.01 for law in LAWS}
"""How far a law's seed-mean RMSE may move when the step halves (the convergence criterion)."""


def test_every_law_has_converged_at_a_62_5_us_step() -> None:
    coarse = Robot(plant_model(TRIMULE, timestep=STEP), TRIMULE)
    fine = Robot(plant_model(TRIMULE, timestep=STEP / 2), TRIMULE)
    assert coarse.model.opt.timestep == STEP and fine.model.opt.timestep == STEP / 2
    assert list(coarse.model.eq_solref[0]) == [2 * STEP, 1.0]  # the loops' solref at 2 h
    moved = {
        law: seed_mean(fine, law, SEEDS, DURATION) / seed_mean(coarse, law, SEEDS, DURATION) - 1.0
        for law in LAWS
    }
    assert all(abs(moved[law]) < TOLERANCE[law] for law in LAWS), moved


def test_the_bundled_step_builds_the_bundled_plant() -> None:
    """``timestep=TIMESTEP`` is the bundled file's text, its solref at twice it included."""
    from trimule_mj.plant.mjcf import TIMESTEP

    assert build_mjcf(TRIMULE, timestep=TIMESTEP) == build_mjcf(TRIMULE)
    assert build_mjcf(TRIMULE, timestep=1e-3) != build_mjcf(TRIMULE)


@pytest.mark.parametrize("step", [3e-4, 0.0, -1e-4, 2e-3, float("nan")])
def test_a_step_that_does_not_divide_the_tick_is_refused_naming_it(step: float) -> None:
    with pytest.raises(
        InputError, match=r"timestep = .*: expected a positive timestep that divides"
    ):
        plant_model(TRIMULE, timestep=step)


def test_the_study_script_prints_its_table(tmp_path) -> None:
    """scripts/step_convergence.py --quick (the study docs/design.md quotes) runs, prints a row
    per step with each law's change from the step before, and writes its JSON."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "step_convergence.py"
    out = tmp_path / "study.json"
    proc = subprocess.run(
        [sys.executable, str(script), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| 62.5 |")]
    assert len(rows) == 1 and rows[0].count("%") == len(LAWS)
    table = json.loads(out.read_text())["rmse_rad_all"]
    assert set(table) == {"0.000125", "6.25e-05"} and set(table["6.25e-05"]) == set(LAWS)
