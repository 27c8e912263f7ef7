"""The identified model in use (trimule_mj.model.identified): read back, it is the
identified torque; friction feedforward; bad model files."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.cli import main
from trimule_mj.errors import InputError
from trimule_mj.experiments import identify as idm
from trimule_mj.experiments.identify_outputs import IDENTIFIED_FILE, write_identification
from trimule_mj.model.identified import IdentifiedModel, load_identified
from trimule_mj.model.regressor import random_states, regressor, standard_parameters
from trimule_mj.parameters import TRIMULE
from trimule_mj.plant.drive import load_drive


@pytest.fixture(scope="module")
def identified(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, idm.Identification]:
    """One identification on the nominal plant, ideal drive, written as trimule identify
    writes it."""
    result = idm.identify()
    folder = tmp_path_factory.mktemp("identified")
    write_identification(result, folder)
    return folder / IDENTIFIED_FILE, result


def test_the_model_read_back_is_the_identified_torque(
    identified: tuple[Path, idm.Identification],
) -> None:
    """The laws' model with the file's parameters gives Y_b beta_identified at random states
    (the wrist turning too), to round-off, and its friction is the file's."""
    file, result = identified
    model = load_identified(file)
    theta, rate, accel = random_states(50, 11)
    Y = regressor(theta, rate, accel, wrist_motion=True)
    base = idm.identification_base()
    tau = Y @ standard_parameters(model.params, model.friction)
    expected = base.base_regressor(Y) @ result.beta
    assert np.max(np.abs(tau - expected)) < 1e-12 * np.max(np.abs(expected))
    assert load_identified(file.parent).params == model.params  # its folder names it too


def test_the_nominal_model_as_a_model_file_changes_no_bit() -> None:
    """model= with the nominal parameters and no feedforward is the run without it."""
    nominal = IdentifiedModel(TRIMULE, np.zeros((3, 3)), "nominal", "nominal", "ideal")
    a = tm.simulate("msmc", duration=0.3, seed=2)
    b = tm.simulate("msmc", duration=0.3, seed=2, model=nominal)
    np.testing.assert_array_equal(a.traces["tau"], b.traces["tau"])
    assert b.spec.label().endswith("identified-seed2")


def test_friction_feedforward_removes_the_frictions_share(tmp_path: Path) -> None:
    """MSMC on the servo drive along a slow straight move (25 mm/s along the tool, the screws
    at 2.6 to 7.9 rad/s, above twice the Stribeck rate), with the plant's true Coulomb and
    viscous friction fed forward from the reference rate: the error friction adds (servo
    against the same drive without friction) is removed to within 1 % of it."""
    program = tmp_path / "slow.nc"
    program.write_text("G21 G90 G17 G94 G54\nG0 X0 Y0 Z0 A0 C0\nF1500\nG1 Z-40\nM30\n")
    path = tm.load_program(program)
    f = load_drive("servo").screw_friction
    true = IdentifiedModel(
        TRIMULE, np.tile([f.coulomb, f.viscous, 0.0], (3, 1)), "lugre", "nominal", "servo"
    )
    no_friction = "drives/ablation/servo-no-friction.toml"
    root = Path(__file__).resolve().parents[1]

    def rmse(**kw: object) -> float:
        return float(
            tm.simulate("msmc", path=path, disturbance="dis0", **kw).metrics["rmse_rad_all"]  # type: ignore[arg-type]
        )

    e0 = rmse(drive=str(root / no_friction))
    e1 = rmse(drive="servo")
    e2 = rmse(drive="servo", model=true, friction_ff=True)
    assert e1 > 10.0 * e0  # friction dominates this law's error here
    assert e2 - e0 <= 0.01 * (e1 - e0), (e0, e1, e2)


def _edited(file: Path, tmp_path: Path, pattern: str, repl: str) -> Path:
    text = file.read_text(encoding="utf-8")
    changed, n = re.subn(pattern, repl, text, count=1, flags=re.S)
    assert n == 1, pattern
    out = tmp_path / "edited.toml"
    out.write_text(changed, encoding="utf-8")
    return out


