"""G-code part programs: a lexer and modal interpreter for the RS274 subset a run can follow.

:func:`parse_program` turns a program's text into a :class:`Program`: its motion blocks
(:class:`Block`, lines G0/G1 and arcs G2/G3 with helices), the spindle and end events
(:class:`Event`) and the start pose. Everything is stored in the **work frame**, the program's
own coordinates (G54, the only work offset, changes nothing here; the caller places the work
frame on the robot), in SI units: X Y Z in m, A C in rad, feeds in m/s (a block that only
turns the head: rad/s). Programs are written in mm (G21, the default) or inches (G20); A and C
are always degrees and F is per minute (deg/min for a block that only turns the head).

Accepted words: G0 G1 G2 G3 G17 G18 G19 G20 G21 G54 G90 G91 G94, M3 M5 M30, and N F S X Y Z A C
I J K R. I J K are always relative to the arc start. Everything else is refused, and every
refusal is an :class:`~trimule_mj.errors.InputError` whose message names the file, the line,
the N number if any, and the word as written::

    part.nc:12 (N120): Q3: unsupported word; expected one of G0 G1 ... I J K R
    part.nc:20 (N200): I5.06: radius to end 4.94 mm differs from radius to start 5.06 mm by
        0.12 mm (> 0.05 mm)
    part.nc:3: column 9: "X1..2": not a number

:func:`s_path_gcode` writes the paper's S path (:class:`~trimule_mj.path.geometry.SPath`) as a
program: path-frame (x', z') is work (X, Y) = (x', -z').
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from trimule_mj.errors import InputError
from trimule_mj.parameters import S_PATH, SPathParameters
from trimule_mj.path.geometry import Arc, SPath

RADIUS_TOL = 5e-5
"""Largest difference between an arc's radius to its start and to its end (IJK format), and
largest shortfall of an R-format radius against half the chord (m): 0.05 mm."""

FULL_CIRCLE_TOL = 1e-9
"""An IJK arc whose in-plane chord is below this is a full circle (m)."""

MIN_RADIUS = 1e-9
"""Smallest arc radius accepted (m)."""

MIN_MOVE = 1e-12
"""A block whose tip moves less than this (m) is a rotary block if A or C turns by more than
this (rad), else it moves nothing and is dropped."""

MAX_VALUE = 1e9
"""Largest magnitude of a word's value, in the program's units."""

DISTANCE_TOL = 1e-13
"""Step at which the helix distance's Newton iteration stops (m)."""

SAMPLES_PER_TURN = 32
"""Samples per turn of a helix that seed the distance's Newton iteration."""

INCH = 0.0254
"""One inch (m)."""

MOTION_CODES = ("G0", "G1", "G2", "G3")
PLANES = ("G17", "G18", "G19")
G_CODES = (*MOTION_CODES, *PLANES, "G20", "G21", "G54", "G90", "G91", "G94")
M_CODES = ("M3", "M5", "M30")
LETTERS = ("N", "F", "S", "X", "Y", "Z", "A", "C", "I", "J", "K", "R")
EXPECTED = "expected one of " + " ".join((*G_CODES, *M_CODES, *LETTERS))

_GROUP = {
    **{c: "motion" for c in MOTION_CODES},
    **{c: "plane" for c in PLANES},
    "G20": "units",
    "G21": "units",
    "G90": "distance",
    "G91": "distance",
    "G94": "feed mode",
    "G54": "work offset",
    **{c: "M" for c in M_CODES},
}

