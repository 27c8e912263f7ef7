"""The options of every compiled kernel, and a disk cache that notices edits to what it inlines.

numba caches a kernel's machine code keyed on its own source file only. A kernel that calls
kernels of other files (a tick calls the plant kernels, which call the model) keeps its cached
code after those files change, and would run stale machine code. Every kernel of this package
is therefore cached with a stamp that covers the package's whole source: the stamp numba
would use, and a hash of every ``.py`` file of ``trimule_mj``. An installed package never
changes, so this costs a user nothing; a developer's edit anywhere recompiles every kernel on
the next run (about 20 s), which is the price of never running stale code.

Import this module (directly or through :data:`JIT`) before decorating a cached kernel: the
stamp is chosen when the decorator runs.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from numba.core import caching

JIT: dict[str, Any] = {"cache": True, "error_model": "numpy", "nogil": True}
"""Options of every compiled kernel: cached on disk, numpy's float semantics (a division by
zero gives inf or nan, not an exception), no GIL."""

PACKAGE = Path(__file__).resolve().parent
"""The directory of the trimule_mj sources (whose kernels the stamp covers)."""

_DIGEST: list[str] = []


def sources_digest() -> str:
    """sha256 over the names and bytes of every ``.py`` file of the package, computed once."""
    if not _DIGEST:
        h = hashlib.sha256()
        for source in sorted(PACKAGE.rglob("*.py")):
            h.update(str(source.relative_to(PACKAGE)).encode())
            h.update(source.read_bytes())
        _DIGEST.append(h.hexdigest())
    return _DIGEST[0]


class PackageSourcesLocator(caching._CacheLocator):
    """numba's own cache locator for a trimule_mj kernel, with the package digest in its stamp.

    Wraps the locator numba would pick (``NUMBA_CACHE_DIR``, the in-tree ``__pycache__`` or the
    user-wide directory, in numba's order), so the cache lives where numba would put it.
    """

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self._py_file = inner._py_file

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return str(self._inner.get_cache_path())

    def get_source_stamp(self) -> Any:
        return (self._inner.get_source_stamp(), sources_digest())

    def get_disambiguator(self) -> str:
        return str(self._inner.get_disambiguator())

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> PackageSourcesLocator | None:
        try:
            Path(py_file).resolve().relative_to(PACKAGE)
        except ValueError:
            return None  # not ours: numba's own locators take it
        locators: list[Any] = caching.CacheImpl._locator_classes
        for other in locators:
            if other is cls:
                continue
            inner = other.from_function(py_func, py_file)
            if inner is not None:
                return cls(inner)
        return None


_LOCATORS: list[Any] = caching.CacheImpl._locator_classes
if PackageSourcesLocator not in _LOCATORS:
    _LOCATORS.insert(0, PackageSourcesLocator)
