"""Disturbance cases and plant uncertainty: what the plant sees and the model does not."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.errors import InputError
from trimule_mj.parameters import perturb_parameters
from trimule_mj.plant.disturbance import MILLING, NOISE_VARIANCE, make_disturbance, milling_force
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop


def test_dis1_noise_has_the_stated_variance_and_is_seeded() -> None:
    t = np.arange(100_000) * 1e-3
    a = make_disturbance("dis1", t, 3).motor_torque
    assert abs(a.var() / NOISE_VARIANCE - 1) < 0.02  # 300k draws: std error of var ~0.3 %
    assert abs(a.mean()) < 5 * np.sqrt(NOISE_VARIANCE / a.size)
    assert np.array_equal(a, make_disturbance("dis1", t, 3).motor_torque)
    assert not np.array_equal(a, make_disturbance("dis1", t, 4).motor_torque)
    assert not make_disturbance("dis1", t, 3).damping and make_disturbance("dis2", t, 3).damping
    with pytest.raises(tm.InputError, match="unknown disturbance 'dis3'"):
        make_disturbance("dis3", t, 0)


def test_cut_force_peaks_at_the_tooth_passing_frequency() -> None:
    # Constant feed along x at 50 mm/s, sampled at 10 kHz (the plant samples it at 1 kHz).
    dt = 1e-4
    t = np.arange(20_000) * dt
    vel = np.tile([0.05, 0.0, 0.0], (len(t), 1))
    axis = np.array([0.0, -1.0, 0.0])
    force = milling_force(t, vel, axis)
    fx = force[:, 0] - force[:, 0].mean()
    spectrum = np.abs(np.fft.rfft(fx))
    freqs = np.fft.rfftfreq(len(fx), dt)
    assert freqs[np.argmax(spectrum)] == pytest.approx(MILLING.tooth_passing_hz, abs=0.5)
    # Mechanistic amplitude: at the full chip thickness f_z = v / (N n / 60) (slotting, one
    # tooth engaged), tangential a (K_tc f_z + K_te) and radial a (K_rc f_z + K_re): the
    # in-plane force peaks at their resultant.
    f_z = 50.0 / MILLING.tooth_passing_hz
    a = MILLING.axial_depth_mm
    peak_t = a * (MILLING.K_tc * f_z + MILLING.K_te)
    peak_r = a * (MILLING.K_rc * f_z + MILLING.K_re)
    # 1e-3: the 10 kHz sampling meets the chip thickness's peak within a fraction of a degree.
    assert np.max(np.linalg.norm(force[:, [0, 2]], axis=1)) == pytest.approx(
        math.hypot(peak_t, peak_r), rel=1e-3
    )
    # The axial force pushes the tool back along -t, i.e. up (+y) here.
    assert np.all(force[:, 1] >= 0)


def test_perturbed_plant_reaches_the_plant_only() -> None:
    robot = tm.load_robot()
    path = tm.s_path()
    heavy = perturb_parameters(
        robot.params,
        mass_scale={"platform": 1.2, "osc": 0.8},
        com_offset={"passive": 0.01},
        pitch_scale=1.0005,
    )
    spec = RunSpec("msmc", "dis0", 0, duration=0.5)
    nominal = run_closed_loop(robot, path, spec)
    off = run_closed_loop(robot, path, spec, plant_params=heavy)
    assert robot.params == tm.TRIMULE  # the model kept its parameters
    assert off.metrics["rmse_rad_all"] > 10 * nominal.metrics["rmse_rad_all"]
    assert off.metrics["loop_closure_max_m"] < 1e-6


def test_perturbation_rejects_bad_parts_and_values() -> None:
    with pytest.raises(tm.InputError, match=r"mass_scale\.rod = -0\.5 makes the mass"):
        perturb_parameters(tm.TRIMULE, mass_scale={"rod": -0.5})
    with pytest.raises(tm.InputError, match=r"inertia_scale: unknown part 'motor'"):
        perturb_parameters(tm.TRIMULE, inertia_scale={"motor": 1.1})
    with pytest.raises(tm.InputError, match=r"com_offset: unknown part 'platform'"):
        perturb_parameters(tm.TRIMULE, com_offset={"platform": 0.01})
    p = perturb_parameters(tm.TRIMULE, inertia_scale={"a_axis": 2.0})
    assert p.a_axis.inertia == tuple(2 * i for i in tm.TRIMULE.a_axis.inertia)
    assert dataclasses.replace(p, a_axis=tm.TRIMULE.a_axis) == tm.TRIMULE


def test_flattened_perturbation_and_centre_of_mass_bounds() -> None:
    from trimule_mj.parameters import check_com_offsets, com_offset_range, perturb

    p = tm.TRIMULE
    assert com_offset_range(p, "rod") == (-p.d_rod, p.limb_min - p.d_rod)
    assert com_offset_range(p, "a_axis") == (-p.a_axis_com, p.l5 + p.l6 - p.a_axis_com)
    check_com_offsets(p, "rod", -p.d_rod, p.limb_min - p.d_rod)  # the link's two ends
    with pytest.raises(InputError, match=r"centre of mass of 'rod' off its link: .* d_rod ="):
        check_com_offsets(p, "rod", 0.0, p.limb_min)
    q = perturb(
        p,
        {
            "mass_scale.osc": 1.5,
            "com_offset_m.rod": 0.01,
            "pitch_scale": 0.5,
            "motor_damping": 1e-3,
        },
        skip=("motor_damping",),
    )
    assert q == perturb_parameters(
        p, mass_scale={"osc": 1.5}, com_offset={"rod": 0.01}, pitch_scale=0.5
    )
    with pytest.raises(InputError, match="unknown uncertainty column 'motor_damping'"):
        perturb(p, {"motor_damping": 1e-3})
