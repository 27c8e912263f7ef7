"""Tests of the path and motion-law layer: the S path (Table 3, eq. 58), path files, outputs."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PPoly

from trimule_mj.errors import InputError
from trimule_mj.model.limits import limit_margins
from trimule_mj.names import JOINT_NAMES
from trimule_mj.parameters import S_PATH, TRIMULE
from trimule_mj.path import files as path_files
from trimule_mj.path.files import load_path, to_toml
from trimule_mj.path.geometry import Arc, Line, ToolPath
from trimule_mj.path.motion import Trajectory, s_path

MM = 1e-3

# Fourth-order central stencils with step H. The tool tip is ~1 m from the origin and the motor
# angles reach ~480 rad, so round-off in a stencil is ~eps * |f| / H (first derivative) and
# ~eps * |f| / H^2 (second); truncation is ~H^4 f^(5) / 30 and ~H^4 f^(6) / 90. With H = 5 ms
# both stay near 1e-9 of the peak rate on this 16 s motion (measured 1e-11 .. 3e-9 for steps
# 3-10 ms), a thousand times inside the 1e-6 tolerance, while a 2nd-order stencil would need
# H ~ 0.3 ms and then loses the second derivative of the wrist angles (|theta| ~ 1.4 rad,
# |theta_ddot| ~ 0.02 rad/s^2) to round-off.
H = 5e-3
REL = 1e-6


def _fd1(f, t: np.ndarray, h: float = H) -> np.ndarray:
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def _fd2(f, t: np.ndarray, h: float = H) -> np.ndarray:
    return (-f(t + 2 * h) + 16 * f(t + h) - 30 * f(t) + 16 * f(t - h) - f(t - 2 * h)) / (12 * h * h)


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return s_path()


def _smooth_times(traj: Trajectory, n: int = 300, seed: int = 0) -> np.ndarray:
    """Seeded random times whose stencils stay clear of the joins (curvature jumps there)."""
    t = np.random.default_rng(seed).uniform(traj.start_time + 0.05, traj.end_time - 0.05, n)
    return t[np.min(np.abs(t[:, None] - traj.key_times[None, :]), axis=1) > 10 * H]


def _eq58(xz_mm: np.ndarray) -> np.ndarray:
    """Table 3 points (mm) to the global frame (m), written out from eq. (58) independently."""
    g = S_PATH.gamma
    rot = np.array([[1, 0, 0], [0, math.cos(g), -math.sin(g)], [0, math.sin(g), math.cos(g)]])
    axis = -np.array([0.0, math.cos(g), math.sin(g)])
    p3 = np.array([0.0, 0.0, TRIMULE.q4_mid + TRIMULE.l4]) + (TRIMULE.l5 + TRIMULE.l6) * axis
    local = np.column_stack([xz_mm[:, 0], np.zeros(len(xz_mm)), xz_mm[:, 1]]) * MM
    return local @ rot.T + p3


# --- geometry -------------------------------------------------------------------------


def test_tool_tip_at_key_times_is_table3_through_eq58(traj: Trajectory) -> None:
    expected = _eq58(np.asarray(S_PATH.key_points_mm))
    assert traj.duration == pytest.approx(16.0, abs=1e-12)
    np.testing.assert_allclose(
        traj.tool_tip(np.asarray(S_PATH.key_times)), expected, rtol=0, atol=0.01 * MM
    )
    np.testing.assert_allclose(traj.key_points, expected, rtol=0, atol=0.01 * MM)


def test_solved_arcs_match_design(traj: Trajectory) -> None:
    p = traj.path
    # docs/specification.md section 7.2 (key points and arcs), typed in here as the
    # independent check of the solve.
    assert p.x1 / MM == pytest.approx(99.828, abs=1e-3)
    assert p.r1 / MM == pytest.approx(65.072, abs=1e-3)
    np.testing.assert_allclose(p.center2 / MM, [87.273, 21.361], rtol=0, atol=1e-3)
    assert p.r2 / MM == pytest.approx(89.849, abs=1e-3)
    np.testing.assert_allclose(
        p.lengths / MM, [152.993, 167.309, 167.309, 152.993], rtol=0, atol=1e-3
    )
    assert p.length / MM == pytest.approx(640.605, abs=1e-3)


def test_solved_arcs_satisfy_the_construction(traj: Trajectory) -> None:
    p = traj.path
    ps, p2, p3, p4, pe = np.asarray(S_PATH.key_points_mm) * MM
    a1, a2, a3, a4 = p.segments
    assert a1.center[1] == 0.0
    for arc, a, b in ((a1, ps, p2), (a2, p2, p3), (a3, p3, p4), (a4, p4, pe)):
        assert np.linalg.norm(a - arc.center) == pytest.approx(arc.radius, abs=1e-12)
        assert np.linalg.norm(b - arc.center) == pytest.approx(arc.radius, abs=1e-12)
    # Tangent at P2: the two centres and P2 are collinear.
    u, v = np.subtract(a1.center, p2), np.subtract(a2.center, p2)
    assert abs(u[0] * v[1] - u[1] * v[0]) < 1e-15
    # Point reflections through P3, traversed away from P3.
    np.testing.assert_allclose(a3.center, -np.asarray(a2.center), atol=1e-15)
    np.testing.assert_allclose(a4.center, -np.asarray(a1.center), atol=1e-15)
    assert a3.sweep == -a2.sweep and a4.sweep == -a1.sweep
    # Table 3's coordinate expressions with the solved angles.
    np.testing.assert_allclose(
        [p.x1 + p.r1 * math.cos(p.theta_1s), p.r1 * math.sin(p.theta_1s)], ps, atol=1e-12
    )
    x2, z2 = p.center2
    np.testing.assert_allclose(
        [x2 + p.r2 * math.cos(p.theta_2s), z2 - p.r2 * math.sin(p.theta_2s)], p2, atol=1e-12
    )
    np.testing.assert_allclose(p.start_angles, [arc.start_angle for arc in p.segments])


def test_tangent_continuous_at_joins(traj: Trajectory) -> None:
    segs = traj.path.segments
    for i in range(1, len(segs)):
        pa, ta, _ = segs[i - 1].evaluate(np.array([segs[i - 1].length]))
        pb, tb, _ = segs[i].evaluate(np.array([0.0]))
        assert np.linalg.norm(pa - pb) < 1e-12
        assert (
            abs(math.atan2(ta[0, 0] * tb[0, 1] - ta[0, 1] * tb[0, 0], float(ta[0] @ tb[0]))) < 1e-12
        )
    # Through Path.evaluate just either side of each join: the tangent does not jump.
    c = traj.path.cumulative[1:-1]
    _, before, _ = traj.path.evaluate(c - 1e-12)
    _, after, _ = traj.path.evaluate(c)
    np.testing.assert_allclose(before, after, atol=1e-10)


def test_segment_derivatives_are_exact(traj: Trajectory) -> None:
    s = np.linspace(0.0, traj.path.length, 2001)
    s = s[np.min(np.abs(s[:, None] - traj.path.cumulative[None, :]), axis=1) > 1e-3]
    p, d1, d2 = traj.path.evaluate(s)
    np.testing.assert_allclose(np.linalg.norm(d1, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.sum(d1 * d2, axis=1), 0.0, atol=1e-13)
    radius = np.array([seg.radius for seg in traj.path.segments])[traj.path.segment_index(s)]
    np.testing.assert_allclose(np.linalg.norm(d2, axis=1), 1.0 / radius, rtol=1e-14)
    point = lambda u: traj.path.evaluate(u)[0]  # noqa: E731
    tangent = lambda u: traj.path.evaluate(u)[1]  # noqa: E731
    h = 1e-5  # m; round-off ~1e-16/1e-5, truncation ~h^4/R^5 ~1e-11: both far inside 1e-9
    np.testing.assert_allclose(_fd1(point, s, h), d1, atol=1e-9)
    np.testing.assert_allclose(_fd1(tangent, s, h), d2, atol=1e-8)


def test_line_segment_derivatives() -> None:
    line = Line((0.01, -0.02), (0.04, 0.02))
    p, d1, d2 = line.evaluate(np.array([0.0, 0.025, line.length]))
    np.testing.assert_allclose(p[[0, 2]], [line.start, line.end], atol=1e-15)
    np.testing.assert_allclose(d1, np.broadcast_to([0.6, 0.8], (3, 2)), atol=1e-15)
    assert not d2.any()


# --- motion law -------------------------------------------------------------------------


def test_motion_law_interpolates_key_lengths(traj: Trajectory) -> None:
    np.testing.assert_allclose(
        traj.arc_length(traj.key_times), traj.path.cumulative, rtol=0, atol=1e-13
    )


def test_arc_length_strictly_increasing_inside(traj: Trajectory) -> None:
    t = np.linspace(traj.start_time, traj.end_time, 160_001)[1:-1]  # 0.1 ms apart
    sd = traj.speed(t)
    print(
        f"min s_dot on (0, 16) s at 0.1 ms spacing: {sd.min():.3e} m/s "
        f"at t = {t[np.argmin(sd)]:.4f} s"
    )
    assert np.all(sd > 0.0)
    # s itself: within 0.1 s of the ends s and L - s grow like t^4 and their 0.1 ms steps fall
    # below the resolution of a double, so compare steps only where they are resolvable.
    inner = (t > 0.1) & (t < traj.end_time - 0.1)
    assert np.all(np.diff(traj.arc_length(t[inner])) > 0.0)
    # away from the rest-to-rest ends (s_dot ~ t^3 there), the speed stays well clear of zero
    mid = (t > 1.0) & (t < 15.0)
    print(f"min s_dot on [1, 15] s: {sd[mid].min():.4e} m/s")
    assert sd[mid].min() > 1e-3


def test_motion_law_starts_and_ends_at_rest(traj: Trajectory) -> None:
    law = traj.motion_law
    dense = np.linspace(traj.start_time, traj.end_time, 1601)
    for order in (1, 2, 3):
        peak = np.abs(law(dense, order)).max()
        for t in (traj.start_time, traj.end_time):
            assert abs(float(law(t, order))) < 1e-12 * peak, (t, order)
    assert float(law(traj.start_time, 4)) != 0.0  # the 4th derivative is free: degree 7 = 3 + 3 + 1
    s, sd, sdd = traj.motion(np.array([-1.0, traj.end_time + 1.0]))
    np.testing.assert_array_equal(s, [0.0, traj.length])
    assert not sd.any() and not sdd.any()


def test_jerk_and_higher_derivatives_continuous_at_key_times(traj: Trajectory) -> None:
    """A degree-7 B-spline with simple interior knots is C^6: compare the polynomial pieces."""
    law = traj.motion_law
    assert law.k == S_PATH.spline_degree
    for order in range(3, 8):
        pp = PPoly.from_spline(law.derivative(order))
        x, c = pp.x, pp.c
        jumps = []
        for tk in traj.key_times[1:-1]:
            j = int(np.searchsorted(x, tk))
            assert x[j] == tk
            left = np.polyval(c[:, j - 1], x[j] - x[j - 1])
            right = c[-1, j]
            jumps.append(abs(left - right) / np.max(np.abs(c[-1])))
        if order <= 6:
            assert max(jumps) < 1e-9, (order, jumps)
        else:
            assert max(jumps) > 1e-3  # degree 7: the 7th derivative jumps at the knots


# --- Cartesian sampling ---------------------------------------------------------------


def test_tool_axis_perpendicular_to_path_plane(traj: Trajectory) -> None:
    g = S_PATH.gamma
    np.testing.assert_allclose(
        traj.tool_axis, -np.array([0.0, math.cos(g), math.sin(g)]), atol=1e-15
    )
    assert np.linalg.norm(traj.tool_axis) == pytest.approx(1.0, abs=1e-15)
    t = np.linspace(traj.start_time, traj.end_time, 4001)
    tip, vel, acc = traj.cartesian(t)
    assert np.abs((tip - traj.origin) @ traj.tool_axis).max() < 1e-12
    assert np.abs(vel @ traj.tool_axis).max() < 1e-12
    assert np.abs(acc @ traj.tool_axis).max() < 1e-12


def test_cartesian_velocity_and_acceleration_match_finite_differences(traj: Trajectory) -> None:
    t = _smooth_times(traj)
    tip, vel, acc = traj.cartesian(t)
    np.testing.assert_allclose(tip, traj.tool_tip(t), rtol=0, atol=0)
    np.testing.assert_allclose(_fd1(traj.tool_tip, t), vel, rtol=0, atol=REL * np.abs(vel).max())
    np.testing.assert_allclose(_fd2(traj.tool_tip, t), acc, rtol=0, atol=REL * np.abs(acc).max())
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), traj.speed(t), rtol=1e-12)


# --- joint commands (need trimule_mj.model.kinematics) --------------------------------------


def test_joint_rates_match_finite_differences(traj: Trajectory) -> None:
    t = _smooth_times(traj, n=200, seed=1)
    theta, theta_dot, theta_ddot = traj.sample(t)
    assert theta.shape == theta_dot.shape == theta_ddot.shape == (t.size, 5)
    position = lambda tt: traj.sample(tt)[0]  # noqa: E731
    for fd, exact in ((_fd1(position, t), theta_dot), (_fd2(position, t), theta_ddot)):
        err = np.abs(fd - exact).max(axis=0) / np.abs(exact).max(axis=0)
        print("relative FD error per joint:", np.array2string(err, precision=2))
        assert np.all(err < REL), err


def test_commands_inside_joint_limits(traj: Trajectory) -> None:
    margins = traj.joint_limit_margins(1601)
    report = ", ".join(f"{n} {m:.4g} rad" for n, m in zip(JOINT_NAMES, margins, strict=True))
    print(f"smallest joint-limit margins on the S path: {report}")
    print(
        "  (motor margins as limb length:",
        np.array2string(1e3 * margins[:3] / TRIMULE.screw_ratio, precision=2),
        "mm)",
    )
    assert np.all(margins > 0.0), report


def test_limit_margins_arithmetic() -> None:
    r = TRIMULE.screw_ratio
    theta = np.array(
        [
            [
                TRIMULE.limb_min * r + 1.0,
                0.5 * (TRIMULE.limb_min + TRIMULE.limb_max) * r,
                TRIMULE.limb_max * r - 2.0,
                TRIMULE.theta_c_limit - 0.25,
                TRIMULE.theta_a_min + 0.125,
            ]
        ]
    )
    np.testing.assert_allclose(
        limit_margins(theta),
        [1.0, 0.5 * (TRIMULE.limb_max - TRIMULE.limb_min) * r, 2.0, 0.25, 0.125],
        rtol=1e-12,
    )


# --- path files -------------------------------------------------------------------------


def _write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def test_bundled_s_path_file_round_trips(traj: Trajectory) -> None:
    bundled = Path(path_files.__file__).parent / "data" / "s_path.toml"
    loaded = load_path(bundled, check_workspace=False)
    t = np.linspace(-0.5, traj.end_time + 0.5, 3201)
    assert np.abs(loaded.tool_tip(t) - traj.tool_tip(t)).max() < 1e-12
    np.testing.assert_allclose(loaded.key_times, traj.key_times, rtol=0, atol=0)


def test_toml_round_trip_gives_the_same_tool_tip(tmp_path: Path, traj: Trajectory) -> None:
    loaded = load_path(_write(tmp_path, to_toml(traj)), check_workspace=False)
    t = np.linspace(traj.start_time, traj.end_time, 3201)
    assert np.abs(loaded.tool_tip(t) - traj.tool_tip(t)).max() < 1e-12
    for a, b in zip(loaded.cartesian(t), traj.cartesian(t), strict=True):
        assert np.abs(a - b).max() < 1e-12
    np.testing.assert_array_equal(loaded.tool_axis, traj.tool_axis)


def test_round_trip_passes_the_workspace_check(tmp_path: Path, traj: Trajectory) -> None:
    loaded = load_path(_write(tmp_path, to_toml(traj)))
    assert loaded.length == pytest.approx(traj.length, abs=1e-12)


def test_line_and_arc_path_with_start_time(tmp_path: Path) -> None:
    text = """
