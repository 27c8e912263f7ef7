"""One control tick: the plant kernels around a law, compiled together or with Python between.

A compiled law's tick is one machine-code call: :func:`~trimule_mj.sim.plant_side.sense`,
the law's kernel on views of the run's arrays (:func:`~trimule_mj.sim.plant_side.law_io`),
then :func:`~trimule_mj.sim.plant_side.actuate`. Every tick function has the signature

    tick(k, arrays) -> status

with ``arrays`` the tick's arrays declared once, :class:`~trimule_mj.sim.tick_arrays.TickArrays`
(a plain tuple in its order). The built-in laws share one function,
:func:`builtin_tick`, which calls the kernel of law number ``law`` of the registry
(:mod:`trimule_mj.control.registry`) and which numba caches on disk (it cannot cache a
function that receives another compiled function as an argument, but it can one that finds
them in a global tuple); a user's kernel gets the same tick compiled once per process by
:func:`compiled_tick`. A Python law's tick (:class:`PythonTick`) makes the same two plant calls
with the law's ``__call__`` in between, and checks what it returns.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numba import literal_unroll, njit
from numba.core.errors import NumbaExperimentalFeatureWarning

from trimule_mj.control.observation import N_OBS, N_OUT, OUTPUT, Observation
from trimule_mj.control.registry import law_classes
from trimule_mj.jit import JIT
from trimule_mj.sim.plant_side import OK, Arrays, K, actuate, law_io, sense, tick_array

BUILTIN_LAWS = tuple(law.kernel for law in law_classes())
"""The built-in law kernels, by their number in :func:`builtin_tick` (the registry's order)."""


@contextmanager
def first_class_quiet() -> Iterator[None]:
    """Within this block, numba's warning that first-class function types are experimental
    is not shown: typing the tuple of kernels goes through them on every cold compile of
    :func:`builtin_tick`, whose calls are direct (inlined) all the same."""
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore",
            "First-class function type feature is experimental",
            NumbaExperimentalFeatureWarning,
        )
        yield


@njit(**JIT)
def builtin_tick(law: int, k: int, arrays: Arrays) -> int:
    """The tick of built-in law number ``law`` (of :data:`BUILTIN_LAWS`).

    One compiled function for every built-in law: the plant kernels and the model are compiled
    into it once, not once per law; the loop over the kernels is unrolled at compile time, so
    each law's kernel is a direct call.
    """
    status = sense(k, arrays)
    if status != OK:
        return status
    obs, gains, state, out = law_io(arrays)
    number = 0
    for kernel in literal_unroll(BUILTIN_LAWS):
        if number == law:
            kernel(obs, gains, state, out)
        number += 1
    return actuate(k, arrays)


class BuiltinTick:
    """A built-in law's tick: ``tick(k, arrays) -> status`` calls :func:`builtin_tick` with
    the law's number (``law``), which the native callback passes on directly."""

    def __init__(self, law: int) -> None:
        self.law = law

    def __call__(self, k: int, arrays: Arrays) -> int:
        return int(builtin_tick(self.law, k, arrays))


BUILTIN_TICKS = {kernel: BuiltinTick(law) for law, kernel in enumerate(BUILTIN_LAWS)}
"""The tick of each built-in law kernel."""

_TICKS: dict[Any, Any] = {}


def compiled_tick(kernel: Any) -> Any:
    """The tick of a law kernel ``kernel(obs, gains, state, out)``: cached, or built once.

    A kernel that is not built in gets a tick specialised on it (a closure): compiled once
    per process and kernel, about 2 s (the plant kernels and the law load from numba's cache,
    the tick itself cannot be cached).
    """
    if kernel in BUILTIN_TICKS:
        return BUILTIN_TICKS[kernel]
    if kernel not in _TICKS:

        @njit(error_model="numpy")
        def tick(k: int, arrays: Arrays) -> int:
            status = sense(k, arrays)
            if status != OK:
                return status
            obs, gains, state, out = law_io(arrays)
            kernel(obs, gains, state, out)
            return actuate(k, arrays)

        _TICKS[kernel] = tick
    return _TICKS[kernel]


class LawFailure(Exception):
    """A Python law misbehaved at a tick (what went wrong, in words)."""


class PythonTick:
    """The tick of a Python law: sense, ``law(Observation)``, check the torques, actuate.

    Args:
        law: the object with ``__call__(obs) -> (3,)`` torques (N m).
        uses_model: whether to hand it M_J, C_J, G_J.
    """

    def __init__(self, law: Any, uses_model: bool) -> None:
        self.law = law
        self.uses_model = uses_model
        self._arrays: Arrays | None = None
        self._views: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0))

    def _views_of(self, arrays: Arrays) -> tuple[np.ndarray, np.ndarray]:
        """The observation vector and the output's torques of ``arrays``: views, made once
        per run (a run hands its tick the same arrays every tick)."""
        if arrays is not self._arrays:
            work = tick_array(arrays, "work")
            out = work[K.out : K.out + N_OUT]
            self._arrays, self._views = (
                arrays,
                (work[K.obs : K.obs + N_OBS], OUTPUT.view(out, "tau")),
            )
        return self._views

    def __call__(self, k: int, arrays: Arrays) -> int:
        """Run tick k; returns the plant's status, raises LawFailure if the law misbehaves."""
        status = sense(k, arrays)
        if status != OK:
            return int(status)
        vector, out_tau = self._views_of(arrays)
        obs = Observation.from_vector(vector, self.uses_model)
        try:
            tau = self.law(obs)
        except Exception as exc:  # the law's own error, whatever it is, ends the run
            raise LawFailure(f"raised {type(exc).__name__}: {exc}") from exc
        try:
            values = np.asarray(tau)
        except (TypeError, ValueError) as exc:
            raise LawFailure(f"returned {tau!r}, not 3 torques ({exc})") from None
        if values.dtype.kind not in "iuf":  # complex, bool, object, strings: not torques
            raise LawFailure(
                f"returned torques of dtype {values.dtype} ({tau!r}); expected 3 real numbers (N m)"
            )
        tau = values.astype(float)
        if tau.shape != (3,):
            raise LawFailure(f"returned an array of shape {tau.shape}, expected (3,)")
        if not np.all(np.isfinite(tau)):
            raise LawFailure(f"returned non-finite torques {tau.tolist()} N m")
        out_tau[:] = tau
        return int(actuate(k, arrays))
