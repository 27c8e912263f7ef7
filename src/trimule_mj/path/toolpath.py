"""Planar tool paths (lines and arcs), their B-spline motion law, and the paper's S path.

A path lies in the path plane P3-x'z' (eq. 58 of Zhao et al. 2024): the global frame B4-xyz
rotated by the machining angle gamma about x, with its origin at P3, the centre of the task
workspace. A path-frame point (x', z') sits at

.. math::

    p = R_x(\\gamma) (x', 0, z')^T + P_3, \\qquad
    P_3 = (q_{4,mid} + l_4) e_z + (l_5 + l_6) t, \\qquad
    t = R_x(\\gamma) (0, -1, 0)^T = -(0, \\cos\\gamma, \\sin\\gamma)^T,

and the tool axis t stays perpendicular to the path plane, pointing down, along the whole
path. The path is a chain of straight lines and circular arcs joined with a common tangent
(G1). The motion law is the arc length s(t), a B-spline of degree ``S_PATH.spline_degree``
(7) through (key time, cumulative arc length) at every segment end, with zero velocity,
acceleration and jerk at both ends (``make_interp_spline`` with
``bc_type=([(1, 0.), (2, 0.), (3, 0.)], [(1, 0.), (2, 0.), (3, 0.)])``). Tool-tip velocity and
acceleration follow by the chain rule from s_dot, s_ddot and each segment's exact first and
second derivative with respect to arc length; joint commands come from
:func:`trimule_mj.model.kinematics.joint_motion`.

Units: SI in code (m, s, rad). Path files use mm and degrees, as the paper's Table 3 does.

Path file format (TOML)::

    name = "my path"            # optional string, used in plot titles
    gamma_deg = -9.18           # machining angle: rotation of the path frame about x (deg)
    start_time_s = 0.0          # optional, default 0: time at the start of segment 0 (s)

    [[segment]]                 # one table per segment, in travel order
    type = "arc"                # circular arc in the x'z' plane
    center_mm = [99.8, 0.0]     # centre (x', z') (mm)
    radius_mm = 65.1            # radius (mm), > 0
    start_deg = 75.2            # angle of the start point about the centre, from +x' to +z' (deg)
    sweep_deg = -134.7          # signed swept angle (deg), non-zero: > 0 turns from +x' towards +z'
    end_time_s = 4.23           # time at the end of this segment (s), increasing along the path

    [[segment]]
    type = "line"               # straight line
    start_mm = [132.8, -56.1]   # start point (x', z') (mm)
    end_mm = [50.0, -100.0]     # end point (x', z') (mm), different from start_mm
    end_time_s = 8.0

Every key is checked: an unknown or missing key, a value of the wrong type or a non-finite
number, a non-positive radius, a zero sweep or zero-length line, times that do not increase,
consecutive segments that do not join with a common tangent (position gap above
:data:`POSITION_TOL` = 1e-9 m or tangent turn above :data:`ANGLE_TOL` = 1e-9 rad; a path
written by hand must therefore carry about ten significant digits at the joins), a motion law
whose s(t) does not increase, and a path that leaves the workspace (checked by inverse
kinematics at :data:`WORKSPACE_SAMPLES` times per segment) each raise
:class:`~trimule_mj.errors.InputError` naming the segment (index from 0, and type) and the
offending value.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
import numpy.typing as npt
from scipy.interpolate import BSpline, make_interp_spline

from trimule_mj.errors import InputError, SingularityError, WorkspaceError
from trimule_mj.parameters import S_PATH, TRIMULE, SPathParameters, TriMuleParameters

POSITION_TOL = 1e-9
"""Largest position gap between consecutive segments (m)."""

ANGLE_TOL = 1e-9
"""Largest turn of the tangent between consecutive segments (rad)."""

WORKSPACE_SAMPLES = 200
"""Times per segment at which :func:`load_path` checks the path against the workspace."""

"""Joint order of every command array: the three motor angles, then the wrist."""

S_PATH_POINT_NAMES = ("Ps", "P2", "P3", "P4", "Pe")
"""Names of the S path's key points (Table 3)."""


