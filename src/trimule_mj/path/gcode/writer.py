"""The S-path writer: the paper's S path (:class:`~trimule_mj.path.geometry.SPath`) as a G-code
program, path-frame (x', z') as work (X, Y) = (x', -z')."""

from __future__ import annotations

import math

import numpy as np

from trimule_mj.parameters import S_PATH, SPathParameters
from trimule_mj.path.geometry import Arc, SPath


def _number(v: float) -> str:
    """``v`` with up to 10 decimals, trailing zeros stripped, -0 written 0."""
    s = f"{v:.10f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def s_path_gcode(spath: SPathParameters = S_PATH) -> str:
    """The S path (:class:`~trimule_mj.path.geometry.SPath` of ``spath.key_points_mm``) as a
    G-code program: work (X, Y) = path-frame (x', -z') in mm, so a path-frame arc that turns
    from +x' towards +z' is a G2; the start Ps is the initial positioning G0; F2400 (mm/min);
    N numbers 10, 20, ...; numbers with up to 10 decimals.
    """
    path = SPath(np.asarray(spath.key_points_mm, dtype=float) / 1000.0)
    points = [(x, -z) for x, z in spath.key_points_mm]
    lines = [
        "(TriMule S path, Zhao et al. 2024 Table 3; work frame: G54 = P3, "
        f"tilt {math.degrees(spath.gamma):g} deg; X = x', Y = -z')",
        "G21 G90 G17 G94 G54",
        f"G0 X{_number(points[0][0])} Y{_number(points[0][1])} Z0 A0 C0",
        "F2400",
    ]
    for k, seg in enumerate(path.segments):
        assert isinstance(seg, Arc)
        (sx, sy), (ex, ey) = points[k], points[k + 1]
        i = 1000.0 * seg.center[0] - sx
        j = -1000.0 * seg.center[1] - sy
        code = "G3" if seg.sweep < 0 else "G2"
        lines.append(f"{code} X{_number(ex)} Y{_number(ey)} I{_number(i)} J{_number(j)}")
    lines.append("M30")
    numbered = [lines[0]] + [f"N{10 * (k + 1)} {t}" for k, t in enumerate(lines[1:])]
    return "\n".join(numbered) + "\n"
