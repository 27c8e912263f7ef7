"""The G-code lexer: a program's lines into words (letter and number), comments dropped.

It knows no codes: which letters and codes a line may hold is the interpreter's question
(:mod:`~trimule_mj.path.gcode.codes`). A lexical error names the column and the text as written.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

from trimule_mj.errors import InputError

MAX_VALUE = 1e9
"""Largest magnitude of a word's value, in the program's units."""

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)")
_RUN = re.compile(r"[+\-0-9.]*")
_BLANK = " \t\r"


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

    def code(self) -> str:
        """The code a G or M word names, without leading zeros: "G1" for G01, "G38.2"."""
        v = self.value
        return f"{self.letter}{int(v)}" if v.is_integer() else f"{self.letter}{v:g}"


class Line:
    """The words of one line and how messages name it."""

    def __init__(self, source: str, number: int, raw: str) -> None:
        self.source = source
        self.number = number
        self.raw = raw
        self.text = raw.strip()
        self.n: int | None = None
        self.words: list[Word] = []

    def where(self) -> str:
        """ "part.nc:12 (N120)", or "part.nc:12" without an N word."""
        n = f" (N{self.n})" if self.n is not None else ""
        return f"{self.source}:{self.number}{n}"

    def error(self, word: Word | str, what: str) -> InputError:
        """The refusal of ``word`` (a word, or a code's name): "part.nc:12 (N120): Q3: ..."."""
        text = word.text if isinstance(word, Word) else word
        return InputError(f"{self.where()}: {text}: {what}")

    def lex_error(self, column: int, snippet: str, what: str) -> InputError:
        return InputError(f'{self.where()}: column {column}: "{snippet}": {what}')


def lines(text: str, source: str) -> Iterator[Line]:
    """Each line of ``text`` with its words, as the interpreter reaches it (a lexical error on a
    line is raised after the lines before it are interpreted); ``%`` delimiters are skipped."""
    for number, raw in enumerate(text.split("\n"), start=1):
        line = Line(source, number, raw)
        if not _lex(line):
            yield line


def _lex(line: Line) -> bool:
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
            i = _comment_end(line, i)
        elif ch.isascii() and ch.isalpha():
            i = _word(line, i)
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


def _comment_end(line: Line, i: int) -> int:
    """The index after the parenthesised comment that opens at ``i``."""
    raw = line.raw
    close = raw.find(")", i + 1)
    inner = raw.find("(", i + 1)
    if close < 0:
        raise line.lex_error(i + 1, raw[i:].rstrip(), 'unclosed comment; expected ")"')
    if 0 <= inner < close:
        raise line.lex_error(inner + 1, raw[i : close + 1], "nested comment")
    return close + 1


def _word(line: Line, i: int) -> int:
    """Append the word whose letter is at ``i`` to ``line.words``; the index after it."""
    raw, ch = line.raw, line.raw[i]
    j = i + 1
    while j < len(raw) and raw[j] in " \t":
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
    return end
