"""Output directories that appear complete or not at all."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


@contextmanager
def staged_output(out_dir: str | os.PathLike[str], last: Sequence[str] = ()) -> Iterator[Path]:
    """Yield a temporary directory beside ``out_dir`` to write everything into.

    On success: if ``out_dir`` did not exist, the temporary directory is renamed to it in one
    atomic step; otherwise its entries replace those of the same names in ``out_dir``, the
    names in ``last`` (e.g. the report) moved after everything else. On any failure the
    temporary directory is removed and ``out_dir`` is left as it was.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-partial-", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if not out.exists():
        os.replace(tmp, out)
        return
    items = sorted(tmp.iterdir(), key=lambda p: (p.name in last, p.name))
    for item in items:
        target = out / item.name
        if target.is_dir():
            shutil.rmtree(target)
        os.replace(item, target)
    tmp.rmdir()


def json_text(obj: Any) -> str:
    """``obj`` as indented JSON with NaN written as null (strict JSON, no NaN literals)."""
    return json.dumps(nan_to_none(obj), indent=2, allow_nan=False) + "\n"


def write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON (NaN written as null)."""
    path.write_text(json.dumps(nan_to_none(obj), indent=2) + "\n")


def nan_to_none(obj: Any) -> Any:
    """A copy of nested dicts/lists/tuples with every float NaN replaced by None."""
    if isinstance(obj, float) and obj != obj:
        return None
    if isinstance(obj, dict):
        return {k: nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [nan_to_none(v) for v in obj]
    return obj


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and one rename: all or nothing."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``arrays`` uncompressed to the ``.npz`` file ``path``, one entry per key."""
    # numpy's stubs type **kwds as if a key could be allow_pickle: pass them as one mapping.
    np.savez(path, **dict(arrays))  # type: ignore[arg-type]