def _pair(values: npt.ArrayLike) -> tuple[float, float]:
    a = np.asarray(values, dtype=float).reshape(2)
    return (float(a[0]), float(a[1]))


def _wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return float(math.atan2(math.sin(angle), math.cos(angle)))


class Segment(Protocol):
    """A piece of a planar path, parameterised by its arc length u in [0, length]."""

    kind: ClassVar[str]

    @property
    def length(self) -> float: ...

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def tangent_at(self, u: float) -> np.ndarray: ...


@dataclass(frozen=True)
class Line:
    """A straight segment from ``start`` to ``end``, points (x', z') in the path frame (m)."""

    kind: ClassVar[str] = "line"
    start: tuple[float, float]
    end: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _pair(self.start))
        object.__setattr__(self, "end", _pair(self.end))

    @property
    def length(self) -> float:
        """Length (m)."""
        return float(math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def direction(self) -> np.ndarray:
        """Unit tangent, constant along the line."""
        d = np.subtract(self.end, self.start)
        return d / np.linalg.norm(d)

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point, d/du and d2/du2 at arc lengths ``u`` (N,) from the start; each (N, 2).

        .. math:: p(u) = p_0 + u\\,d, \\quad p' = d, \\quad p'' = 0.
        """
        u = np.asarray(u, dtype=float)
        d = self.direction
        p = np.asarray(self.start) + u[:, None] * d
        return p, np.broadcast_to(d, p.shape).copy(), np.zeros_like(p)

    def tangent_at(self, u: float) -> np.ndarray:
        """Unit tangent (2,) at arc length ``u``."""
        return self.direction


@dataclass(frozen=True)
class Arc:
    """A circular arc in the path frame.

    Attributes:
        center: centre (x', z') (m).
        radius: radius (m), > 0.
        start_angle: angle of the start point about the centre, from +x' towards +z' (rad).
        sweep: signed swept angle (rad); > 0 turns from +x' towards +z'.
    """

    kind: ClassVar[str] = "arc"
    center: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair(self.center))
        for name in ("radius", "start_angle", "sweep"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def length(self) -> float:
        """Arc length R |sweep| (m)."""
        return self.radius * abs(self.sweep)

    @property
    def end_angle(self) -> float:
        """Angle of the end point about the centre (rad), start_angle + sweep."""
        return self.start_angle + self.sweep

    def point_at_angle(self, angle: float) -> np.ndarray:
        """Point (2,) on the circle at ``angle`` (rad)."""
        return np.asarray(self.center) + self.radius * np.array([math.cos(angle), math.sin(angle)])

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point, d/du and d2/du2 at arc lengths ``u`` (N,) from the start; each (N, 2).

        With sigma = sign(sweep) and phi = start_angle + sigma u / R:

        .. math::

            p = c + R (\\cos\\phi, \\sin\\phi), \\quad
            p' = \\sigma (-\\sin\\phi, \\cos\\phi), \\quad
            p'' = -(\\cos\\phi, \\sin\\phi) / R.
        """
        u = np.asarray(u, dtype=float)
        sigma = math.copysign(1.0, self.sweep)
        phi = self.start_angle + sigma * u / self.radius
        radial = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        along = sigma * np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
        return np.asarray(self.center) + self.radius * radial, along, -radial / self.radius

    def tangent_at(self, u: float) -> np.ndarray:
        """Unit tangent (2,) at arc length ``u``."""
        return self.evaluate(np.array([u]))[1][0]


def _segment_label(i: int, segment: Segment) -> str:
    return f"segment {i} ({segment.kind})"


class Path:
    """A G1 chain of :class:`Line` and :class:`Arc` segments in the path frame (m).

    Args:
        segments: the segments in travel order.

    Raises:
        InputError: no segment, a segment of zero length or non-positive radius, or a join
            whose position gap exceeds :data:`POSITION_TOL` or whose tangent turns by more
            than :data:`ANGLE_TOL`; the message names the segment.
    """

    def __init__(self, segments: Sequence[Segment]) -> None:
        self.segments: tuple[Segment, ...] = tuple(segments)
        if not self.segments:
            raise InputError("a path needs at least one segment")
        for i, seg in enumerate(self.segments):
            if isinstance(seg, Arc) and not (math.isfinite(seg.radius) and seg.radius > 0.0):
                raise InputError(
                    f"{_segment_label(i, seg)}: radius must be > 0, got {seg.radius!r} m"
                )
            if not (math.isfinite(seg.length) and seg.length > 0.0):
                raise InputError(
                    f"{_segment_label(i, seg)}: length must be > 0, got {seg.length!r} m"
                )
        for i in range(1, len(self.segments)):
            prev, seg = self.segments[i - 1], self.segments[i]
            end_prev, t_prev = self._end(prev)
            start, t_next = self._start(seg)
            gap = float(np.linalg.norm(start - end_prev))
            if gap > POSITION_TOL:
                raise InputError(
                    f"{_segment_label(i, seg)} does not start where {_segment_label(i - 1, prev)} "
                    f"ends: gap {gap:.3e} m > {POSITION_TOL:g} m "
                    f"(start {_mm(start)} mm, previous end {_mm(end_prev)} mm)"
                )
            turn = abs(
                math.atan2(t_prev[0] * t_next[1] - t_prev[1] * t_next[0], float(t_prev @ t_next))
            )
            if turn > ANGLE_TOL:
                raise InputError(
                    f"{_segment_label(i, seg)} is not tangent to {_segment_label(i - 1, prev)}: "
                    f"tangent turns by {turn:.3e} rad ({math.degrees(turn):.6g} deg) "
                    f"> {ANGLE_TOL:g} rad"
                )
        self.lengths = np.array([seg.length for seg in self.segments])
        self.cumulative = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.length = float(self.cumulative[-1])
        ends = [self._end(seg)[0] for seg in self.segments]
        self.key_points = np.vstack([self._start(self.segments[0])[0], *ends])
        """Start of the path and the end of every segment, (n_segments + 1, 2) (m)."""

    @staticmethod
    def _start(seg: Segment) -> tuple[np.ndarray, np.ndarray]:
        p, d, _ = seg.evaluate(np.array([0.0]))
        return p[0], d[0]

    @staticmethod
    def _end(seg: Segment) -> tuple[np.ndarray, np.ndarray]:
        p, d, _ = seg.evaluate(np.array([seg.length]))
        return p[0], d[0]

    def segment_index(self, s: npt.ArrayLike) -> np.ndarray:
        """Index of the segment holding each arc length ``s`` (a join belongs to the next one)."""
        s = np.asarray(s, dtype=float)
        idx = np.searchsorted(self.cumulative, s, side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def evaluate(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point, unit tangent d/ds and d2/ds2 at path arc lengths ``s`` (N,); each (N, 2) (m).

        ``s`` outside [0, length] is clamped to the nearest end.
        """
        sv = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        idx = self.segment_index(sv)
        p, d1, d2 = (np.empty((sv.size, 2)) for _ in range(3))
        for i, seg in enumerate(self.segments):
            mask = idx == i
            if mask.any():
                p[mask], d1[mask], d2[mask] = seg.evaluate(sv[mask] - self.cumulative[i])
        return p, d1, d2

    def points(self, n_per_segment: int = 200) -> np.ndarray:
        """Points (M, 2) along the path, ``n_per_segment`` per segment including its ends (m)."""
        s = np.concatenate(
            [
                np.linspace(a, b, n_per_segment)
                for a, b in zip(self.cumulative[:-1], self.cumulative[1:], strict=True)
            ]
        )
        return self.evaluate(s)[0]


class SPath(Path):
    """The paper's S path (Fig. 5, Table 3): four arcs solved from the five key points.

    Arc PsP2 has its centre (x1, 0) on the x' axis and passes through Ps and P2. Arc P2P3 is
    tangent to it at P2 (its centre on the line P2-(x1, 0)) and passes through P3 = (0, 0); of
    the two arcs from P2 to P3 on that circle the shorter one is taken, as in Fig. 5, and the
    direction of arc PsP2 follows from tangency at P2. Arc P3P4 is the point reflection of arc
    P2P3 through P3, arc P4Pe that of arc PsP2, both traversed away from P3.

    .. math::

        x_1 = \\frac{|P_2|^2 - |P_s|^2}{2 (x_{P2} - x_{Ps})}, \\quad
        R_1 = |P_s - o_1|, \\quad
        o_2 = P_2 + R_2 n, \\; n = \\frac{o_1 - P_2}{R_1}, \\;
        R_2 = -\\frac{|P_2|^2}{2 P_2 \\cdot n}.

    Args:
        key_points: (x', z') of Ps, P2, P3, P4, Pe (5, 2) in the path frame (m).

    Attributes:
        x1, r1: centre abscissa and radius of arcs PsP2 and P4Pe (m).
        center1, center2: centres (2,) of arcs PsP2 and P2P3 (m); the others are their negatives.
        r2: radius of arcs P2P3 and P3P4 (m).
        theta_1s, theta_2s: the angles of Table 3 (rad): Ps = (x1 + R1 cos theta_1s,
            R1 sin theta_1s), P2 = (x2 + R2 cos theta_2s, z2 - R2 sin theta_2s).
        start_angles: start angle (rad) of each of the four arcs.

    Raises:
        InputError: P3 is not the origin, P4/Pe are not the reflections of P2/Ps, or the
            points admit no such arcs.
    """

    def __init__(self, key_points: npt.ArrayLike) -> None:
        pts = np.asarray(key_points, dtype=float)
        if pts.shape != (5, 2):
            raise InputError(f"S path needs five key points (x', z'), got shape {pts.shape}")
        ps, p2, p3, p4, pe = pts
        if np.any(np.abs(p3) > POSITION_TOL):
            raise InputError(f"S path: P3 must be the path-frame origin, got {_mm(p3)} mm")
        for name, p, q in (("P4", p4, -p2), ("Pe", pe, -ps)):
            if np.linalg.norm(p - q) > POSITION_TOL:
                raise InputError(
                    f"S path: {name} {_mm(p)} mm is not the reflection {_mm(q)} mm through P3"
                )
        if p2[0] == ps[0]:
            raise InputError("S path: Ps and P2 have the same x', so no centre (x1, 0) exists")
        x1 = float((p2 @ p2 - ps @ ps) / (2.0 * (p2[0] - ps[0])))
        c1 = np.array([x1, 0.0])
        r1 = float(np.linalg.norm(ps - c1))
        n = (c1 - p2) / r1
        if p2 @ n == 0.0:
            raise InputError("S path: no arc through P3 is tangent to arc PsP2 at P2")
        rho = float(-(p2 @ p2) / (2.0 * (p2 @ n)))  # signed: < 0 puts o2 on the far side of P2
        c2 = p2 + rho * n
        r2 = abs(rho)

        a2 = math.atan2(p2[1] - c2[1], p2[0] - c2[0])
        sweep2 = _wrap(math.atan2(-c2[1], -c2[0]) - a2)  # the shorter arc P2 -> P3
        arc2 = Arc(_pair(c2), r2, a2, sweep2)
        # Arc PsP2 runs in the sense that gives arc P2P3's tangent at P2.
        a1s = math.atan2(ps[1], ps[0] - x1)
        a1e = math.atan2(p2[1], p2[0] - x1)
        t_in = arc2.tangent_at(0.0)
        ccw = np.array([-math.sin(a1e), math.cos(a1e)])
        sigma1 = 1.0 if t_in @ ccw > 0 else -1.0
        sweep1 = sigma1 * ((sigma1 * (a1e - a1s)) % (2.0 * math.pi))
        arc1 = Arc(_pair(c1), r1, a1s, sweep1)
        arc3 = Arc(_pair(-c2), r2, _wrap(arc2.end_angle + math.pi), -sweep2)
        arc4 = Arc(_pair(-c1), r1, _wrap(arc1.end_angle + math.pi), -sweep1)
        super().__init__((arc1, arc2, arc3, arc4))

        self.x1 = x1
        self.r1 = r1
        self.center1 = c1
        self.center2 = c2
        self.r2 = r2
        self.theta_1s = a1s
        self.theta_2s = float(math.atan2(c2[1] - p2[1], p2[0] - c2[0]))
        self.start_angles = np.array([arc.start_angle for arc in (arc1, arc2, arc3, arc4)])


def _mm(p: npt.ArrayLike) -> str:
    return (
        "(" + ", ".join(f"{1e3 * v:.6g}" for v in np.atleast_1d(np.asarray(p, dtype=float))) + ")"
    )


def rotation_x(angle: float) -> np.ndarray:
    """Rx(angle) (3, 3), the rotation of eq. (58)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def limit_margins(theta_r: npt.ArrayLike, params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Smallest distance of joint commands to their limits, per joint (5,) (rad).

    Limits: motor angles theta_i in [limb_min, limb_max] * screw_ratio; theta_C within
    +/- theta_c_limit; theta_A in [theta_a_min, theta_a_max]. A negative margin means a limit
    is exceeded.

    Args:
        theta_r: joint commands (N, 5) in :data:`JOINT_NAMES` order (rad).
        params: the robot.
    """
    theta = np.atleast_2d(np.asarray(theta_r, dtype=float))
    lo = np.array(
        [params.limb_min * params.screw_ratio] * 3 + [-params.theta_c_limit, params.theta_a_min]
    )
    hi = np.array(
        [params.limb_max * params.screw_ratio] * 3 + [params.theta_c_limit, params.theta_a_max]
    )
    return np.minimum(theta - lo, hi - theta).min(axis=0)


class Trajectory:
    """A path in the path plane timed by a B-spline arc-length law, with its joint commands.

    Args:
        path: the path in the path frame (m).
        key_times: time at the path start and at the end of each segment,
            (n_segments + 1,) (s), strictly increasing.
        gamma: machining angle, rotation of the path frame about x (rad).
        params: the robot (fixes P3 and the tool length).
        key_point_names: a label for each key point (defaults to P0, P1, ...).
        name: a label for plots.
        spline_degree: odd degree k of the motion law; the first (k - 1) / 2 derivatives
            vanish at both ends.

    Raises:
        InputError: wrong number of key times, times not finite or not increasing, or a
            motion law whose s_dot is not positive inside the motion (the message names the
            segment, the time and s_dot).

    Times outside [start_time, end_time] hold the path's start or end at rest.
    """

    def __init__(
        self,
        path: Path,
        key_times: npt.ArrayLike,
        gamma: float,
        params: TriMuleParameters = TRIMULE,
        key_point_names: Sequence[str] | None = None,
        name: str = "path",
        spline_degree: int = S_PATH.spline_degree,
    ) -> None:
        times = np.asarray(key_times, dtype=float)
        n_seg = len(path.segments)
        if times.shape != (n_seg + 1,):
            raise InputError(
                f"need {n_seg + 1} key times for {n_seg} segments, got shape {times.shape}"
            )
        if not np.all(np.isfinite(times)):
            raise InputError(f"key times must be finite, got {times.tolist()}")
        for i in range(n_seg):
            if not times[i + 1] > times[i]:
                raise InputError(
                    f"{_segment_label(i, path.segments[i])}: end time {float(times[i + 1])!r} s "
                    f"is not after its start time {float(times[i])!r} s"
                )
        if spline_degree < 1 or spline_degree % 2 == 0:
            raise InputError(f"spline_degree must be odd and positive, got {spline_degree}")
        self.path = path
        self.key_times = times
        self.gamma = float(gamma)
        self.params = params
        self.name = name
        self.key_point_names = (
            tuple(key_point_names)
            if key_point_names is not None
            else tuple(f"P{i}" for i in range(n_seg + 1))
        )
        if len(self.key_point_names) != n_seg + 1:
            raise InputError(f"need {n_seg + 1} key point names, got {len(self.key_point_names)}")

        self.rotation = rotation_x(self.gamma)
        """Rx(gamma): path-frame (x', y', z') to global (3, 3)."""
        self.tool_axis = self.rotation @ np.array([0.0, -1.0, 0.0])
        """Tool axis t (3,): unit, perpendicular to the path plane, pointing down."""
        self.origin = (
            params.workspace_centre
            + np.array([0.0, 0.0, params.l4])
            + params.tool_length * self.tool_axis
        )
        """P3 in the global frame (3,) (m)."""
        self._plane = self.rotation[:, [0, 2]].T  # rows: x' and z' axes in the global frame

        zero = [(order, 0.0) for order in range(1, (spline_degree - 1) // 2 + 1)]
        self.motion_law: BSpline = make_interp_spline(
            times, path.cumulative, k=spline_degree, bc_type=(zero, zero)
        )
        """s(t), the arc length along the path (m) as a B-spline in time (s)."""
        self._speed_law = self.motion_law.derivative(1)
        self._accel_law = self.motion_law.derivative(2)
        self._check_increasing()

    def _check_increasing(self) -> None:
        n = WORKSPACE_SAMPLES
        for i in range(len(self.path.segments)):
            t = np.linspace(self.key_times[i], self.key_times[i + 1], n + 1)
            if i == 0:
                t = t[1:]
            if i == len(self.path.segments) - 1:
                t = t[:-1]
            sd = self._speed_law(t)
            j = int(np.argmin(sd))
            if not sd[j] > 0.0:
                raise InputError(
                    f"{_segment_label(i, self.path.segments[i])}: the motion law s(t) does not "
                    f"increase: s_dot = {sd[j]:.3e} m/s at t = {t[j]:.6g} s; choose key times "
                    f"closer to proportional to the segment lengths"
                )

    @property
    def start_time(self) -> float:
        """Time at the path start (s)."""
        return float(self.key_times[0])

    @property
    def end_time(self) -> float:
        """Time at the path end (s)."""
        return float(self.key_times[-1])

    @property
    def duration(self) -> float:
        """Motion time end_time - start_time (s)."""
        return self.end_time - self.start_time

    @property
    def length(self) -> float:
        """Path length (m)."""
        return self.path.length

    @property
    def key_points(self) -> np.ndarray:
        """Key points (path start and every segment end) in the global frame (n + 1, 3) (m)."""
        return self.to_global(self.path.key_points)

    def to_global(self, points: npt.ArrayLike) -> np.ndarray:
        """Map path-frame points (N, 2) (x', z') to the global frame (N, 3), eq. (58)."""
        return self.origin + np.atleast_2d(np.asarray(points, dtype=float)) @ self._plane

    def _times(self, t: npt.ArrayLike) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1:
            raise ValueError(f"t must be a scalar or a 1-D array, got shape {t.shape}")
        return t

    def motion(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s (m), s_dot (m/s) and s_ddot (m/s^2) at times ``t`` (N,); each (N,)."""
        t = self._times(t)
        inside = (t > self.start_time) & (t < self.end_time)
        s = np.where(t <= self.start_time, 0.0, self.length)
        sd = np.zeros_like(t)
        sdd = np.zeros_like(t)
        ti = t[inside]
        s[inside] = np.clip(self.motion_law(ti), 0.0, self.length)
        sd[inside] = self._speed_law(ti)
        sdd[inside] = self._accel_law(ti)
        return s, sd, sdd

    def arc_length(self, t: npt.ArrayLike) -> np.ndarray:
        """Arc length s(t) travelled along the path (N,) (m)."""
        return self.motion(t)[0]

    def speed(self, t: npt.ArrayLike) -> np.ndarray:
        """Tool-tip speed |v| = s_dot(t) (N,) (m/s)."""
        return self.motion(t)[1]

    def tool_tip(self, t: npt.ArrayLike) -> np.ndarray:
        """Tool-tip position C (N, 3) in the global frame (m) at times ``t`` (N,) (s)."""
        return self.to_global(self.path.evaluate(self.arc_length(t))[0])

    def cartesian(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool-tip position (m), velocity (m/s) and acceleration (m/s^2), each (N, 3).

        By the chain rule, with p(s) the path point and R = Rx(gamma):

        .. math::

            \\dot p = R\\,p'(s)\\,\\dot s, \\qquad
            \\ddot p = R\\,(p''(s)\\,\\dot s^2 + p'(s)\\,\\ddot s).
        """
        s, sd, sdd = self.motion(t)
        p, d1, d2 = self.path.evaluate(s)
        vel = (d1 * sd[:, None]) @ self._plane
        acc = (d2 * (sd**2)[:, None] + d1 * sdd[:, None]) @ self._plane
        return self.to_global(p), vel, acc

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint commands theta_r, theta_r_dot, theta_r_ddot, each (N, 5) in joint order.

        :data:`JOINT_NAMES` order: motor angles (rad, rad/s, rad/s^2) then theta_C, theta_A, from
        :func:`trimule_mj.model.kinematics.joint_motion` (inverse kinematics and Jacobians).

        Raises:
            WorkspaceError: a command outside a joint or stroke limit.
            SingularityError: a pose at or near a singularity.
        """
        from trimule_mj.model.kinematics import joint_motion

        tip, vel, acc = self.cartesian(t)
        return joint_motion(tip, vel, acc, self.tool_axis, self.params)

    def joint_limit_margins(self, n_samples: int = 1601) -> np.ndarray:
        """Smallest joint-limit margin per joint (5,) (rad) over ``n_samples`` uniform times.

        See :func:`limit_margins` for the limits.
        """
        theta, _, _ = self.sample(np.linspace(self.start_time, self.end_time, n_samples))
        return limit_margins(theta, self.params)

    def to_toml(self) -> str:
        """This trajectory as a path file (see the module docstring); floats at full precision."""
        lines = [
            f"name = {_toml_string(self.name)}",
            f"gamma_deg = {math.degrees(self.gamma)!r}",
            f"start_time_s = {self.start_time!r}",
        ]
        for seg, t_end in zip(self.path.segments, self.key_times[1:], strict=True):
            lines += ["", "[[segment]]", f'type = "{seg.kind}"']
            if isinstance(seg, Arc):
                lines += [
                    f"center_mm = [{1e3 * seg.center[0]!r}, {1e3 * seg.center[1]!r}]",
                    f"radius_mm = {1e3 * seg.radius!r}",
                    f"start_deg = {math.degrees(seg.start_angle)!r}",
                    f"sweep_deg = {math.degrees(seg.sweep)!r}",
                ]
            elif isinstance(seg, Line):
                lines += [
                    f"start_mm = [{1e3 * seg.start[0]!r}, {1e3 * seg.start[1]!r}]",
                    f"end_mm = [{1e3 * seg.end[0]!r}, {1e3 * seg.end[1]!r}]",
                ]
            else:  # pragma: no cover - only Line and Arc exist
                raise TypeError(f"cannot write segment of type {type(seg).__name__}")
            lines.append(f"end_time_s = {float(t_end)!r}")
        return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def s_path(params: TriMuleParameters = TRIMULE, spath: SPathParameters = S_PATH) -> Trajectory:
    """The paper's S path (Table 3, eq. 58) timed by the degree-7 B-spline law (16 s).

    Args:
        params: the robot (fixes P3 and the tool length).
        spath: key points, machining angle and timing.

    Returns:
        The trajectory; ``trajectory.path`` is the :class:`SPath` with the solved arcs.
    """
    path = SPath(np.asarray(spath.key_points_mm, dtype=float) / 1000.0)
    return Trajectory(
        path,
        spath.key_times,
        spath.gamma,
        params,
        key_point_names=S_PATH_POINT_NAMES,
        name="S path",
        spline_degree=spath.spline_degree,
    )


# --- path files -------------------------------------------------------------------------

_TOP_KEYS = {"name", "gamma_deg", "start_time_s", "segment"}
_SEGMENT_KEYS = {
    "arc": ("center_mm", "radius_mm", "start_deg", "sweep_deg", "end_time_s"),
    "line": ("start_mm", "end_mm", "end_time_s"),
}


def _number(table: dict[str, Any], key: str, where: str) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: {key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{where}: {key} must be finite, got {value!r}")
    return float(value)


def _point(table: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    value = table[key]
    if (
        not isinstance(value, list)
        or len(value) != 2
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
    ):
        raise InputError(
            f"{where}: {key} must be a list of two numbers [x', z'] (mm), got {value!r}"
        )
    if not all(math.isfinite(v) for v in value):
        raise InputError(f"{where}: {key} must be finite, got {value!r}")
    return (float(value[0]) / 1000.0, float(value[1]) / 1000.0)


def _check_keys(
    table: dict[str, Any], allowed: Sequence[str], required: Sequence[str], where: str
) -> None:
    for key in table:
        if key not in allowed:
            raise InputError(
                f"{where}: unknown key {key!r} (allowed: {', '.join(sorted(allowed))})"
            )
    for key in required:
        if key not in table:
            raise InputError(f"{where}: missing key {key!r}")


def _parse_segment(i: int, table: Any) -> tuple[Segment, float]:
    if not isinstance(table, dict):
        raise InputError(f"segment {i}: must be a table, got {table!r}")
    kind = table.get("type")
    if kind is None:
        raise InputError(f'segment {i}: missing key \'type\' ("arc" or "line")')
    if kind not in _SEGMENT_KEYS:
        raise InputError(f'segment {i}: type must be "arc" or "line", got {kind!r}')
    where = f"segment {i} ({kind})"
    keys = _SEGMENT_KEYS[kind]
    _check_keys(table, ("type", *keys), keys, where)
    end_time = _number(table, "end_time_s", where)
    if kind == "arc":
        radius = _number(table, "radius_mm", where)
        if radius <= 0.0:
            raise InputError(f"{where}: radius_mm must be > 0, got {table['radius_mm']!r}")
        sweep = _number(table, "sweep_deg", where)
        if sweep == 0.0:
            raise InputError(f"{where}: sweep_deg must be non-zero, got {table['sweep_deg']!r}")
        seg: Segment = Arc(
            _point(table, "center_mm", where),
            radius / 1000.0,
            math.radians(_number(table, "start_deg", where)),
            math.radians(sweep),
        )
    else:
        start, end = _point(table, "start_mm", where), _point(table, "end_mm", where)
        if start == end:
            raise InputError(f"{where}: end_mm equals start_mm {table['start_mm']!r}: zero length")
        seg = Line(start, end)
    return seg, end_time


def load_path(
    file: str | os.PathLike[str],
    params: TriMuleParameters = TRIMULE,
    *,
    check_workspace: bool = True,
) -> Trajectory:
    """Read a path file (TOML, format in the module docstring) into a :class:`Trajectory`.

    Args:
        file: the path file.
        params: the robot.
        check_workspace: check by inverse kinematics, at :data:`WORKSPACE_SAMPLES` times per
            segment, that the tool can follow the path.

    Raises:
        InputError: the file is missing, not TOML, or describes an invalid path; the message
            starts with the file name and names the segment and the offending value.
    """
    try:
        with open(file, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"{file}: cannot read path file: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{file}: not valid TOML: {exc}") from None
    try:
        _check_keys(data, sorted(_TOP_KEYS), ("gamma_deg", "segment"), "path file")
        gamma = math.radians(_number(data, "gamma_deg", "path file"))
        start_time = _number(data, "start_time_s", "path file") if "start_time_s" in data else 0.0
        name = data.get("name", os.path.basename(os.fspath(file)))
        if not isinstance(name, str):
            raise InputError(f"path file: name must be a string, got {name!r}")
        tables = data["segment"]
        if not isinstance(tables, list) or not tables:
            raise InputError("path file: 'segment' must be one or more [[segment]] tables")
        parsed = [_parse_segment(i, table) for i, table in enumerate(tables)]
        traj = Trajectory(
            Path([seg for seg, _ in parsed]),
            [start_time, *(t for _, t in parsed)],
            gamma,
            params,
            name=name,
        )
        if check_workspace:
            _check_workspace(traj)
    except InputError as exc:
        raise InputError(f"{file}: {exc}") from None
    return traj


def _check_workspace(traj: Trajectory) -> None:
    """Raise InputError naming the segment, time and tip where inverse kinematics fails."""
    from trimule_mj.model.kinematics import inverse_kinematics

    for i, seg in enumerate(traj.path.segments):
        t = np.linspace(traj.key_times[i], traj.key_times[i + 1], WORKSPACE_SAMPLES)
        for tk, tip in zip(t, traj.tool_tip(t), strict=True):  # inverse_kinematics takes one pose
            try:
                inverse_kinematics(tip, traj.tool_axis, traj.params)
            except (WorkspaceError, SingularityError) as exc:
                raise InputError(
                    f"{_segment_label(i, seg)} leaves the workspace at t = {tk:.6g} s, "
                    f"tool tip {_mm(tip)} mm: {exc}"
                ) from exc
