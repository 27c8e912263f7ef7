"""Path files: the TOML format of a tool path, its reader :func:`load_path` and its writer.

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
:data:`~trimule_mj.path.geometry.POSITION_TOL` = 1e-9 m or tangent turn above
:data:`~trimule_mj.path.geometry.ANGLE_TOL` = 1e-9 rad; a path written by hand must therefore
carry about ten significant digits at the joins), a motion law whose s(t) does not increase, and
a path that leaves the workspace (checked by inverse kinematics at
:data:`~trimule_mj.path.motion.WORKSPACE_SAMPLES` times per segment) each raise
:class:`~trimule_mj.errors.InputError` naming the segment (index from 0, and type) and the
offending value.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from trimule_mj.errors import InputError, SingularityError, WorkspaceError
from trimule_mj.model.joint_motion import first_refused_pose, inverse_kinematics
from trimule_mj.parameters import TRIMULE, TriMuleParameters
from trimule_mj.path.geometry import Arc, Line, Segment, ToolPath, mm_text, segment_label
from trimule_mj.path.motion import WORKSPACE_SAMPLES, Trajectory
from trimule_mj.tomlfile import TomlReader, read_toml

_TOP_KEYS = {"name", "gamma_deg", "start_time_s", "segment"}
_SEGMENT_KEYS = {
    "arc": ("center_mm", "radius_mm", "start_deg", "sweep_deg", "end_time_s"),
    "line": ("start_mm", "end_mm", "end_time_s"),
}


def _point(r: TomlReader, table: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    value = r.numbers(table[key], f"{where}.{key}", 2, "numbers [x', z'] (mm)")
    return (value[0] / 1000.0, value[1] / 1000.0)


def _parse_segment(r: TomlReader, i: int, table: Any) -> tuple[Segment, float]:
    where = f"segment[{i}]"
    if not isinstance(table, dict):
        raise r.fail(where, table, "expected a [[segment]] table")
    if "type" not in table:
        raise r.missing(f"{where}.type", '"arc" or "line"')
    kind = table["type"]
    if not isinstance(kind, str) or kind not in _SEGMENT_KEYS:
        raise r.fail(f"{where}.type", kind, 'expected "arc" or "line"')
    keys = _SEGMENT_KEYS[kind]
    r.table(table, where, ("type", *keys), keys)
    end_time = r.number(table["end_time_s"], f"{where}.end_time_s")
    if kind == "arc":
        radius = r.number(table["radius_mm"], f"{where}.radius_mm", positive=True)
        sweep = r.number(table["sweep_deg"], f"{where}.sweep_deg", nonzero=True)
        seg: Segment = Arc(
            _point(r, table, "center_mm", where),
            radius / 1000.0,
            math.radians(r.number(table["start_deg"], f"{where}.start_deg")),
            math.radians(sweep),
        )
    else:
        start, end = _point(r, table, "start_mm", where), _point(r, table, "end_mm", where)
        if start == end:
            raise r.fail(
                f"{where}.end_mm",
                table["end_mm"],
                "expected a point other than start_mm (zero length)",
            )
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
        InputError: the file is missing, not UTF-8 TOML, or describes an invalid path; the
            message starts with the file name and names the key (``segment[1].radius_mm``) or
            the segment, and the offending value.
    """
    data = read_toml(file, "path file")
    r = TomlReader(str(file))
    r.table(data, "", sorted(_TOP_KEYS), ("gamma_deg", "segment"))
    gamma = math.radians(r.number(data["gamma_deg"], "gamma_deg"))
    start_time = r.number(data["start_time_s"], "start_time_s") if "start_time_s" in data else 0.0
    name = r.string(data.get("name", os.path.basename(os.fspath(file))), "name")
    tables = data["segment"]
    if not isinstance(tables, list) or not tables:
        raise r.fail("segment", tables, "expected one or more [[segment]] tables")
    parsed = [_parse_segment(r, i, table) for i, table in enumerate(tables)]
    try:
        traj = Trajectory(
            ToolPath([seg for seg, _ in parsed]),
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
    """Raise InputError naming the segment, time and tip where inverse kinematics fails.

    Each segment's samples go through the batched inverse kinematics at once; only a segment
    that fails is walked pose by pose, to name the first failing time.
    """
    for i, seg in enumerate(traj.path.segments):
        t = np.linspace(traj.key_times[i], traj.key_times[i + 1], WORKSPACE_SAMPLES)
        tips = traj.tool_tip(t)
        axes = np.broadcast_to(traj.tool_axis, tips.shape)
        try:
            inverse_kinematics(tips, axes, traj.params)
            continue
        except (WorkspaceError, SingularityError):
            pass
        refused = first_refused_pose(tips, axes, traj.params)
        if refused is not None:
            k, exc = refused
            raise InputError(
                f"{segment_label(i, seg)} leaves the workspace at t = {t[k]:.6g} s, "
                f"tool tip {mm_text(tips[k])} mm: {exc}"
            ) from exc


def to_toml(trajectory: Trajectory) -> str:
    """A trajectory as a path file (format in the module docstring); floats at full precision."""
    lines = [
        f"name = {_toml_string(trajectory.name)}",
        f"gamma_deg = {math.degrees(trajectory.gamma)!r}",
        f"start_time_s = {trajectory.start_time!r}",
    ]
    for seg, t_end in zip(trajectory.path.segments, trajectory.key_times[1:], strict=True):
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
