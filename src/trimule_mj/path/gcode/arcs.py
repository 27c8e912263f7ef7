"""An arc block's words (G2, G3) checked and read into its in-plane centre and radius: offsets
I J K relative to the start (the centre then moved onto the chord's bisector, so that the end
point is exact) or a radius R (negative: the long way round). Every refusal names the word."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from trimule_mj.path.gcode.codes import Code, Plane
from trimule_mj.path.gcode.geometry import (
    FULL_CIRCLE_TOL,
    chord,
    in_plane,
    onto_bisector,
    radius_centre,
)
from trimule_mj.path.gcode.lexer import Line, Word
from trimule_mj.path.gcode.units import Units

RADIUS_TOL = 5e-5
"""Largest shortfall of an R-format radius against half the chord (m): 0.05 mm."""

CENTRE_RADIUS_TOL_MM = 2.0 * 0.01 * math.sqrt(2.0) * 1e-3
"""RS274/NGC's tolerance T on an arc by offsets whose radius to the end differs from its
radius to the start (m, in G21): 2 x 0.01 x sqrt(2) mm, LinuxCNC's default
CENTER_ARC_RADIUS_TOLERANCE_MM. The difference is accepted up to T, or up to 100 T while it is
at most :data:`SPIRAL_RELATIVE_TOL` of the larger radius (its ``arc_data_ijk``)."""

CENTRE_RADIUS_TOL_INCH = 2.0 * 0.001 * math.sqrt(2.0) * 0.0254
"""The same in G20 (m): 2 x 0.001 x sqrt(2) in, CENTER_ARC_RADIUS_TOLERANCE_INCH."""

SPIRAL_RELATIVE_TOL = 0.001
"""The relative share of that rule: 0.1 % of the larger radius (SPIRAL_RELATIVE_TOLERANCE)."""


def radius_mismatch_accepted(r1: float, r2: float, inch: bool = False) -> bool:
    """Whether radii ``r1`` to the start and ``r2`` to the end (m) of an arc by offsets are one
    arc by RS274/NGC's rule (:data:`CENTRE_RADIUS_TOL_MM`)."""
    tol = CENTRE_RADIUS_TOL_INCH if inch else CENTRE_RADIUS_TOL_MM
    err = abs(r1 - r2)
    return err <= tol or (err <= 100.0 * tol and err <= SPIRAL_RELATIVE_TOL * max(r1, r2))


MIN_RADIUS = 1e-9
"""Smallest arc radius accepted (m)."""


