"""The built-in laws' declarations, loaded from their registration lines.

A law is declared in a file of its own under ``trimule_mj/control/`` as a
:class:`~trimule_mj.control.base.BuiltinLaw` subclass (name, paper or baseline, gains, state,
kernel, docstring, gain design). Adding one takes that file and one line in
:data:`trimule_mj.names.REGISTRY` (``name -> module:Class``, in the order of the compiled
dispatch). The table sits in :mod:`trimule_mj.names`, the package's lowest layer, so that
reading the names costs nothing and imports no control module; this module loads the classes,
and the name lists, the public class names, the paper's laws and the baselines, the
gain-file validation, the compiled dispatch and the gain design all read them from here.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING

from trimule_mj.names import REGISTRY

if TYPE_CHECKING:
    from trimule_mj.control.base import BuiltinLaw

__all__ = [
    "REGISTRY",
    "baseline_laws",
    "gain_set_dir",
    "law_class",
    "law_classes",
    "law_number",
    "paper_laws",
    "repo_gains_dir",
]

_CLASSES: dict[str, type[BuiltinLaw]] = {}


def repo_gains_dir() -> Path:
    """``controllers/`` of the source tree: each registered law's bundled gain file,
    ``<name>.toml`` (written by :mod:`trimule_mj.control.design`)."""
    return Path(__file__).resolve().parents[3] / "controllers"


def gain_set_dir(gain_set: str = "ideal") -> Path:
    """The source tree's folder of one bundled gain set: ``controllers/`` (the ideal drive's)
    or ``controllers/<gain_set>/`` (:data:`trimule_mj.control.design.GAIN_SETS`)."""
    return repo_gains_dir() if gain_set == "ideal" else repo_gains_dir() / gain_set


def law_class(name: str) -> type[BuiltinLaw]:
    """The declaration of built-in law ``name`` (imported on first use).

    Raises:
        KeyError: ``name`` is not registered.
        TypeError: the registered class is not a BuiltinLaw or declares another name.
    """
    if name not in _CLASSES:
        from trimule_mj.control.base import BuiltinLaw

        module, _, attr = REGISTRY[name].partition(":")
        cls = getattr(importlib.import_module(module), attr)
        if not (isinstance(cls, type) and issubclass(cls, BuiltinLaw)) or cls.name != name:
            raise TypeError(
                f"registry entry {name!r} -> {REGISTRY[name]} is not a BuiltinLaw named {name!r}"
            )
        _CLASSES[name] = cls
    return _CLASSES[name]


def law_classes() -> tuple[type[BuiltinLaw], ...]:
    """Every built-in law's declaration, in dispatch order."""
    return tuple(law_class(name) for name in REGISTRY)


def paper_laws() -> tuple[str, ...]:
    """The paper's laws (PID, SMC, MSMC), in registry order (the paper's, worst first): every
    built-in law that declares ``paper = True``. Loads the declarations (numba)."""
    return tuple(cls.name for cls in law_classes() if cls.paper)


def baseline_laws() -> tuple[str, ...]:
    """The baselines, in registry order: every built-in law that does not declare itself one of
    the paper's (``paper = False``, the default). Loads the declarations (numba)."""
    return tuple(cls.name for cls in law_classes() if not cls.paper)


def integrating_laws() -> dict[str, str]:
    """{law: what integrates its error} of every built-in law that declares an ``integrator``,
    in registry order. Loads the declarations (numba)."""
    return {cls.name: cls.integrator for cls in law_classes() if cls.integrator}


def searched_laws() -> tuple[str, ...]:
    """The laws the gain searches tune (scripts/tune_switching.py, scripts/tune_servo.py), in
    registry order: every built-in law on the shared bandwidth (``shared_bandwidth = True``);
    a law tuned by its own rule is left out. Loads the declarations (numba)."""
    return tuple(cls.name for cls in law_classes() if cls.shared_bandwidth)


def law_number(name: str) -> int:
    """The dispatch number of built-in law ``name`` (its position in :data:`REGISTRY`)."""
    return list(REGISTRY).index(name)