@pytest.mark.parametrize(
    ("pattern", "repl", "needle"),
    [
        (r'parameters_sha256 = "[0-9a-f]+"', 'parameters_sha256 = "00ff"', "another robot"),
        (r'base_columns = \["osc.MZ", ', "base_columns = [", "plant layout"),
        (
            r'\[\[parameter\]\]\nname = "rotor.Ia"\n.*?\n\n',
            "",
            "'rotor.Ia' is missing",
        ),
        (r'(name = "passive.M"\n[^\n]*\nvalue = )', r"\g<1>-", "'passive.M' = -"),
        (r'(name = "FV2"\n[^\n]*\nvalue = )[^\n]*', r"\g<1>-0.5", "'FV2' = -0.5"),
    ],
)
def test_a_bad_model_file_is_exit_2_naming_it_and_runs_nothing(
    identified: tuple[Path, idm.Identification],
    pattern: str,
    repl: str,
    needle: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    bad = _edited(identified[0], tmp_path, pattern, repl)
    with pytest.raises(InputError, match=re.escape(needle)):
        load_identified(bad)
    out = tmp_path / "run"
    assert main(["run", "--duration", "0.1", "--model", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(bad) in err[0]
    assert not out.exists()


def test_a_missing_model_file_and_feedforward_without_one_are_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    missing = tmp_path / "nosuch.toml"
    assert main(["run", "--duration", "0.1", "--model", str(missing), "--out", str(out)]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["run", "--duration", "0.1", "--friction-ff", "--out", str(out)]) == 2
    assert "--model" in capsys.readouterr().err
    assert not out.exists()


def test_trimule_torques_compares_the_cad_plants_identified_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Identified on the cad plant, the model explains the cad plant's torques along the S
    path to under half the axisymmetric model's error on every motor (it is ~70 times less),
    printed as one more line per wrist mode."""
    folder = tmp_path / "cad"
    folder.mkdir()
    write_identification(idm.identify(plant="cad"), folder)
    out = tmp_path / "torques"
    argv = ["torques", "--plant", "cad", "--model", str(folder), "--out", str(out), "--no-rrd"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sum("/ identified: rms diff / peak = [" in line for line in lines) == 2
    summary = json.loads((out / "torques.json").read_text())
    for mode in ("locked_wrist", "full"):
        exact = np.array(summary[mode]["exact"]["rel_rms"])
        ident = np.array(summary[mode]["identified"]["rel_rms"])
        assert np.all(ident <= 0.5 * exact), (mode, ident, exact)


@pytest.fixture(scope="module")
def servo_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The nominal plant identified on the servo drive (seed 0), its folder."""
    folder = tmp_path_factory.mktemp("servo-identified")
    write_identification(idm.identify(drive="servo", validation=False), folder)
    return folder


def test_the_servo_drives_torque_check_with_the_identified_model_is_within_two_percent(
    servo_model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Along the S path the identified model with its friction explains the servo drive's
    torques to 2 % of the peak on every motor (the nominal model without friction: 6-12 %)."""
    out = tmp_path / "torques"
    argv = ["torques", "--drive", "servo", "--model", str(servo_model), "--out", str(out)]
    assert main([*argv, "--no-rrd", "--variant", "exact"]) == 0
    summary = json.loads((out / "torques.json").read_text())
    for mode in ("locked_wrist", "full"):
        assert np.all(np.array(summary[mode]["identified"]["rel_rms"]) <= 0.02), mode
        assert np.all(np.array(summary[mode]["exact"]["rel_rms"]) > 0.05), mode


def test_commissioned_msmc_halves_its_servo_error(servo_model: Path) -> None:
    """MSMC on the servo drive under dis1 (seed 0, the whole S path): on the identified model
    with its friction fed forward, its RMSE is at most half the uncommissioned one's."""
    before = tm.simulate("msmc", drive="servo", seed=0, progress=False)
    after = tm.simulate(
        "msmc", drive="servo", seed=0, model=servo_model, friction_ff=True, progress=False
    )
    ratio = after.metrics["rmse_rad_all"] / before.metrics["rmse_rad_all"]
    assert ratio <= 0.5, ratio
