"""The docs cannot rot: the equation table resolves, and nothing points outside the repository."""

from __future__ import annotations

import importlib
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ARCHITECTURE = ROOT / "docs" / "architecture.md"

PAPER_LAST_EQUATION = 58
"""The paper's last numbered equation: (58), the path-frame transform of its Section 5."""

_ROW = re.compile(r"^\|\s*(\d+)(?:\s*-\s*(\d+))?\s*\|(.*)\|\s*$")
_REFERENCE = re.compile(r"`(trimule_mj[\w.]*):([A-Za-z_][\w.]*)`")

# Built from pieces so that this file does not itself match what it looks for.
FORBIDDEN = ("DESIGN" + ".md", ".." + "/shared", "/" + "work/")


def equation_rows() -> list[tuple[int, int, list[tuple[str, str]], str]]:
    """(first, last, [(module, qualname), ...], row text) of every row of the equation table."""
    rows = []
    for line in ARCHITECTURE.read_text(encoding="utf-8").splitlines():
        match = _ROW.match(line)
        if match:
            first = int(match.group(1))
            last = int(match.group(2) or first)
            rows.append((first, last, _REFERENCE.findall(match.group(3)), line))
    return rows


def resolve(module: str, qualname: str) -> object:
    """The object ``module:qualname`` names: import the module, then follow the attributes."""
    obj: object = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def test_equation_table_lists_every_equation_once_in_order() -> None:
    rows = equation_rows()
    assert rows, f"no equation rows found in {ARCHITECTURE}"
    numbers: list[int] = []
    for first, last, _, line in rows:
        assert first <= last, f"range runs backwards: {line}"
        numbers.extend(range(first, last + 1))
    expected = list(range(1, PAPER_LAST_EQUATION + 1))
    missing = sorted(set(expected) - set(numbers))
    repeated = sorted({n for n in numbers if numbers.count(n) > 1})
    beyond = sorted(set(numbers) - set(expected))
    assert not (missing or repeated or beyond), (
        f"missing {missing}, repeated {repeated}, beyond (1)-({PAPER_LAST_EQUATION}) {beyond}"
    )
    assert numbers == expected, f"rows out of order: {numbers}"


def test_rows_without_code_say_why() -> None:
    for _, _, refs, line in equation_rows():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert len(cells) == 3, f"expected | eq. | implemented by | covers |: {line}"
        if not refs:
            assert cells[1] == "no code" and len(cells[2]) > 20, (
                f"a row without a reference must say 'no code' and why: {line}"
            )


def test_every_reference_in_the_table_resolves() -> None:
    refs = sorted({ref for _, _, row_refs, _ in equation_rows() for ref in row_refs})
    assert len(refs) > 20, refs
    broken = []
    for module, qualname in refs:
        try:
            resolve(module, qualname)
        except (ImportError, AttributeError) as exc:
            broken.append(f"{module}:{qualname} ({type(exc).__name__}: {exc})")
    assert not broken, "docs/architecture.md names code that does not exist:\n" + "\n".join(broken)


def test_resolve_rejects_a_name_that_does_not_exist() -> None:
    found = resolve("trimule_mj.model.kinematics", "module_kinematics")
    assert getattr(found, "__name__", None) == "module_kinematics"
    with pytest.raises(AttributeError):
        resolve("trimule_mj.model.kinematics", "ModuleKinematics.no_such_attribute")


def tracked_files() -> list[Path]:
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    listing = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=False)
    if listing.returncode != 0:
        pytest.skip(f"{ROOT} is not a git work tree: {listing.stderr.decode(errors='replace')}")
    return [ROOT / name for name in listing.stdout.decode().split("\0") if name]


def test_no_tracked_file_refers_outside_the_repository() -> None:
    files = tracked_files()
    assert ROOT / "pyproject.toml" in files
    offenders = []
    for path in files:
        if not path.is_file():  # deleted in the work tree but not yet in the index
            continue
        for number, line in enumerate(path.read_bytes().splitlines(), start=1):
            for needle in FORBIDDEN:
                if needle.encode() in line:
                    offenders.append(f"{path.relative_to(ROOT)}:{number}: {needle}")
    assert not offenders, "references to files outside the repository:\n" + "\n".join(offenders)


def test_the_module_map_names_files_that_exist() -> None:
    """docs/architecture.md's "What each part owns": every file or folder a row's first cell
    names exists under src/trimule_mj (a bare name lives in the folder of the cell's previous
    path), so the map cannot keep a module that moved."""
    import re

    text = (ROOT / "docs" / "architecture.md").read_text()
    table = text.split("## What each part owns", 1)[1].split("\n## ", 1)[0]
    package = ROOT / "src" / "trimule_mj"
    missing, named = [], 0
    for row in table.splitlines():
        if not row.startswith("| `"):
            continue
        folder = package
        for item in re.findall(r"`([^`]+)`", row.split("|")[1]):
            path = package / item if "/" in item else folder / item
            if "/" in item:
                folder = path if item.endswith("/") else path.parent
            named += 1
            if not path.exists():
                missing.append(item)
    assert named > 40 and not missing, missing
