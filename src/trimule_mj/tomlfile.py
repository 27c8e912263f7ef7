"""Reading the package's TOML inputs (gains, paths, studies): one reader, one message style.

Every message starts with the file (or the document's name), then names the key and its value,
then says what was expected::

    studies/x.toml: seeds.count = -3: expected a positive integer
    studies/x.toml: unknown key colour (= 'red'); expected one of ['name', 'seeds', ...]
    studies/x.toml: missing key seeds
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trimule_mj.errors import InputError

INT64_MAX = 2**63 - 1
"""Largest integer a seed or count may take: what numpy, Parquet and JSON readers all hold."""


def read_toml(path: str | os.PathLike[str], what: str) -> dict[str, Any]:
    """The parsed TOML document at ``path``, read as bytes and decoded as UTF-8.

    Args:
        path: the file.
        what: what the file is, for messages ("gain file", "path file", "study spec").

    Raises:
        InputError: the file is missing or unreadable, not UTF-8 text, or not TOML; the
            message names the file and, for bad bytes, the byte offset.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{what} not found: {p}") from None
    except IsADirectoryError:
        raise InputError(f"{p}: is a directory, expected a {what} (TOML)") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{p}: not valid UTF-8 text at byte {exc.start} (a {what} is a TOML text file)"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: not valid TOML: {exc}") from None


def is_int(x: object) -> bool:
    """True for an int that is not a bool."""
    return isinstance(x, int) and not isinstance(x, bool)


def is_number(x: object) -> bool:
    """True for a finite int or float that is not a bool."""
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class Key:
    """One key of a TOML table: what it holds, its bounds and what it means. A table's keys
    (a mapping of name to Key) are its schema; :meth:`TomlReader.fields` derives every check
    from it, and the docs describe the same keys.

    Kinds and their checks (the message's "expected ..." in parentheses, or ``expected``):

    - ``"string"``: a string, a full match of ``pattern`` if given ("a string");
    - ``"integer"``: an int, not a bool, at least ``minimum`` (default 0);
    - ``"number"``: a finite int or float, not a bool, > 0 with ``positive``;
    - ``"bool"``: true or false;
    - ``"choice"``: one of ``choices``;
    - ``"names"``: a non-empty list of distinct names, each one of ``choices``;
    - ``"range"``: ``[low, high]``, two finite numbers, low <= high; with ``positive`` low > 0,
      with ``minimum`` low >= minimum, with ``maximum`` high <= maximum (``expected`` then
      says why);
    - ``"table"``: a table, checked against ``fields`` if given;
    - ``"any"``: no check here: the reader's own code checks it.
    """

    kind: str
    doc: str
    required: bool = False
    default: Any = None
    """Filled in by :meth:`TomlReader.fields` when the key is absent (None: left absent)."""
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    choices: Sequence[str] = ()
    pattern: str = ""
    expected: str = ""
    fields: Mapping[str, Key] | None = None


def _join(key: str, sub: str) -> str:
    return f"{key}.{sub}" if key else sub


