"""A line's words against the declared subset: each code known and one per modal group, each
letter known and given once, and each letter taken by a code active on the line.

The last check is per code, not per line: a letter that some code takes (:attr:`Code.takes
<trimule_mj.path.gcode.codes.Code.takes>`) stands only where a code that takes it is written
on the line or, for a motion code, in effect; N, F and S, which no code takes, stand anywhere.
"""

from __future__ import annotations

from trimule_mj.path.gcode.codes import Subset, either
from trimule_mj.path.gcode.lexer import Line, Word

Codes = dict[str, tuple[str, Word]]
"""The codes written on a line: modal group -> (code, its word)."""


def read_words(line: Line, subset: Subset) -> tuple[Codes, dict[str, Word]]:
    """The line's codes by group and its other words by letter, in line order.

    Raises:
        InputError: a code or letter outside ``subset`` (with the reason it is refused, if it
            is a known one), a second code of a modal group, a letter twice.
    """
    codes: Codes = {}
    given: dict[str, Word] = {}
    for w in line.words:
        if w.letter in ("G", "M"):
            name = w.code()
            if name not in subset.by_name:
                reason = subset.refused_codes.get(name)
                what = f"unsupported code ({reason})" if reason else "unsupported code"
                raise line.error(w, f"{what}; {subset.expected}")
            group = subset.by_name[name].group
            if group in codes:
                raise line.error(
                    w,
                    f"a second {group} code on this line (after {codes[group][1].text}); "
                    "expected one code per modal group",
                )
            codes[group] = (name, w)
        elif w.letter in subset.words:
            if w.letter in given:
                raise line.error(w, f"{w.letter} twice on this line (first {given[w.letter].text})")
            given[w.letter] = w
        else:
            reason = subset.refused_letters.get(w.letter)
            what = f"unsupported word ({reason})" if reason else "unsupported word"
            raise line.error(w, f"{what}; {subset.expected}")
    return codes, given


def check_letters(
    line: Line, subset: Subset, codes: Codes, given: dict[str, Word], motion: str | None
) -> bool:
    """Check each word of ``given`` against the codes that take its letter: one of them must
    be written on the line (``codes``) or be the motion code in effect (``motion``, the line's
    own if it gives one). True when the motion code takes a word: the line moves.

    Raises:
        InputError: the first word, in line order, that no active code takes, named with what
            it is, the motion code in effect and the codes that would take it.
    """
    active = {name for name, _ in codes.values()}
    if motion is not None:
        active.add(motion)
    moves = False
    for w in given.values():
        takers = subset.letter_codes(w.letter)
        if not takers:
            continue  # N, F, S: any line
        if active.isdisjoint(takers):
            raise line.error(w, _misplaced(subset, w.letter, takers, motion))
        moves = moves or motion in takers
    return moves


def _misplaced(subset: Subset, letter: str, takers: tuple[str, ...], motion: str | None) -> str:
    """Why ``letter`` is refused where none of ``takers`` is active."""
    noun = subset.words[letter]
    expected = either(takers)
    moving = tuple(t for t in takers if subset.by_name[t].group == "motion")
    modal = len(moving) == len(takers)
    if motion is None and moving:
        return (
            f"{noun} with no motion code active; expected {either(moving)} on or before this line"
        )
    if motion is None:
        return f"{noun} with no code that takes it; expected {expected} on this line"
    return f"{noun} in a {motion} block; expected {expected}" + ("" if modal else " on this line")
