"""The cad plant: the nominal robot's structure with non-axisymmetric limbs and platform."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.errors import InputError
from trimule_mj.names import PLANTS
from trimule_mj.plant.cad import CAD_PLANT, Solid, composite, cored
from trimule_mj.plant.robot import plant_model
from trimule_mj.sim.torque_check import torque_check

DT = 0.1  # 161 samples along the 16 s path
CAD_BODIES = ("osc1", "osc2", "osc3", "rod1", "rod2", "rod3", "passive", "platform")


@pytest.fixture(scope="module")
def models() -> tuple[mujoco.MjModel, mujoco.MjModel]:
    return plant_model(tm.TRIMULE, "nominal"), plant_model(tm.TRIMULE, "cad")


@pytest.fixture(scope="module")
def cad_check():
    return torque_check(tm.load_robot(), tm.s_path(), dt=DT, plant="cad")


def test_plant_names_are_the_name_list() -> None:
    assert PLANTS == ("nominal", "cad")
    expected = r"unknown plant 'rigid'; expected one of \['nominal', 'cad'\]"
    with pytest.raises(InputError, match=expected):
        plant_model(tm.TRIMULE, "rigid")
    with pytest.raises(InputError, match="plant 'cad' is built in memory"):
        tm.load_robot("models/scene.xml", plant="cad")


def test_cad_plant_has_the_nominal_structure(models) -> None:
    nominal, cad = models
    for count in ("nq", "nv", "nu", "nbody", "njnt", "neq", "nsite"):
        assert getattr(cad, count) == getattr(nominal, count), count
    # Same tree, joints, sites, loop closures and drives, name for name.
    same = (
        "body_parentid",
        "body_pos",
        "body_quat",
        "jnt_type",
        "jnt_axis",
        "jnt_range",
        "jnt_bodyid",
        "dof_armature",
        "dof_damping",
        "site_pos",
        "site_bodyid",
        "eq_type",
        "eq_obj1id",
        "eq_obj2id",
        "eq_data",
        "eq_solref",
        "eq_solimp",
        "actuator_gear",
        "actuator_trnid",
        "actuator_ctrlrange",
    )
    for name in same:
        assert np.array_equal(getattr(cad, name), getattr(nominal, name)), name
    for kind, n in (
        ("body", cad.nbody),
        ("joint", cad.njnt),
        ("site", cad.nsite),
        ("equality", cad.neq),
        ("actuator", cad.nu),
    ):
        names = [getattr(cad, kind)(k).name for k in range(n)]
        assert names == [getattr(nominal, kind)(k).name for k in range(n)], kind
    # Only the stated bodies' inertials differ, and one visual geom is added per solid.
    solids = CAD_PLANT.solids(tm.TRIMULE)
    assert cad.ngeom == nominal.ngeom + sum(len(s) for s in solids.values())
    changed = {cad.body(b).id for b in CAD_BODIES}
    for b in range(cad.nbody):
        moved = not np.allclose(cad.body_ipos[b], nominal.body_ipos[b], rtol=0, atol=1e-9)
        assert moved == (b in changed), cad.body(b).name


def test_cad_masses_are_the_nominal_ones(models) -> None:
    nominal, cad = models
    # Mass is moved, never added: each body keeps its Table 2 mass to round-off.
    np.testing.assert_allclose(cad.body_mass, nominal.body_mass, rtol=1e-12, atol=0)
    assert abs(cad.body_mass.sum() / nominal.body_mass.sum() - 1) < 1e-12


def test_cad_inertials_keep_the_axial_centre_and_mean_transverse_inertia() -> None:
    p = tm.TRIMULE
    stations = {"osc": p.d_osc, "rod": -p.d_rod, "passive": -p.d4, "platform": 0.0}
    parts = {"osc": p.osc, "rod": p.rod, "passive": p.passive, "platform": p.platform}
    for body, inertial in CAD_PLANT.inertials(p).items():
        kind = body.rstrip("123")
        assert inertial.pos[2] == pytest.approx(stations[kind], abs=1e-15), body
        i = inertial.inertia
        assert (i[0, 0] + i[1, 1]) / 2 == pytest.approx(parts[kind].inertia[0], rel=1e-12), body
        assert np.linalg.norm(inertial.pos[:2]) > 1e-3, body  # off the axis
        assert np.all(np.linalg.eigvalsh(i) > 0), body


def test_cad_products_of_inertia_are_the_stated_fractions() -> None:
    # Regression check of the specification's table ("The cad plant"): largest product of
    # inertia as a fraction of the body's largest principal moment.
    inertials = CAD_PLANT.inertials(tm.TRIMULE)
    fractions = {}
    for body in ("osc1", "rod1", "passive", "platform"):
        full, tensor = inertials[body].fullinertia, inertials[body].inertia
        fractions[body] = np.max(np.abs(full[3:])) / np.max(np.linalg.eigvalsh(tensor))
    assert 0.20 < fractions["osc1"] < 0.22, fractions
    assert 0.04 < fractions["rod1"] < 0.05, fractions
    assert fractions["passive"] < 1e-15, fractions  # the rail runs the whole tube: no product
    assert 0.21 < fractions["platform"] < 0.23, fractions


def test_compiled_cad_inertia_is_the_stated_tensor(models) -> None:
    _, cad = models
    for body, inertial in CAD_PLANT.inertials(tm.TRIMULE).items():
        b = cad.body(body)
        assert b.mass[0] == pytest.approx(inertial.mass, rel=1e-15)
        np.testing.assert_allclose(b.ipos, inertial.pos, rtol=0, atol=1e-15)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, b.iquat)
        R = R.reshape(3, 3)
        # MuJoCo stores principal moments and the principal frame's orientation.
        np.testing.assert_allclose(R @ np.diag(b.inertia) @ R.T, inertial.inertia, atol=1e-12)


def test_composite_is_the_parallel_axis_theorem() -> None:
    # Two halves of a cylinder recombine into the whole, about the whole's centre.
    whole = Solid("w", "cylinder", (0.04, 0.2), 2.0, (0.03, -0.02, 0.1))
    halves = [Solid("h", "cylinder", (0.04, 0.1), 1.0, (0.03, -0.02, z)) for z in (0.05, 0.15)]
    joined = composite([(h.mass, h.pos, h.inertia()) for h in halves])
    np.testing.assert_allclose(joined.pos, whole.pos, atol=1e-15)
    np.testing.assert_allclose(joined.inertia, whole.inertia(), atol=1e-15)
    # An off-axis point mass at (x, 0, z) about the combined centre gives I_xz = -m x z terms.
    m, x, z = 0.5, 0.1, 0.2
    both = composite([(m, (x, 0, z), np.zeros((3, 3))), (m, (-x, 0, -z), np.zeros((3, 3)))])
    assert both.inertia[0, 2] == pytest.approx(-2 * m * x * z, rel=1e-15)
    with pytest.raises(ValueError, match="leave no core"):
        cored(tm.TRIMULE.rod, (0, 0, 0), (Solid("x", "box", (0.1, 0.1, 0.1), 2.0, (0, 0, 0)),))


# The cad plant's one second of small random control: tests/test_model_file.py, with the
# model files.


def test_cad_plant_torque_gap_is_the_measured_one(cad_check) -> None:
    s = cad_check.summary()
    for mode in ("locked_wrist", "full"):
        for variant in ("exact", "paper"):
            rel = np.array(s[mode][variant]["rel_rms"])
            # Measured on the S path (regression check): ~1.0-1.06 % of the peak torque per
            # motor, nearly all the oscillating links' off-axis motor mass under gravity.
            assert np.all((rel > 0.009) & (rel < 0.012)), (mode, variant, rel)
    # The cad plant moves the same mass: its peak torques are the nominal ones within 1.5 %
    # (the analytic model's peaks are the nominal plant's to round-off, test_torque_check.py).
    nominal_peak = np.max(np.abs(cad_check.analytic["locked_wrist", "exact"]), axis=0)
    cad_peak = np.array(s["locked_wrist"]["exact"]["peak_torque_Nm"])
    np.testing.assert_allclose(cad_peak, nominal_peak, rtol=0.015)


def test_cad_gap_is_gravity_not_inertia() -> None:
    # docs/specification.md: on the slow S path the products of inertia and the larger axial
    # inertia cost < 1e-4 of the peak torque; the off-axis centres of mass under gravity the rest.
    from trimule_mj.plant.robot import Robot
    from trimule_mj.sim.torque_check import plant_torques

    traj = tm.s_path()
    theta, theta_dot, theta_ddot = traj.sample(np.linspace(0.0, traj.duration, 33))
    torques = {}
    for plant in PLANTS:
        for gravity in (True, False):
            model = plant_model(tm.TRIMULE, plant)
            if not gravity:
                model.opt.gravity[:] = 0.0
            robot = Robot(model, tm.TRIMULE)
            torques[plant, gravity] = plant_torques(robot, theta, theta_dot, theta_ddot)
    peak = np.max(np.abs(torques["nominal", True]), axis=0)
    inertial = np.max(np.abs(torques["cad", False] - torques["nominal", False]), axis=0) / peak
    total = np.max(np.abs(torques["cad", True] - torques["nominal", True]), axis=0) / peak
    assert np.all(inertial < 1e-4), inertial
    assert np.all(total > 100 * inertial), (total, inertial)


def test_cli_torques_cad_writes_the_cad_check(tmp_path: Path, cad_check) -> None:
    out = tmp_path / "tq"
    cmd = [
        sys.executable,
        "-m",
        "trimule_mj.cli",
        "torques",
        "--plant",
        "cad",
        "--dt",
        str(DT),
        "--variant",
        "exact",
        "--out",
        str(out),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "cad plant, locked_wrist / exact" in proc.stdout, proc.stdout
    written = json.loads((out / "torques.json").read_text())
    expected = cad_check.summary()
    for mode in ("locked_wrist", "full"):
        for key in ("rms_diff_Nm", "max_abs_diff_Nm", "peak_torque_Nm", "rel_rms"):
            np.testing.assert_allclose(
                written[mode]["exact"][key], expected[mode]["exact"][key], rtol=1e-9, atol=1e-15
            )
    assert (out / "torques.rrd").stat().st_size > 0  # the recorder takes the cad model