_REFUSED_CODES = {
    "G4": "dwell",
    "G5": "spline",
    "G10": "setting offsets and tables",
    "G28": "return to home",
    "G30": "return to home",
    "G33": "spindle-synchronised motion",
    "G38.2": "probing",
    "G40": "cutter radius compensation (the program gives the tool tip)",
    "G41": "cutter radius compensation (the program gives the tool tip)",
    "G42": "cutter radius compensation (the program gives the tool tip)",
    "G43": "tool length offset",
    "G49": "tool length offset",
    "G53": "machine coordinates",
    **{f"G{n}": "another work offset (G54 is the only one)" for n in range(55, 60)},
    "G61": "exact path mode (the planner already stops exactly at corners)",
    "G64": "path blending (the planner stops exactly at corners)",
    **{f"G{n}": "canned cycle" for n in range(80, 90)},
    "G90.1": "absolute arc centres (I J K are always relative to the arc start)",
    "G91.1": "arc centre mode (I J K are always relative to the arc start)",
    "G92": "coordinate system offset",
    "G93": "inverse-time feed (F is a rate per minute, G94)",
    "G95": "feed per revolution (F is a rate per minute, G94)",
    "M0": "program pause",
    "M1": "optional pause",
    "M2": "program end (write M30)",
    "M4": "counter-clockwise spindle",
    "M6": "tool change",
    "M7": "coolant",
    "M8": "coolant",
    "M9": "coolant",
}

_REFUSED_LETTERS = {
    "T": "tool selection",
    "P": "parameter word",
    "Q": "parameter word",
    "L": "parameter word",
    "D": "cutter compensation number",
    "H": "tool length offset number",
    "O": "subroutine",
    "B": "axis not on this machine",
    "U": "axis not on this machine",
    "V": "axis not on this machine",
    "W": "axis not on this machine",
    "E": "extruder axis",
}

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)")
_RUN = re.compile(r"[+\-0-9.]*")
_BLANK = " \t\r"

# Per plane: the in-plane basis (e1, e2) and the normal, as axis indices (X, Y, Z = 0, 1, 2).
_AXES = {"G17": (0, 1, 2), "G18": (2, 0, 1), "G19": (1, 2, 0)}
_PLANE_NAME = {"G17": "XY", "G18": "ZX", "G19": "YZ"}
_OFFSET_AXIS = {"I": 0, "J": 1, "K": 2}
_AXIS_LETTERS = ("X", "Y", "Z", "A", "C")


@dataclass(frozen=True)
class Word:
    """One word of a line.

    Attributes:
        letter: the letter, upper case.
        value: its number (program units, as written).
        text: the word as written, letter and number (for messages: "I5.06").
        number: the number as written ("5.06").
        column: 1-based column of the letter.
    """

    letter: str
    value: float
    text: str
    number: str
    column: int


@dataclass(frozen=True)
class Event:
    """An M code that does not move: spindle on (M3), spindle off (M5), program end (M30).

    Attributes:
        line: 1-based line number.
        n: N number on that line, or None.
        code: "M3", "M5" or "M30".
        value: spindle speed (rev/min) for M3: the S word on its line, else the last S before
            it, else None; None for M5 and M30.
        block_index: index in :attr:`Program.blocks` of the first motion block after the event
            (``len(blocks)`` if none). M3 and M5 act before the motion on their line, M30 after.
    """

    line: int
    n: int | None
    code: str
    value: float | None
    block_index: int


def _frozen(a: npt.ArrayLike) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.flags.writeable = False
    return out


def _sigma(sigma: npt.ArrayLike, length: float) -> np.ndarray:
    return np.clip(np.asarray(sigma, dtype=float).reshape(-1), 0.0, length)


