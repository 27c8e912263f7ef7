"""The canned drilling cycles G81, G82, G83 and G73 (RS274/NGC, G17, G90): one cycle line into
its rapids, feeds and dwell, as blocks of the :class:`~trimule_mj.path.gcode.interpreter.
Interpreter` (docs/specification.md 7.4). Units: m, s."""

from __future__ import annotations

from typing import Any

import numpy as np

from trimule_mj.path.gcode.lexer import Line, Word

CYCLES = ("G73", "G81", "G82", "G83")
"""The canned drilling cycles (motion codes)."""

PECK_CLEARANCE = 2.54e-4
"""How far above the last peck's depth G83 comes back down to and G73 retracts to (m):
0.254 mm (0.010 in), as RS274/NGC interpreters do."""


def drill(
    state: Any, line: Line, code: str, code_word: Word | None, given: dict[str, Word]
) -> None:
    """A canned drilling cycle at the line's X Y (RS274/NGC, XY plane, G90), its blocks
    appended to ``state``, the :class:`~trimule_mj.path.gcode.interpreter.Interpreter`
    reading the line. Z is the hole's bottom, R the retract level, Q the peck (G83, G73) and
    P the dwell (G82), each kept for the cycle's next holes. From the clear level (the higher
    of the current Z and R): a rapid to the hole, a rapid down to R, the feed to Z (in pecks
    of Q: G83 back out to R between pecks and a rapid down to :data:`PECK_CLEARANCE` above
    the last depth, G73 a :data:`PECK_CLEARANCE` retract), the dwell, then a rapid out to R
    (G99) or to the level the cycle started at (G98)."""
    named = code_word if code_word is not None else code
    if state.pos is None:
        raise line.error(named, "canned cycle before any position is known")
    if state.incremental:
        raise line.error(named, "canned cycles are read in G90 only; expected G90")
    if state.plane != "G17":
        raise line.error(named, f"canned cycles drill along Z in G17; {state.plane} is in effect")
    if state.feed_tip is None:
        raise line.error(named, "canned cycle before any F word; expected an F word")
    if code_word is not None:  # a new cycle line: its words start over
        state.cycle = {}
    for letter in "ZRQP":
        if letter in given:
            w = given[letter]
            state.cycle[letter] = state.units.to_m(w.value) if letter in "ZRQ" else w.value
            if letter in "ZR":
                state.cycle[letter] += float(state.offset[2])
    for letter, needed in (("Z", True), ("R", True), ("Q", code in ("G83", "G73"))):
        if needed and letter not in state.cycle:
            raise line.error(named, f"{code} without {letter}; expected an {letter} word")
    bottom, level = state.cycle["Z"], state.cycle["R"]
    if not bottom < level:
        raise line.error(named, f"{code}: Z below R expected (Z is the hole's bottom)")
    q = state.cycle.get("Q", 0.0)
    if code in ("G83", "G73") and not q > 0.0:
        raise line.error(given.get("Q", named), "peck depth Q must be > 0")
    dwell = state.cycle.get("P", 0.0) if code == "G82" else 0.0
    if dwell < 0.0:
        raise line.error(given["P"], "dwell time must be >= 0 s")
    start_z = float(state.pos[2])
    clear = max(start_z, level)
    hole = state.pos.copy()
    for k, letter in enumerate("XY"):
        if letter in given:
            hole[k] = state.units.to_m(given[letter].value) + float(state.offset[k])

    def to(z: float, xy: np.ndarray | None = None, feed: bool = False) -> None:
        assert state.pos is not None
        end = state.pos.copy()
        if xy is not None:
            end[:2] = xy[:2]
        end[2] = z
        state._move_to(line, "G1" if feed else "G0", code_word, given, state.pos, end)

    to(clear)
    to(clear, hole)
    to(level)
    depth = level
    while depth > bottom:
        depth = max(bottom, depth - q) if q > 0.0 else bottom
        to(depth, feed=True)
        if depth > bottom and code == "G83":
            to(level)
            to(depth + PECK_CLEARANCE)
        elif depth > bottom and code == "G73":
            to(depth + PECK_CLEARANCE)
    if dwell > 0.0:
        assert state.pos is not None
        state.blocks.append(state._block(line, "G4", given, state.pos, state.pos, "dwell", dwell))
    to(level if state.modal.get("return mode") == "G99" else clear)