gamma_deg = 0.0
start_time_s = 1.0
[[segment]]
type = "line"
start_mm = [-50.0, -20.0]
end_mm = [0.0, -20.0]
end_time_s = 3.0
[[segment]]
type = "arc"
center_mm = [0.0, 0.0]
radius_mm = 20.0
start_deg = -90.0
sweep_deg = 180.0
end_time_s = 5.0
"""
    traj = load_path(_write(tmp_path, text), check_workspace=False)
    assert traj.duration == pytest.approx(4.0) and traj.start_time == 1.0
    assert traj.length == pytest.approx(0.05 + math.pi * 0.02, abs=1e-15)
    np.testing.assert_allclose(traj.tool_axis, [0.0, -1.0, 0.0], atol=1e-16)
    np.testing.assert_allclose(
        traj.tool_tip(np.array([5.0]))[0] - traj.origin, [0.0, 0.0, 0.02], atol=1e-15
    )
    t = np.linspace(1.05, 4.95, 40)
    t = t[np.abs(t - 3.0) > 0.05]
    _, vel, acc = traj.cartesian(t)
    np.testing.assert_allclose(_fd1(traj.tool_tip, t), vel, rtol=0, atol=REL * np.abs(vel).max())
    np.testing.assert_allclose(_fd2(traj.tool_tip, t), acc, rtol=0, atol=REL * np.abs(acc).max())


def test_single_segment_path_is_rest_to_rest(tmp_path: Path) -> None:
    text = (
        'gamma_deg = 0\n[[segment]]\ntype = "line"\n'
        "start_mm = [0, 0]\nend_mm = [10, 0]\nend_time_s = 2\n"
    )
    traj = load_path(_write(tmp_path, text), check_workspace=False)
    assert traj.speed(np.array([0.0, 2.0])) == pytest.approx([0.0, 0.0], abs=1e-15)
    assert traj.speed(np.array([1.0]))[0] > 0.0


_ARC = (
    'type = "arc"\ncenter_mm = [0.0, 0.0]\nradius_mm = 20.0\n'
    "start_deg = -90.0\nsweep_deg = 90.0\nend_time_s = 2.0\n"
)
_LINE_IN = 'type = "line"\nstart_mm = [-50.0, -20.0]\nend_mm = [0.0, -20.0]\nend_time_s = 1.0\n'


def _two(line: str = _LINE_IN, arc: str = _ARC, head: str = "gamma_deg = 0.0\n") -> str:
    return f"{head}[[segment]]\n{line}[[segment]]\n{arc}"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            _two(arc=_ARC.replace("start_deg = -90.0", "start_deg = -89.0")),
            r"segment 1 \(arc\) does not start where segment 0 \(line\) ends: gap",
        ),
        (
            _two(
                arc='type = "line"\nstart_mm = [0.0, -20.0]\n'
                "end_mm = [10.0, -10.0]\nend_time_s = 2.0\n"
            ),
            r"segment 1 \(line\) is not tangent to segment 0 \(line\): "
            r"tangent turns by 7\.854e-01 rad \(45 deg\)",
        ),
        (
            _two(arc=_ARC.replace("sweep_deg = 90.0", "sweep_deg = -90.0")),
            r"segment 1 \(arc\) is not tangent to segment 0 \(line\): tangent turns by 3\.14",
        ),
        (
            _two(arc=_ARC.replace("end_time_s = 2.0", "end_time_s = 1.0")),
            r"segment 1 \(arc\): end time 1\.0 s is not after its start time 1\.0 s",
        ),
        (
            _two(head="gamma_deg = 0.0\nstart_time_s = 1.5\n"),
            r"segment 0 \(line\): end time 1\.0 s is not after its start time 1\.5 s",
        ),
        (
            _two(arc=_ARC.replace("radius_mm = 20.0", "radius_mm = -20.0")),
            r"segment\[1\]\.radius_mm = -20\.0: expected a positive number",
        ),
        (
            _two(arc=_ARC.replace("radius_mm = 20.0", "radius_mm = 0")),
            r"segment\[1\]\.radius_mm = 0: expected a positive number",
        ),
        (
            _two(arc=_ARC.replace("sweep_deg = 90.0", "sweep_deg = 0.0")),
            r"segment\[1\]\.sweep_deg = 0\.0: expected a non-zero number",
        ),
        (
            _two(line=_LINE_IN.replace("end_mm = [0.0, -20.0]", "end_mm = [-50.0, -20.0]")),
            r"segment\[0\]\.end_mm = \[-50\.0, -20\.0\]: expected a point other than start_mm",
        ),
        (_two(arc=_ARC + "radius = 3.0\n"), r"unknown key segment\[1\]\.radius \(= 3\.0\)"),
        (
            _two(arc=_ARC.replace("sweep_deg = 90.0\n", "")),
            r"missing key segment\[1\]\.sweep_deg",
        ),
        (
            _two(line=_LINE_IN.replace("end_time_s = 1.0\n", "")),
            r"missing key segment\[0\]\.end_time_s",
        ),
        (
            _two(arc=_ARC.replace('type = "arc"', 'type = "spline"')),
            r"segment\[1\]\.type = 'spline': expected \"arc\" or \"line\"",
        ),
        (_two(arc=_ARC.replace('type = "arc"\n', "")), r"missing key segment\[1\]\.type"),
        (
            _two(arc=_ARC.replace("radius_mm = 20.0", 'radius_mm = "20"')),
            r"segment\[1\]\.radius_mm = '20': expected a finite number",
        ),
        (
            _two(arc=_ARC.replace("radius_mm = 20.0", "radius_mm = true")),
            r"segment\[1\]\.radius_mm = True: expected a finite number",
        ),
        (
            _two(arc=_ARC.replace("radius_mm = 20.0", "radius_mm = nan")),
            r"segment\[1\]\.radius_mm = nan: expected a finite number",
        ),
        (
            _two(line=_LINE_IN.replace("start_mm = [-50.0, -20.0]", "start_mm = [-50.0]")),
            r"segment\[0\]\.start_mm = \[-50\.0\]: expected a list of 2 finite numbers "
            r"\[x', z'\] \(mm\)",
        ),
        (_two(head="gamma_deg = 0.0\nspeed = 3\n"), r"unknown key speed \(= 3\)"),
        (_two(head=""), r"missing key gamma_deg"),
        (
            _two(head='gamma_deg = "-9.18"\n'),
            r"gamma_deg = '-9\.18': expected a finite number",
        ),
        ("gamma_deg = 0.0\n", r"missing key segment"),
        (
            "gamma_deg = 0.0\nsegment = 3\n",
            r"segment = 3: expected one or more \[\[segment\]\] tables",
        ),
        ("gamma_deg = 0.0\n[[segment\n", r"not valid TOML"),
        # Time badly out of proportion to length: the degree-7 interpolant runs backwards.
        (
            _two(
                line=_LINE_IN.replace("end_time_s = 1.0", "end_time_s = 0.05"),
                arc=_ARC.replace("end_time_s = 2.0", "end_time_s = 20.0"),
            ),
            r"segment 1 \(arc\): the motion law s\(t\) does not increase: s_dot = -",
        ),
    ],
)
def test_bad_path_file_is_rejected_with_its_reason(tmp_path: Path, text: str, match: str) -> None:
    f = _write(tmp_path, text)
    with pytest.raises(InputError, match=match) as info:
        load_path(f, check_workspace=False)
    assert str(info.value).startswith(f"{f}: ")


def test_missing_path_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"path file not found: .*nope\.toml"):
        load_path(tmp_path / "nope.toml")


@pytest.mark.parametrize("raw", [b"gamma_deg = 0.0\n\xff\xfe", b"\x00\x01\x02\x89PNG"])
def test_path_file_of_invalid_bytes_is_named(tmp_path: Path, raw: bytes) -> None:
    f = tmp_path / "binary.toml"
    f.write_bytes(raw)
    with pytest.raises(InputError, match=r"binary\.toml: not valid (UTF-8 text at byte \d+|TOML)"):
        load_path(f)


def test_path_leaving_the_workspace_is_rejected(tmp_path: Path) -> None:
    # 2 m out along x': no pose of the robot reaches it.
    text = (
        'gamma_deg = -9.18\n[[segment]]\ntype = "line"\nstart_mm = [0.0, 0.0]\n'
        "end_mm = [2000.0, 0.0]\nend_time_s = 10.0\n"
    )
    with pytest.raises(
        InputError, match=r"segment 0 \(line\) leaves the workspace at t = [0-9.]+ s, tool tip \("
    ):
        load_path(_write(tmp_path, text))


def test_path_object_rejects_bad_geometry_directly() -> None:
    with pytest.raises(InputError, match=r"segment 0 \(arc\): radius must be > 0, got -1\.0 m"):
        ToolPath([Arc((0.0, 0.0), -1.0, 0.0, 1.0)])
    with pytest.raises(InputError, match=r"at least one segment"):
        ToolPath([])
    with pytest.raises(InputError, match=r"need 3 key times for 2 segments"):
        Trajectory(ToolPath([Line((0, 0), (1, 0)), Line((1, 0), (2, 0))]), [0.0, 1.0], 0.0)


# --- outputs (need trimule_mj.model.kinematics) ---------------------------------------------


def test_write_path_outputs(tmp_path: Path, traj: Trajectory) -> None:
    from trimule_mj.path.outputs import csv_header, write_path_outputs

    out = tmp_path / "out"
    summary = write_path_outputs(traj, out, dt=0.01)
    assert sorted(p.name for p in out.iterdir()) == [
        ".trimule-output",
        "joints.png",
        "path_xz.png",
        "speed.png",
        "trajectory.csv",
    ]
    assert summary["length_mm"] == pytest.approx(1e3 * traj.length)
    assert summary["duration_s"] == pytest.approx(16.0)
    assert set(summary["joint_limit_margins"]) == set(JOINT_NAMES)
    assert all(m > 0 for m in summary["joint_limit_margins"].values())
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == csv_header()
    assert "theta_C_ddot_rad_s2" in rows[0] and "theta_1_dot_rad_s" in rows[0]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (1601, 7 + 15)
    np.testing.assert_allclose(data[:, 0], np.linspace(0.0, 16.0, 1601), atol=1e-12)
    np.testing.assert_allclose(data[:, 1:4], traj.tool_tip(data[:, 0]), atol=1e-15)
    check = data[::40]  # joint_motion costs ~1 ms a sample: spot-check every 40th row
    theta, theta_dot, theta_ddot = traj.sample(check[:, 0])
    np.testing.assert_allclose(
        check[:, 7:], np.hstack([theta, theta_dot, theta_ddot]), rtol=1e-15, atol=1e-15
    )
    np.testing.assert_allclose(
        data[:, 4:7], np.broadcast_to(traj.tool_axis, (1601, 3)), rtol=0, atol=0
    )
    for name in ("path_xz.png", "speed.png", "joints.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_write_path_outputs_leaves_nothing_on_failure(
    tmp_path: Path, traj: Trajectory, monkeypatch: pytest.MonkeyPatch
) -> None:
    from trimule_mj.path import outputs as path_outputs

    def boom(*args: object) -> None:
        raise RuntimeError("plot failed")

    monkeypatch.setattr(path_outputs, "_plot_joints", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="plot failed"):
        path_outputs.write_path_outputs(traj, out, dt=0.05)
    assert not out.exists()
    existing = tmp_path / "existing"
    existing.mkdir()
    (existing / "keep.txt").write_text("x")
    # A folder of the user's own files is refused before any work, and left as it was.
    with pytest.raises(InputError, match="holds files that trimule did not write"):
        path_outputs.write_path_outputs(traj, existing, dt=0.05)
    assert [p.name for p in existing.iterdir()] == ["keep.txt"]


def test_motion_evaluates_the_b_spline_motion_law() -> None:
    # motion() evaluates the power-basis copy of the motion law; the B-spline is the definition.
    path = s_path()
    t = np.linspace(path.start_time, path.end_time, 4001)[1:-1]
    s, sd, sdd = path.motion(t)
    for value, spline in (
        (s, path.motion_law),
        (sd, path.motion_law.derivative(1)),
        (sdd, path.motion_law.derivative(2)),
    ):
        ref = spline(t)
        assert np.max(np.abs(value - ref)) < 1e-13 * np.max(np.abs(ref))


def test_key_times_no_spline_can_pass_are_refused_naming_them() -> None:
    """Increasing but absurdly uneven key times (a start 1e108 s before the rest, as a
    hypothesis draw found) make the motion law's colocation matrix singular: an InputError
    naming them, not numpy's LinAlgError."""
    p = s_path()
    with pytest.raises(InputError, match=r"key times \[-4.4e\+108, 4.23.*no motion law"):
        Trajectory(p.path, [-4.4e108, 4.23, 8.0, 11.77, 16.0], p.gamma)


