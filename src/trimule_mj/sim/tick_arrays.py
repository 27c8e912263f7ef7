"""The arrays of a control tick, declared once: every tick is ``tick(k, arrays)``.

:class:`TickArrays` names MjData's eight arrays and the run's five (the buffers of
:mod:`trimule_mj.sim.plant_side`'s layouts) in the order every tick takes them: the built-in
tick, a user kernel's, a Python law's, the native dispatcher's row reader and the Gymnasium
environment's. Compiled code reads one by name with :func:`tick_array`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload


class TickArrays(NamedTuple):
    """The arrays of one control tick, in the order every tick takes them: ``tick(k, arrays)``
    with ``arrays`` a plain tuple in this order (:func:`tick_arrays`; numba types a plain
    tuple's items in C, a named tuple's in Python, 2.5 us a call). Compiled code reads
    ``tick_array(arrays, "name")`` (:func:`tick_array`). MjData's arrays first (they never
    move), then the run's.
    """

    qpos: np.ndarray
    """MjData.qpos (nq,)."""
    qvel: np.ndarray
    """MjData.qvel (nv,)."""
    site_xpos: np.ndarray
    """MjData.site_xpos (nsite, 3)."""
    site_xmat: np.ndarray
    """MjData.site_xmat (nsite, 9)."""
    xipos: np.ndarray
    """MjData.xipos (nbody, 3)."""
    ctrl: np.ndarray
    """MjData.ctrl (nu,)."""
    qfrc_applied: np.ndarray
    """MjData.qfrc_applied (nv,)."""
    xfrc_applied: np.ndarray
    """MjData.xfrc_applied (nbody, 6)."""
    icfg: np.ndarray
    """The run's addresses and switches (``plant_side.ICFG``, int64)."""
    consts: np.ndarray
    """The run's constants and the law's gains (``plant_side.CONSTS``)."""
    schedule: np.ndarray
    """The reference, disturbance and tool force per tick (rows of ``plant_side.SCHEDULE``)."""
    rows: np.ndarray
    """The trace buffer (rows of ``plant_side.TRACE``)."""
    work: np.ndarray
    """What changes from tick to tick, the law's state its tail (``plant_side.WORK``)."""


POSITION = {name: i for i, name in enumerate(TickArrays._fields)}
"""Each tick array's position in the tuple a tick receives, by name."""


def tick_array(arrays: Arrays, name: str) -> np.ndarray:
    """The tick array called ``name`` (a :class:`TickArrays` field) of a tick's ``arrays``.

    Compiled code calls it with a literal name, ``tick_array(arrays, "work")``, which numba
    resolves to the array's position at compile time (a tuple of arrays of several types is
    indexed by constants only); a misspelt name fails the compile.
    """
    return arrays[POSITION[name] if name in POSITION else _position(name)]


def _position(name: str) -> int:
    if name not in POSITION:
        raise KeyError(f"no tick array {name!r}; the tick's arrays are {TickArrays._fields}")
    return POSITION[name]


@overload(tick_array)
def _tick_array(arrays: Any, name: Any) -> Any:
    if not isinstance(name, types.StringLiteral):
        return None
    position = _position(name.literal_value)

    def at(arrays: Any, name: Any) -> Any:
        return arrays[position]

    return at


MJDATA_ARRAYS = TickArrays._fields[: TickArrays._fields.index("icfg")]
"""The tick arrays that are MjData's, by their MjData names."""
RUN_ARRAYS = TickArrays._fields[len(MJDATA_ARRAYS) :]
"""The tick arrays that are the run's own (``plant_side.LAYOUTS``)."""
Arrays = tuple[np.ndarray, ...]
"""The type of a tick's arrays (a plain tuple in :class:`TickArrays` order)."""


def tick_arrays(
    data: Any,
    icfg: np.ndarray,
    consts: np.ndarray,
    schedule: np.ndarray,
    rows: np.ndarray,
    work: np.ndarray,
) -> Arrays:
    """A run's tick arrays: ``data``'s (an MjData) and its own, a plain tuple in
    :class:`TickArrays` order."""
    return tuple(getattr(data, name) for name in MJDATA_ARRAYS) + (
        icfg,
        consts,
        schedule,
        rows,
        work,
    )