@dataclass(frozen=True, eq=False)
class Block:
    """One motion block in the work frame, SI units (m, rad, s).

    A block is parameterised by sigma in [0, length]: the tip's arc length (m) when the tip
    moves (``kind == "tip"``), else the head's turn sqrt(dA^2 + dC^2) (rad, ``"rotary"``). A and
    C are linear in sigma (RTCP: the tip follows its curve exactly while the head turns).

    Attributes:
        line: 1-based line number.
        n: N number, or None.
        text: the source line, stripped (comments kept).
        code: "G0", "G1", "G2" or "G3" (the modal code when the line gives only axis words).
        words: letter -> the word's number as written (every word but G and M codes).
        start: X Y Z (m), A C (rad) at the block start (5,).
        end: the same at the block end (5,).
        plane: "G17", "G18" or "G19", the plane active at the block.
        kind: "tip" or "rotary".
        length: the range of sigma (m or rad), > 0.
        feed: programmed rate along sigma (m/s, or rad/s for a rotary block); inf for G0.
        center: arc centre (3,) (m) after projection onto the chord's bisector, at the start's
            height along the normal; None for lines.
        normal: the plane's normal (3,): +Z (G17), +Y (G18), +X (G19); None for lines.
        radius: arc radius (m), 0 for lines.
        sweep: signed angle about ``normal`` (rad): G3 > 0, G2 < 0, a full circle +-2 pi; 0 for
            lines.
        rise: helical travel along ``normal`` (m), 0 for planar arcs and lines.
    """

    line: int
    n: int | None
    text: str
    code: str
    words: Mapping[str, str]
    start: np.ndarray
    end: np.ndarray
    plane: str
    kind: str
    length: float
    feed: float
    center: np.ndarray | None
    normal: np.ndarray | None
    radius: float
    sweep: float
    rise: float

    def _frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """The plane's basis e1, e2, normal (3,) each, and the start's angle about the centre."""
        i1, i2, i3 = _AXES[self.plane]
        eye = np.eye(3)
        e1, e2, nrm = eye[i1], eye[i2], eye[i3]
        assert self.center is not None
        rel = self.start[:3] - self.center
        return e1, e2, nrm, math.atan2(float(rel @ e2), float(rel @ e1))

    def evaluate(self, sigma: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip point p (m), dp/dsigma and d2p/dsigma2 (1/m) at ``sigma`` (N,), each (N, 3),
        work frame. ``sigma`` is clipped to [0, length]. A rotary block's tip stays put: its
        point is constant and its derivatives are zero.

        Arcs, with phi = phi0 + sweep sigma / L and the plane's basis (e1, e2, n):

        .. math::

            p = c + R (\\cos\\phi\\, e_1 + \\sin\\phi\\, e_2) + \\frac{\\text{rise}\\,\\sigma}{L} n,
            \\quad
            p' = \\frac{R\\,\\text{sweep}}{L} (-\\sin\\phi\\, e_1 + \\cos\\phi\\, e_2)
                + \\frac{\\text{rise}}{L} n, \\quad
            p'' = -R \\left(\\frac{\\text{sweep}}{L}\\right)^2
                (\\cos\\phi\\, e_1 + \\sin\\phi\\, e_2).
        """
        s = _sigma(sigma, self.length)
        if self.kind == "rotary":
            p = np.broadcast_to(self.start[:3], (s.size, 3)).copy()
            return p, np.zeros_like(p), np.zeros_like(p)
        if self.center is None:
            d = (self.end[:3] - self.start[:3]) / self.length
            p = self.start[:3] + s[:, None] * d
            return p, np.broadcast_to(d, p.shape).copy(), np.zeros_like(p)
        e1, e2, nrm, phi0 = self._frame()
        rate = self.sweep / self.length
        phi = phi0 + rate * s
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        radial = cos * e1 + sin * e2
        p = self.center + self.radius * radial + (self.rise / self.length) * s[:, None] * nrm
        d1 = self.radius * rate * (-sin * e1 + cos * e2) + (self.rise / self.length) * nrm
        d2 = -self.radius * rate * rate * radial
        return p, d1, d2

    def angles(self, sigma: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(A, C) (N, 2) (rad) at ``sigma`` (N,), clipped to [0, length], and d(A, C)/dsigma
        (2,) (rad/m, or rad/rad for a rotary block), constant along the block.

        Both are linear from start to end with no wrap: C from 350 to 10 deg turns by -340 deg.
        """
        s = _sigma(sigma, self.length)
        rate = (self.end[3:] - self.start[3:]) / self.length
        return self.start[3:] + s[:, None] * rate, rate

    def distance(self, points: npt.ArrayLike) -> np.ndarray:
        """Exact distance (m) from each work-frame point (N, 3) to the block's tip curve (N,).

        A line: to the foot of the perpendicular, clamped to the ends. A planar arc: with h the
        offset from the arc's plane and rho the in-plane distance to the centre,
        sqrt(h^2 + (rho - R)^2) where the ray from the centre through the point's projection
        crosses the sweep, else the nearer end. A helix: |x - p(phi)|^2 minimised over phi by
        Newton's method (safeguarded by bisection) from every local minimum of 32 samples per
        turn, to a step below :data:`DISTANCE_TOL`, and compared with both ends. A rotary block:
        the distance to its point.
        """
        x = np.asarray(points, dtype=float).reshape(-1, 3)
        a = self.start[:3]
        if self.kind == "rotary":
            return np.linalg.norm(x - a, axis=1)
        if self.center is None:
            d = (self.end[:3] - a) / self.length
            u = np.clip((x - a) @ d, 0.0, self.length)
            return np.linalg.norm(x - (a + u[:, None] * d), axis=1)
        ends = np.minimum(np.linalg.norm(x - a, axis=1), np.linalg.norm(x - self.end[:3], axis=1))
        e1, e2, nrm, phi0 = self._frame()
        rel = x - self.center
        u, v, w = rel @ e1, rel @ e2, rel @ nrm
        if self.rise == 0.0:
            theta = np.arctan2(v, u)
            turned = np.mod(math.copysign(1.0, self.sweep) * (theta - phi0), 2.0 * math.pi)
            inside = np.hypot(w, np.hypot(u, v) - self.radius)
            return np.where(turned <= abs(self.sweep), inside, ends)
        out = ends.copy()
        chunk = 4096
        for i in range(0, x.shape[0], chunk):
            sl = slice(i, i + chunk)
            out[sl] = np.minimum(out[sl], self._helix_distance(u[sl], v[sl], w[sl], phi0))
        return out

    def _helix_distance(
        self, u: np.ndarray, v: np.ndarray, w: np.ndarray, phi0: float
    ) -> np.ndarray:
        """Least distance (m) from points (u, v, w) in the helix's frame (centre at the origin,
        w along the normal) to the helix, over t = sigma / L in [0, 1]."""
        r, sw, rise, length = self.radius, self.sweep, self.rise, self.length
        m = max(4, math.ceil(SAMPLES_PER_TURN * abs(sw) / (2.0 * math.pi)))
        ts = np.linspace(0.0, 1.0, m + 1)
        phis = phi0 + sw * ts
        f = (
            (u[:, None] - r * np.cos(phis)) ** 2
            + (v[:, None] - r * np.sin(phis)) ** 2
            + (w[:, None] - rise * ts) ** 2
        )
        left = np.concatenate([np.full((f.shape[0], 1), np.inf), f[:, :-1]], axis=1)
        right = np.concatenate([f[:, 1:], np.full((f.shape[0], 1), np.inf)], axis=1)
        point, j = np.nonzero((f <= left) & (f <= right))
        uu, vv, ww = u[point], v[point], w[point]
        t = ts[j]
        lo = ts[np.maximum(j - 1, 0)]
        hi = ts[np.minimum(j + 1, m)]
        active = np.ones(t.size, dtype=bool)
        for _ in range(200):
            if not active.any():
                break
            phi = phi0 + sw * t
            cos, sin = np.cos(phi), np.sin(phi)
            du, dv, dw = uu - r * cos, vv - r * sin, ww - rise * t
            g1 = sw * r * (du * sin - dv * cos) - rise * dw
            g2 = sw * sw * r * (r + du * cos + dv * sin) + rise * rise
            hi = np.where(active & (g1 > 0.0), t, hi)
            lo = np.where(active & (g1 < 0.0), t, lo)
            newton = t - g1 / np.where(g2 > 0.0, g2, 1.0)
            ok = (g2 > 0.0) & (newton >= lo) & (newton <= hi)
            done = (ok & (np.abs(newton - t) * length < DISTANCE_TOL)) | (
                (hi - lo) * length < DISTANCE_TOL
            )
            t = np.where(active, np.where(ok, newton, 0.5 * (lo + hi)), t)
            active &= ~done
        phi = phi0 + sw * t
        dist = np.sqrt(
            (uu - r * np.cos(phi)) ** 2 + (vv - r * np.sin(phi)) ** 2 + (ww - rise * t) ** 2
        )
        best = np.full(u.shape, np.inf)
        np.minimum.at(best, point, dist)
        return best


@dataclass(frozen=True, eq=False)
class Program:
    """A parsed part program.

    Attributes:
        source: the file name, for messages.
        blocks: the motion blocks in order (a block that moves nothing is dropped and noted).
        events: the M3, M5 and M30 events in order.
        start: the start pose X Y Z (m) A C (rad) (5,): the end of a first motion block that is
            a G0 with X, Y and Z in G90 (that move is not a block), else all zero.
        notes: log lines: the initial positioning, dropped blocks.
    """

    source: str
    blocks: tuple[Block, ...]
    events: tuple[Event, ...]
    start: np.ndarray
    notes: tuple[str, ...]


class _Line:
    """The words of one line and how messages name it."""

    def __init__(self, source: str, number: int, raw: str) -> None:
        self.source = source
        self.number = number
        self.raw = raw
        self.text = raw.strip()
        self.n: int | None = None
        self.words: list[Word] = []

    def where(self) -> str:
        n = f" (N{self.n})" if self.n is not None else ""
        return f"{self.source}:{self.number}{n}"

    def error(self, word: Word | str, what: str) -> InputError:
        text = word.text if isinstance(word, Word) else word
        return InputError(f"{self.where()}: {text}: {what}")

    def lex_error(self, column: int, snippet: str, what: str) -> InputError:
        return InputError(f'{self.where()}: column {column}: "{snippet}": {what}')


def _lex(line: _Line) -> bool:
    """Fill ``line.words``; True when the line is a program delimiter (``%``)."""
    raw = line.raw
    if raw.strip(_BLANK) == "%":
        return True
    i, size = 0, len(raw)
    while i < size:
        ch = raw[i]
        if ch in _BLANK:
            i += 1
        elif ch == ";":
            break
        elif ch == "(":
            close = raw.find(")", i + 1)
            inner = raw.find("(", i + 1)
            if close < 0:
                raise line.lex_error(i + 1, raw[i:].rstrip(), 'unclosed comment; expected ")"')
            if 0 <= inner < close:
                raise line.lex_error(inner + 1, raw[i : close + 1], "nested comment")
            i = close + 1
        elif ch.isascii() and ch.isalpha():
            j = i + 1
            while j < size and raw[j] in " \t":
                j += 1
            run = _RUN.match(raw, j)
            number = run.group() if run else ""
            end = j + len(number)
            text = raw[i:end]
            if not number:
                raise line.lex_error(i + 1, ch, f"expected a number after {ch.upper()}")
            if not _NUMBER.fullmatch(number):
                raise line.lex_error(i + 1, text, "not a number")
            value = float(number)
            word = Word(ch.upper(), value, ch + number, number, i + 1)
            if not abs(value) < MAX_VALUE:
                raise line.error(word, f"out of range; expected a magnitude below {MAX_VALUE:g}")
            if word.letter == "N":
                if line.words:
                    raise line.error(word, "N must be the first word on the line")
                if not value.is_integer() or value < 0:
                    raise line.error(word, "expected a whole line number >= 0")
                line.n = int(value)
            line.words.append(word)
            i = end
        elif ch == "/":
            raise line.lex_error(i + 1, ch, "block delete is not supported")
        elif ch == "#":
            raise line.lex_error(i + 1, ch, "parameters are not supported")
        elif ch in "[]":
            raise line.lex_error(i + 1, ch, "expressions are not supported")
        elif ch == "%":
            raise line.lex_error(i + 1, ch, 'a program delimiter "%" must stand alone on a line')
        else:
            raise line.lex_error(
                i + 1, ch, "unexpected character; expected a word (letter and number) or comment"
            )
    return False


def _code_name(word: Word) -> str:
    v = word.value
    return f"{word.letter}{int(v)}" if v.is_integer() else f"{word.letter}{v:g}"


def _fmt(v: float) -> str:
    return f"{v:.6g}"


class _Interpreter:
    """The modal state and the blocks read so far."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.plane = "G17"
        self.inch = False
        self.incremental = False
        self.motion: str | None = None
        self.feed_tip: float | None = None
        self.feed_raw: float | None = None
        self.spindle: float | None = None
        self.pos: np.ndarray | None = None
        self.start = np.zeros(5)
        self.ended: int | None = None
        self.blocks: list[Block] = []
        self.events: list[Event] = []
        self.notes: list[str] = []

    def to_m(self, value: float) -> float:
        return value * INCH if self.inch else value / 1000.0

    def length_text(self, metres: float) -> str:
        """A length in the program's units: "4.94 mm", or "0.2 in (5.08 mm)" in G20."""
        mm = f"{_fmt(metres * 1e3)} mm"
        return f"{_fmt(metres / INCH)} in ({mm})" if self.inch else mm

    def line(self, line: _Line) -> None:
        words = line.words
        if not words:
            return
        if self.ended is not None:
            raise line.error(
                words[0],
                f"after M30 (program end, line {self.ended}); expected only comments or %",
            )
        codes: dict[str, tuple[str, Word]] = {}
        given: dict[str, Word] = {}
        for w in words:
            if w.letter in ("G", "M"):
                name = _code_name(w)
                if name not in _GROUP:
                    reason = _REFUSED_CODES.get(name)
                    what = f"unsupported code ({reason})" if reason else "unsupported code"
                    raise line.error(w, f"{what}; {EXPECTED}")
                group = _GROUP[name]
                if group in codes:
                    raise line.error(
                        w,
                        f"a second {group} code on this line (after {codes[group][1].text}); "
                        "expected one code per modal group",
                    )
                codes[group] = (name, w)
            elif w.letter in LETTERS:
                if w.letter in given:
                    raise line.error(
                        w, f"{w.letter} twice on this line (first {given[w.letter].text})"
                    )
                given[w.letter] = w
            else:
                reason = _REFUSED_LETTERS.get(w.letter)
                what = f"unsupported word ({reason})" if reason else "unsupported word"
                raise line.error(w, f"{what}; {EXPECTED}")

        if "plane" in codes:
            self.plane = codes["plane"][0]
        if "units" in codes:
            self.inch = codes["units"][0] == "G20"
        if "distance" in codes:
            self.incremental = codes["distance"][0] == "G91"
        if "F" in given:
            f = given["F"]
            if not f.value > 0.0:
                raise line.error(f, "feed rate must be > 0")
            self.feed_tip = self.to_m(f.value) / 60.0
            self.feed_raw = f.value
        if "S" in given:
            s = given["S"]
            if s.value < 0.0:
                raise line.error(s, "spindle speed must be >= 0")
            self.spindle = s.value
        m_code = codes.get("M", (None, None))[0]
        if m_code in ("M3", "M5"):
            value = self.spindle if m_code == "M3" else None
            self.events.append(Event(line.number, line.n, m_code, value, len(self.blocks)))
        if "motion" in codes:
            self.motion = codes["motion"][0]

        axes = [w for w in words if w.letter in _AXIS_LETTERS]
        arc_words = [w for w in words if w.letter in "IJKR"]
        if arc_words and self.motion not in ("G2", "G3"):
            mode = self.motion or "no motion code"
            raise line.error(arc_words[0], f"arc word in a {mode} block; expected G2 or G3")
        if axes or arc_words:
            if self.motion is None:
                raise line.error(
                    axes[0],
                    "axis word with no motion code active; expected G0, G1, G2 or G3 on or "
                    "before this line",
                )
            self.move(line, self.motion, codes.get("motion", (None, None))[1], given)
        if m_code == "M30":
            self.events.append(Event(line.number, line.n, "M30", None, len(self.blocks)))
            self.ended = line.number

    def move(self, line: _Line, code: str, code_word: Word | None, given: dict[str, Word]) -> None:
        first = self.pos is None
        base = np.zeros(5) if self.pos is None else self.pos
        end = base.copy()
        for k, letter in enumerate(_AXIS_LETTERS):
            if letter in given:
                value = given[letter].value
                value = self.to_m(value) if k < 3 else math.radians(value)
                end[k] = base[k] + value if self.incremental else value
        if not np.all(np.isfinite(end)):
            raise line.error(next(iter(given.values())), "position out of range")
        words_text = " ".join(w.text for w in line.words if w.letter != "N")
        if (
            first
            and code == "G0"
            and not self.incremental
            and all(letter in given for letter in "XYZ")
        ):
            self.pos = end
            self.start = end.copy()
            self.notes.append(
                f"line {line.number}{self._n(line)}: {words_text}: initial positioning, "
                "not simulated"
            )
            return
        self.pos = base
        named = code_word.text if code_word is not None else code
        if code != "G0" and self.feed_tip is None:
            raise line.error(
                named, "feed move before any F word; expected an F word on or before this line"
            )
        block: Block | None
        if code in ("G2", "G3"):
            block = self.arc(line, code, named, given, base, end)
        else:
            block = self.straight(line, code, given, base, end)
        self.pos = end
        if block is None:
            self.notes.append(
                f"line {line.number}{self._n(line)}: {words_text}: moves nothing, dropped"
            )
        else:
            self.blocks.append(block)

    @staticmethod
    def _n(line: _Line) -> str:
        return f" (N{line.n})" if line.n is not None else ""

    def _feed(self, code: str, kind: str) -> float:
        if code == "G0":
            return math.inf
        assert self.feed_tip is not None and self.feed_raw is not None
        return self.feed_tip if kind == "tip" else math.radians(self.feed_raw) / 60.0

    def _block(
        self,
        line: _Line,
        code: str,
        given: dict[str, Word],
        start: np.ndarray,
        end: np.ndarray,
        kind: str,
        length: float,
        *,
        center: np.ndarray | None = None,
        normal: np.ndarray | None = None,
        radius: float = 0.0,
        sweep: float = 0.0,
        rise: float = 0.0,
    ) -> Block:
        return Block(
            line=line.number,
            n=line.n,
            text=line.text,
            code=code,
            words=MappingProxyType({k: w.number for k, w in given.items()}),
            start=_frozen(start),
            end=_frozen(end),
            plane=self.plane,
            kind=kind,
            length=float(length),
            feed=self._feed(code, kind),
            center=center,
            normal=normal,
            radius=float(radius),
            sweep=float(sweep),
            rise=float(rise),
        )

    def straight(
        self, line: _Line, code: str, given: dict[str, Word], start: np.ndarray, end: np.ndarray
    ) -> Block | None:
        tip = float(np.linalg.norm(end[:3] - start[:3]))
        if tip > MIN_MOVE:
            return self._block(line, code, given, start, end, "tip", tip)
        turn = float(np.hypot(*(end[3:] - start[3:])))
        if turn > MIN_MOVE:
            return self._block(line, code, given, start, end, "rotary", turn)
        return None

    def arc(
        self,
        line: _Line,
        code: str,
        named: str,
        given: dict[str, Word],
        start: np.ndarray,
        end: np.ndarray,
    ) -> Block:
        i1, i2, i3 = _AXES[self.plane]
        plane_letters = (_AXIS_LETTERS[i1], _AXIS_LETTERS[i2])
        allowed = {"IJK"[i1], "IJK"[i2]}
        offsets = [w for w in given.values() if w.letter in "IJK"]
        for w in offsets:
            if w.letter not in allowed:
                raise line.error(
                    w,
                    f"not an arc offset in {self.plane} ({_PLANE_NAME[self.plane]} plane); "
                    f"expected {' and '.join(sorted(allowed))}",
                )
        r_word = given.get("R")
        offset_names = " and ".join(sorted(allowed))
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
        if not any(letter in given for letter in plane_letters):
            raise line.error(
                named,
                f"arc without an end point in the {_PLANE_NAME[self.plane]} plane; expected "
                f"{' or '.join(plane_letters)} (write the start's coordinates for a full circle)",
            )
        s = np.array([start[i1], start[i2]])
        e = np.array([end[i1], end[i2]])
        chord_v = e - s
        chord = float(np.hypot(*chord_v))
        if r_word is None:
            ofs = np.zeros(3)
            for w in offsets:
                ofs[_OFFSET_AXIS[w.letter]] = self.to_m(w.value)
            c = s + np.array([ofs[i1], ofs[i2]])
            r1 = float(np.hypot(*(s - c)))
            r2 = float(np.hypot(*(e - c)))
            first = offsets[0]
            if abs(r1 - r2) > RADIUS_TOL:
                raise line.error(
                    first,
                    f"radius to end {self.length_text(r2)} differs from radius to start "
                    f"{self.length_text(r1)} by {self.length_text(abs(r1 - r2))} (> 0.05 mm)",
                )
            if chord >= FULL_CIRCLE_TOL:
                mid = 0.5 * (s + e)
                b = np.array([-chord_v[1], chord_v[0]]) / chord
                c = mid + float((c - mid) @ b) * b
            radius = float(np.hypot(*(s - c)))
            if not radius >= MIN_RADIUS:
                raise line.error(first, f"arc radius {self.length_text(radius)} is too small")
        else:
            if r_word.value == 0.0:
                raise line.error(r_word, "arc radius must not be 0")
            if chord < FULL_CIRCLE_TOL:
                raise line.error(
                    r_word,
                    f"an R-format arc cannot be a full circle; expected {offset_names}",
                )
            r = self.to_m(r_word.value)
            radius = abs(r)
            if radius < chord / 2.0 - RADIUS_TOL:
                raise line.error(
                    r_word,
                    f"radius too small to reach the end point {self.length_text(chord)} away "
                    f"(> 0.05 mm short)",
                )
            radius = max(radius, chord / 2.0)
            if not radius >= MIN_RADIUS:
                raise line.error(r_word, f"arc radius {self.length_text(radius)} is too small")
            h = math.sqrt(max(radius * radius - chord * chord / 4.0, 0.0))
            b = np.array([-chord_v[1], chord_v[0]]) / chord
            side = (1.0 if code == "G3" else -1.0) * math.copysign(1.0, r)
            c = 0.5 * (s + e) + side * h * b
        a0 = math.atan2(s[1] - c[1], s[0] - c[0])
        a1 = math.atan2(e[1] - c[1], e[0] - c[0])
        if chord < FULL_CIRCLE_TOL:
            sweep = 2.0 * math.pi
        else:
            sweep = (a1 - a0) % (2.0 * math.pi) if code == "G3" else (a0 - a1) % (2.0 * math.pi)
            if sweep == 0.0:
                sweep = 2.0 * math.pi
        if code == "G2":
            sweep = -sweep
        rise = float(end[i3] - start[i3])
        length = math.hypot(radius * sweep, rise)
        center = np.zeros(3)
        center[i1], center[i2], center[i3] = c[0], c[1], start[i3]
        normal = np.zeros(3)
        normal[i3] = 1.0
        return self._block(
            line,
            code,
            given,
            start,
            end,
            "tip",
            length,
            center=_frozen(center),
            normal=_frozen(normal),
            radius=radius,
            sweep=sweep,
            rise=rise,
        )


def parse_program(text: str, source: str = "<program>") -> Program:
    """The program in ``text``: its motion blocks, events and start pose (work frame, SI).

    Args:
        text: the program's text.
        source: the file name, for messages.

    Raises:
        InputError: a lexical error (with its column), an unsupported word or code, a broken
            block (two codes of a modal group, a letter twice, an arc that does not close, a
            feed move before any F, ...), a word after M30, or a program with no motion block;
            the message names the file, the line, the N number and the word as written.
    """
    state = _Interpreter(source)
    for number, raw in enumerate(text.split("\n"), start=1):
        line = _Line(source, number, raw)
        if _lex(line):
            continue
        state.line(line)
    if not state.blocks:
        raise InputError(
            f"{source}: no motion block to run; expected a G0, G1, G2 or G3 move"
            + (" after the initial positioning" if state.notes else "")
        )
    return Program(
        source=source,
        blocks=tuple(state.blocks),
        events=tuple(state.events),
        start=_frozen(state.start),
        notes=tuple(state.notes),
    )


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