def arc_centre(
    line: Line,
    code: str,
    named: str,
    given: Mapping[str, Word],
    start: np.ndarray,
    end: np.ndarray,
    plane: Code,
    units: Units,
    absolute: bool = False,
    shift: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """The in-plane centre (2,) (m) and radius (m) of the arc ``code`` ("G2", "G3", written
    as ``named``) from pose ``start`` to ``end`` (5,) in ``plane``, from its words ``given``;
    ``absolute``: I J K are the centre itself (G90.1, in the work offset ``shift`` (3,) (m)),
    else offsets from the start (G91.1).
    Without an in-plane end point an arc by offsets is a full circle (its end is its start).

    Raises:
        InputError: an offset out of the plane, R with offsets, neither, an R-format arc
            without an in-plane end point, radii that differ by more than
            :func:`radius_mismatch_accepted` accepts, an R too short for the chord or of zero,
            an R-format full circle, a radius below :data:`MIN_RADIUS`.
    """
    offsets, r_word = _arc_words(line, named, given, plane)
    s, e = in_plane(start, plane.name), in_plane(end, plane.name)
    assert plane.plane is not None
    if r_word is None:
        return _offset_centre(line, offsets, s, e, plane.plane, units, absolute, shift)
    return _radius_centre(line, code, r_word, s, e, plane.plane, units)


def _arc_words(
    line: Line, named: str, given: Mapping[str, Word], plane: Code
) -> tuple[list[Word], Word | None]:
    """The arc's offset words and its R word, checked against each other and the plane."""
    assert plane.plane is not None
    p = plane.plane
    offset_names = " and ".join(p.offset_letters)
    offsets = [w for w in given.values() if w.letter in "IJK"]
    for w in offsets:
        if w.letter not in p.offset_letters:
            raise line.error(
                w, f"not an arc offset in {plane.name} ({p.name} plane); expected {offset_names}"
            )
    r_word = given.get("R")
    if r_word is not None and offsets:
        raise line.error(
            r_word,
            f"an arc radius together with the offset {offsets[0].text}; expected either "
            f"{offset_names} or R",
        )
    if r_word is None and not offsets:
        raise line.error(
            named, f"arc with neither offsets nor a radius; expected {offset_names} or R"
        )
    if r_word is not None and not any(letter in given for letter in p.end_letters):
        raise line.error(
            named,
            f"an R-format arc without an end point in the {p.name} plane; expected "
            f"{' or '.join(p.end_letters)} (a full circle is written with {offset_names})",
        )
    return offsets, r_word


def _offset_centre(
    line: Line,
    offsets: list[Word],
    s: np.ndarray,
    e: np.ndarray,
    plane: Plane,
    units: Units,
    absolute: bool = False,
    shift: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """The centre start + (I J K in the plane) (or I J K itself plus the work offset
    ``shift``, ``absolute``; an offset left out is the start's coordinate then), moved onto
    the chord's bisector."""
    ofs = np.zeros(3)
    given = set()
    for w in offsets:
        ofs["IJK".index(w.letter)] = units.to_m(w.value)
        given.add("IJK".index(w.letter))
    i1, i2, _ = plane.axes
    if absolute:
        moved = np.zeros(3) if shift is None else shift
        c = np.array([ofs[i] + moved[i] if i in given else s[k] for k, i in enumerate((i1, i2))])
    else:
        c = s + np.array([ofs[i1], ofs[i2]])
    r1 = float(np.hypot(*(s - c)))
    r2 = float(np.hypot(*(e - c)))
    first = offsets[0]
    if not radius_mismatch_accepted(r1, r2, units.inch):
        tol = CENTRE_RADIUS_TOL_INCH if units.inch else CENTRE_RADIUS_TOL_MM
        raise line.error(
            first,
            f"radius to end {units.length_text(r2)} differs from radius to start "
            f"{units.length_text(r1)} by {units.length_text(abs(r1 - r2))} (RS274/NGC accepts "
            f"up to {units.length_text(tol)}, or up to 100 times that within 0.1 % of the "
            "radius)",
        )
    c = onto_bisector(s, e, c)
    radius = float(np.hypot(*(s - c)))
    if not radius >= MIN_RADIUS:
        raise line.error(first, f"arc radius {units.length_text(radius)} is too small")
    return c, radius


def _radius_centre(
    line: Line, code: str, r_word: Word, s: np.ndarray, e: np.ndarray, plane: Plane, units: Units
) -> tuple[np.ndarray, float]:
    """The centre at |R| from both ends, on the side G2/G3 and R's sign say."""
    if r_word.value == 0.0:
        raise line.error(r_word, "arc radius must not be 0")
    length = chord(s, e)
    if length < FULL_CIRCLE_TOL:
        offset_names = " and ".join(plane.offset_letters)
        raise line.error(
            r_word, f"an R-format arc cannot be a full circle; expected {offset_names}"
        )
    r = units.to_m(r_word.value)
    radius = abs(r)
    if radius < length / 2.0 - RADIUS_TOL:
        raise line.error(
            r_word,
            f"radius too small to reach the end point {units.length_text(length)} away "
            f"(> 0.05 mm short)",
        )
    radius = max(radius, length / 2.0)
    if not radius >= MIN_RADIUS:
        raise line.error(r_word, f"arc radius {units.length_text(radius)} is too small")
    side = (1.0 if code == "G3" else -1.0) * math.copysign(1.0, r)
    return radius_centre(s, e, radius, side), radius
