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
from importlib import metadata
from pathlib import Path
from typing import Any

import numba
from numba.core import caching

TESTED = {"numba": (0, 68), "llvmlite": (0, 50), "mujoco": (4, 1)}
"""The (major, minor) releases the native callback and the cache locator were tested on: the
ranges pyproject.toml pins. Both reach into internals of numba (the cache locator list, the
CFunc cache API) and of MuJoCo (the byte offset of mjData.time); :func:`check_versions` and
:func:`trimule_mj.sim.native.self_check` turn a mismatch into a clear error."""


def versions() -> dict[str, str]:
    """The installed versions of the packages of :data:`TESTED`."""
    return {name: metadata.version(name) for name in TESTED}


def describe_versions() -> str:
    """ "numba 0.68.1, llvmlite 0.50.0, mujoco 4.1.0 (tested: numba 0.68.x, ...)"."""
    have = ", ".join(f"{k} {v}" for k, v in versions().items())
    tested = ", ".join(f"{k} {a}.{b}.x" for k, (a, b) in TESTED.items())
    return f"{have} (tested: {tested})"


def check_versions() -> None:
    """Raise :class:`~trimule_mj.errors.TriMuleError` naming the versions if an installed
    numba, llvmlite or mujoco is outside the tested minor release."""
    from trimule_mj.errors import TriMuleError

    for name, want in TESTED.items():
        have = tuple(int(x) for x in metadata.version(name).split(".")[:2])
        if have != want:
            raise TriMuleError(
                f"the compiled control loop reaches into {name} internals and "
                f"was tested on another release: {describe_versions()}; "
                f"install the versions pyproject.toml pins"
            )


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


_LOCATORS: list[Any] | None = getattr(caching.CacheImpl, "_locator_classes", None)
if not isinstance(_LOCATORS, list):  # numba's internals moved: refuse rather than run stale code
    check_versions()
    raise ImportError(
        f"numba {numba.__version__} has no CacheImpl._locator_classes list, which "
        f"trimule_mj's kernel cache extends ({describe_versions()})"
    )
if PackageSourcesLocator not in _LOCATORS:
    _LOCATORS.insert(0, PackageSourcesLocator)
