"""Package faces that import their names on first use: one name -> module map, its
``__getattr__`` and ``__dir__`` (PEP 562), shared by ``trimule_mj``, ``trimule_mj.control`` and
``trimule_mj.record`` so that importing a face loads none of the layers behind it."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping, MutableMapping
from typing import Any


def module_of(names_by_module: Mapping[str, Iterable[str]]) -> dict[str, str]:
    """{public name: its module} from {module: the public names it defines}."""
    return {name: module for module, names in names_by_module.items() for name in names}


def lazy_face(
    package: str,
    module_of: Mapping[str, str],
    namespace: MutableMapping[str, Any],
    cache: bool = False,
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package face that imports its public names on
    first use.

    Args:
        package: the face's dotted name (for the AttributeError's message).
        module_of: {public name: the module that defines it}.
        namespace: the face's ``globals()`` (``__dir__`` lists it too).
        cache: keep a name in ``namespace`` once imported (later look-ups skip the hook).
    """

    def __getattr__(name: str) -> Any:
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        if cache:
            namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(module_of))

    return __getattr__, __dir__