def test_trimule_path_prints_every_margin_with_its_unit(tmp_path: Path, capsys) -> None:
    """Each joint's margin in rad (limit_margins' unit), each motor's also as the limb length
    it moves in mm (1 rad of motor angle = 1e3 / screw_ratio mm)."""
    import re

    from trimule_mj.cli import main
    from trimule_mj.names import MOTOR_NAMES

    assert main(["path", "--out", str(tmp_path / "p")]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith("smallest joint-limit margins: ")
    items = line.split(": ", 1)[1].split(", ")
    assert len(items) == len(JOINT_NAMES)
    table = np.loadtxt(tmp_path / "p" / "trajectory.csv", delimiter=",", skiprows=1)
    expected = limit_margins(table[:, 7:12], TRIMULE)  # the joint commands, JOINT_NAMES order
    for name, item, margin in zip(JOINT_NAMES, items, expected, strict=True):
        motor = name in MOTOR_NAMES
        pattern = rf"{name} (\S+) rad" + (r" \((\S+) mm of limb\)" if motor else "")
        found = re.fullmatch(pattern, item)
        assert found, item
        assert float(found[1]) == pytest.approx(margin, rel=1e-3)
        if motor:
            assert float(found[2]) == pytest.approx(1e3 * margin / TRIMULE.screw_ratio, rel=1e-3)


def test_trimule_run_follows_a_path_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    import trimule_mj as tm
    from trimule_mj.cli import main

    text = (
        'gamma_deg = 0\n[[segment]]\ntype = "line"\n'
        "start_mm = [0, 0]\nend_mm = [10, 0]\nend_time_s = 0.3\n"
    )
    file = _write(tmp_path, text)
    argv = ["run", "--controller", "pid", "--duration", "0.2", "--no-rrd"]
    assert main([*argv, "--path", str(file), "--out", str(tmp_path / "line")]) == 0
    line = json.loads((tmp_path / "line" / "metrics.json").read_text())
    direct = tm.simulate("pid", path=load_path(file), duration=0.2, progress=False).metrics
    assert line["rmse_rad_all"] == direct["rmse_rad_all"]
    traces = np.load(tmp_path / "line" / "traces.npz")
    np.testing.assert_allclose(traces["tip_r"], load_path(file).tool_tip(traces["t"]), atol=1e-15)
    # The bundled S path's own file is the default path, bit for bit.
    bundled = Path(tm.__file__).parent / "path" / "data" / "s_path.toml"
    assert main([*argv, "--path", str(bundled), "--out", str(tmp_path / "s")]) == 0
    assert main([*argv, "--out", str(tmp_path / "default")]) == 0
    s = json.loads((tmp_path / "s" / "metrics.json").read_text())
    default = json.loads((tmp_path / "default" / "metrics.json").read_text())
    assert s["rmse_rad_all"] == default["rmse_rad_all"] != line["rmse_rad_all"]
    capsys.readouterr()
    # A bad file: exit 2, one line naming it, nothing written.
    bad = _write(tmp_path, text.replace('type = "line"', 'type = "spline"'), "bad.toml")
    assert main([*argv, "--path", str(bad), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip()
    assert str(bad) in err and "spline" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "bad").exists()
