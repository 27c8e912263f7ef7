"""What a study's points run besides the plant, checked beyond the schema: the user laws, the
seeds, the drives and each law's gain overrides."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from trimule_mj.errors import InputError
from trimule_mj.experiments.study.schema import MAX_POINTS, SEEDS_TABLE
from trimule_mj.names import LAWS
from trimule_mj.tomlfile import INT64_MAX, TomlReader, is_number


def parse_laws(r: TomlReader, value: Any, source: str) -> dict[str, str]:
    """``law = "FILE.py:NAME"`` (or a list of them), FILE relative to the spec's folder: the
    form and the file are checked here; the file runs only when the study starts."""
    if value is None:
        return {}
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(x, str) for x in items):
        raise r.fail("law", value, 'expected "FILE.py:NAME" or a list of them')
    base = Path(source).parent if source and not source.startswith("<") else Path.cwd()
    laws: dict[str, str] = {}
    for item in items:
        file, sep, name = item.rpartition(":")
        if not sep or not file or not name.isidentifier():
            raise r.fail("law", item, 'expected "FILE.py:NAME", NAME a Python name')
        path = (base / file).resolve()
        if not path.is_file():
            raise r.fail("law", item, f"cannot be loaded: law file not found: {path}")
        if item in laws or item in LAWS:
            raise r.fail("law", item, "expected a name not already in the study")
        laws[item] = f"{path}:{name}"
    return laws


def parse_seeds(r: TomlReader, value: Any) -> tuple[int, ...]:
    """``seeds``: a list of distinct integers, or ``{ count, start }`` (:data:`SEEDS_TABLE`)."""
    if isinstance(value, dict):
        table = r.fields(value, "seeds", SEEDS_TABLE)
        count, start = table["count"], table["start"]
        if start + count - 1 > INT64_MAX:
            raise r.fail(
                "seeds",
                value,
                f"the last seed, start + count - 1 = {start + count - 1}, exceeds {INT64_MAX}",
            )
        if count > MAX_POINTS:
            raise r.fail("seeds.count", count, f"expected at most {MAX_POINTS} seeds")
        return tuple(range(start, start + count))
    if not isinstance(value, list) or not value:
        raise r.fail("seeds", value, "expected a non-empty list of integers or {count, start}")
    for s in value:
        r.integer(s, "seeds")
    if len(set(value)) != len(value):
        raise r.fail("seeds", value, "names a seed twice")
    return tuple(int(s) for s in value)


def parse_drives(r: TomlReader, value: Any, source: str) -> tuple[str, ...]:
    """``drive``: one drive or a list of distinct ones, each "ideal", "servo" or a drive file."""
    given = value if isinstance(value, list) else [value]
    if not given or not all(isinstance(x, str) for x in given) or len(set(given)) < len(given):
        raise r.fail("drive", value, "expected a drive name or file, or a list of them")
    return tuple(_parse_drive(r, x, source) for x in given)


def _parse_drive(r: TomlReader, value: str, source: str) -> str:
    """One drive: "ideal", "servo", or a drive file (relative to the spec) checked now and kept
    as its absolute path."""
    from trimule_mj.plant.drive import DRIVES, load_drive

    if value in DRIVES:
        return value
    if not value.endswith(".toml"):
        raise r.fail("drive", value, f"expected one of {list(DRIVES)} or a drive file FILE.toml")
    path = Path(value) if Path(value).is_absolute() else Path(source).parent / value
    try:
        load_drive(path)
    except InputError as exc:
        raise r.fail("drive", value, f"the drive file is refused: {exc}") from None
    return str(path.resolve())


def parse_gains(
    r: TomlReader, table: Mapping[str, Any], controllers: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """The checked ``[gains]`` table: each law's overrides, validated as its gain file's."""
    from trimule_mj.control import bundled_gains_path, load_gains

    out: dict[str, dict[str, Any]] = {}
    for c, overrides in table.items():
        if c not in controllers:
            raise r.fail(
                f"gains.{c}", overrides, f"{c!r} is not in controllers = {list(controllers)}"
            )
        if not overrides:
            raise r.fail(f"gains.{c}", overrides, "expected a non-empty table of active gains")
        plain: dict[str, Any] = {}
        for key, value in overrides.items():
            if isinstance(value, list) and all(is_number(x) for x in value):
                plain[key] = [float(x) for x in value]
            elif is_number(value):
                plain[key] = float(value)
            else:
                raise r.fail(f"gains.{c}.{key}", value, "expected a number or a list of numbers")
        try:
            load_gains(bundled_gains_path(c), c).with_active(**plain)
        except InputError as exc:
            raise r.fail(f"gains.{c}", overrides, f"rejected: {exc}") from None
        out[c] = plain
    return out