class TomlReader:
    """Checks on a parsed document; every message names the source, the key and the value.

    Args:
        source: the file (or a name for an in-memory document) that messages start with.
    """

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, value: Any, expected: str) -> InputError:
        """The error for ``key = value``, saying what was expected instead."""
        return InputError(f"{self.source}: {key} = {value!r}: {expected}")

    def missing(self, key: str, hint: str = "") -> InputError:
        """The error for a required key that is absent."""
        return InputError(f"{self.source}: missing key {key}" + (f" ({hint})" if hint else ""))

    def table(
        self, value: Any, key: str, allowed: Iterable[str], required: Sequence[str] = ()
    ) -> dict[str, Any]:
        """``value`` as a table whose keys are all in ``allowed`` and include ``required``."""
        allowed = tuple(allowed)
        if not isinstance(value, dict):
            raise self.fail(key or "(top level)", value, "expected a table")
        for k in value:
            if k not in allowed:
                raise InputError(
                    f"{self.source}: unknown key {_join(key, k)} (= {value[k]!r}); expected one "
                    f"of {list(allowed)}"
                )
        for k in required:
            if k not in value:
                raise self.missing(_join(key, k))
        return value

    def fields(self, value: Any, key: str, schema: Mapping[str, Key]) -> dict[str, Any]:
        """``value`` as a table of ``schema``'s keys, each checked as its :class:`Key` says.

        Returns:
            The checked values (ranges as (low, high) floats, numbers as floats), absent keys
            with a default filled in.
        """
        table = self.table(value, key, schema, [k for k, f in schema.items() if f.required])
        out: dict[str, Any] = {}
        for name, spec in schema.items():
            if name in table:
                out[name] = self.check(table[name], _join(key, name), spec)
            elif spec.default is not None:
                out[name] = spec.default
        return out

    def check(self, value: Any, key: str, spec: Key) -> Any:
        """``value`` of ``key`` checked against ``spec`` (:class:`Key`); returns it checked."""
        kind = spec.kind
        if kind == "any":
            return value
        if kind == "table":
            if spec.fields is not None:
                return self.fields(value, key, spec.fields)
            return self.table(value, key, value if isinstance(value, dict) else ())
        if kind == "string":
            if not isinstance(value, str) or (
                spec.pattern and not re.fullmatch(spec.pattern, value)
            ):
                raise self.fail(key, value, spec.expected or "expected a string")
            return value
        if kind == "integer":
            return self.integer(value, key, minimum=int(spec.minimum or 0))
        if kind == "number":
            if spec.expected and not (is_number(value) and (value > 0 or not spec.positive)):
                raise self.fail(key, value, spec.expected)
            return self.number(value, key, positive=spec.positive)
        if kind == "bool":
            if not isinstance(value, bool):
                raise self.fail(key, value, "expected true or false")
            return value
        if kind == "choice":
            if not isinstance(value, str) or value not in spec.choices:
                raise self.fail(key, value, f"expected one of {list(spec.choices)}")
            return value
        if kind == "names":
            return self.names(value, key, spec.choices)
        if kind == "range":
            return self.range(value, key, spec)
        raise ValueError(f"unknown kind {kind!r} of key {key}")  # a schema's own error

    def range(self, value: Any, key: str, spec: Key) -> tuple[float, float]:
        """``[low, high]``: two finite numbers, low <= high, low within ``spec``'s bound."""
        if not isinstance(value, list) or len(value) != 2 or not all(is_number(x) for x in value):
            raise self.fail(key, value, "expected a list of two finite numbers [low, high]")
        low, high = float(value[0]), float(value[1])
        if low > high:
            raise self.fail(key, value, "low end above high end")
        if (spec.positive and low <= 0) or (spec.minimum is not None and low < spec.minimum):
            bound = "> 0" if spec.positive else f">= {spec.minimum}"
            raise self.fail(key, value, spec.expected or f"expected low {bound}")
        if spec.maximum is not None and high > spec.maximum:
            raise self.fail(key, value, spec.expected or f"expected high <= {spec.maximum}")
        return low, high

    def number(
        self,
        value: Any,
        key: str,
        *,
        positive: bool = False,
        non_negative: bool = False,
        nonzero: bool = False,
    ) -> float:
        """A finite number (int or float, not bool), optionally > 0, >= 0 or != 0."""
        if not is_number(value):
            raise self.fail(key, value, "expected a finite number")
        if positive and value <= 0:
            raise self.fail(key, value, "expected a positive number")
        if non_negative and value < 0:
            raise self.fail(key, value, "expected a non-negative number")
        if nonzero and value == 0:
            raise self.fail(key, value, "expected a non-zero number")
        return float(value)

    def numbers(self, value: Any, key: str, length: int, what: str = "numbers") -> list[float]:
        """A list of ``length`` finite numbers."""
        if (
            not isinstance(value, list)
            or len(value) != length
            or not all(is_number(x) for x in value)
        ):
            raise self.fail(key, value, f"expected a list of {length} finite {what}")
        return [float(x) for x in value]

    def integer(self, value: Any, key: str, minimum: int = 0, maximum: int = INT64_MAX) -> int:
        """An integer (not bool) in ``[minimum, maximum]``."""
        if not is_int(value) or not (minimum <= value <= maximum):
            if minimum == 1 and maximum == INT64_MAX:
                expected = "expected a positive integer"
            elif minimum == 0 and maximum == INT64_MAX:
                expected = "expected a non-negative integer"
            else:
                expected = f"expected an integer in [{minimum}, {maximum}]"
            raise self.fail(key, value, expected)
        return int(value)

    def string(self, value: Any, key: str) -> str:
        """A string."""
        if not isinstance(value, str):
            raise self.fail(key, value, "expected a string")
        return value

    def names(self, value: Any, key: str, allowed: Sequence[str]) -> tuple[str, ...]:
        """A non-empty list of distinct names, each one of ``allowed``."""
        if not isinstance(value, list) or not value:
            raise self.fail(key, value, "expected a non-empty list of names")
        for x in value:
            if not isinstance(x, str):
                raise self.fail(key, value, f"expected names (strings), got {x!r}")
            if x not in allowed:
                raise self.fail(key, value, f"unknown name {x!r}; expected one of {list(allowed)}")
        if len(set(value)) != len(value):
            raise self.fail(key, value, "expected distinct names (one is given twice)")
        return tuple(value)
