"""The kernels' disk cache: every package kernel's stamp covers the whole package source."""

from __future__ import annotations

import hashlib

from numba.core import caching

from trimule_mj import jit
from trimule_mj.model.compiled import dynamics
from trimule_mj.sim import ticks as tick


def _locator(dispatcher: object) -> caching._CacheLocator:
    return dispatcher._cache._impl.locator  # type: ignore[attr-defined]


def test_package_kernels_use_the_package_stamp() -> None:
    for kernel in (tick.builtin_tick, dynamics.terms_in):
        locator = _locator(kernel)
        assert isinstance(locator, jit.PackageSourcesLocator)
        stamp = locator.get_source_stamp()
        # numba's own stamp of the kernel's file, and the digest of every package source.
        assert stamp[0] == locator._inner.get_source_stamp()
        assert stamp[1] == jit.sources_digest()


def test_digest_covers_every_source_file() -> None:
    h = hashlib.sha256()
    for source in sorted(jit.PACKAGE.rglob("*.py")):
        h.update(str(source.relative_to(jit.PACKAGE)).encode())
        h.update(source.read_bytes())
    assert jit.sources_digest() == h.hexdigest()
    assert (jit.PACKAGE / "model" / "compiled" / "dynamics.py") in set(jit.PACKAGE.rglob("*.py"))


def test_kernels_outside_the_package_keep_numba_locators(tmp_path) -> None:  # noqa: ANN001
    source = tmp_path / "user_kernel.py"
    source.write_text("def f():\n    return 1\n")
    namespace: dict[str, object] = {}
    exec(compile(source.read_text(), str(source), "exec"), namespace)
    assert jit.PackageSourcesLocator.from_function(namespace["f"], str(source)) is None
