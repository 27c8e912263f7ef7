"""Named slots of a flat buffer, declared once as an ordered list of (name, shape, unit).

The closed loop passes flat float64 (or int64) arrays between MuJoCo's callback and compiled
code: the observation a law reads, its gains and state, the run's constants and trace rows. A
:class:`Layout` declares one such buffer as an ordered list of :class:`Slot` s; the offsets
follow from the order, so they tile the buffer by construction, and every reader and writer
derives its indices from the one declaration:

* compiled code reads ``buf[L.at.name + i]``: ``at`` is a namedtuple of offsets, which numba
  freezes into the machine code as constants (a kernel costs exactly what it did with
  hand-numbered integer constants, and reads the same bits);
* Python reads ``L.view(buf, "name")`` (a view of the slot's shape) and writes with
  :meth:`Layout.pack`.

A layout may end in a *tail*: a slot of run-dependent length from a fixed offset to the end of
the buffer (the law's gains after the run's constants, qpos after the trace columns).
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True)
class Slot:
    """One named slot: ``shape`` () for a scalar, (3,) for a vector, (3, 3) row-major.

    Attributes:
        name: the slot's name (as the paper names the quantity where it does: M_J, s, ...).
        shape: its shape; the slot holds ``prod(shape)`` entries.
        unit: SI unit of its entries ("" for a pure number or an id).
        doc: what it holds, in a line.
    """

    name: str
    shape: tuple[int, ...] = ()
    unit: str = ""
    doc: str = ""

    @property
    def size(self) -> int:
        """Entries the slot holds."""
        return math.prod(self.shape)


def slot(name: str, shape: int | tuple[int, ...] = (), unit: str = "", doc: str = "") -> Slot:
    """A :class:`Slot`; an int ``shape`` n means (n,)."""
    return Slot(name, (shape,) if isinstance(shape, int) else tuple(shape), unit, doc)


class Layout:
    """A flat buffer's slots, in order, with an optional tail of run-dependent length.

    Args:
        name: the buffer's name (in messages and docs).
        slots: the fixed slots, in buffer order.
        tail: the slot from the end of the fixed slots to the end of the buffer, if any (its
            shape is ignored: its length is the buffer's).
        dtype: the buffer's element type.

    Attributes:
        at: namedtuple of every slot's offset by name (the tail's is :attr:`size`).
        size: entries of the fixed slots (a buffer has at least this many).
    """

    def __init__(
        self,
        name: str,
        slots: Sequence[Slot],
        tail: Slot | None = None,
        dtype: npt.DTypeLike = np.float64,
    ) -> None:
        names = [s.name for s in slots] + ([tail.name] if tail is not None else [])
        if len(set(names)) != len(names):
            raise ValueError(f"layout {name}: a slot name repeats in {names}")
        self.name = name
        self.slots = tuple(slots)
        self.tail = tail
        self.dtype = np.dtype(dtype)
        offsets, at = {}, 0
        for s in self.slots:
            offsets[s.name] = at
            at += s.size
        self.size = at
        if tail is not None:
            offsets[tail.name] = at
        self._offsets = offsets
        self._by_name = {s.name: s for s in self.slots}
        slots_type: Any = namedtuple(f"{name}_slots", names)  # type: ignore[misc]
        self.at: Any = slots_type(*offsets.values())

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {len(self.slots)} slots, size {self.size})"

    def __iter__(self) -> Any:
        return iter(self.slots)

    @property
    def names(self) -> tuple[str, ...]:
        """The fixed slots' names, in order."""
        return tuple(self._by_name)

    def slot(self, name: str) -> Slot:
        """The slot called ``name`` (KeyError names the layout's slots)."""
        if name in self._by_name:
            return self._by_name[name]
        if self.tail is not None and name == self.tail.name:
            return self.tail
        raise KeyError(f"layout {self.name} has no slot {name!r}; it has {list(self._offsets)}")

    def span(self, name: str) -> slice:
        """The index range of a fixed slot (the tail's runs to the end)."""
        s = self.slot(name)
        start = self._offsets[name]
        return slice(start, None) if s is self.tail else slice(start, start + s.size)

    def view(self, buf: np.ndarray, name: str) -> np.ndarray:
        """A view of slot ``name`` of ``buf`` (its last axis is the layout's), slot-shaped.

        A 2-D ``buf`` (rows of this layout, as the trace) gives (rows, *shape); a scalar slot
        gives a 0-d view of a 1-D buffer and a 1-D column of a 2-D one.
        """
        s = self.slot(name)
        part = buf[..., self.span(name)]
        if s is self.tail:
            return part
        return part.reshape(buf.shape[:-1] + s.shape)

    def new(self, tail_size: int = 0, fill: float = 0.0, rows: int | None = None) -> np.ndarray:
        """A fresh buffer (``rows`` of them stacked, if given) filled with ``fill``."""
        width = self.size + (tail_size if self.tail is not None else 0)
        shape = (width,) if rows is None else (rows, width)
        return np.full(shape, fill, dtype=self.dtype)

    def pack(
        self, values: Mapping[str, Any], fill: float = 0.0, tail: npt.ArrayLike | None = None
    ) -> np.ndarray:
        """A buffer with the given slots set (the rest ``fill``) and ``tail`` at the end.

        Raises:
            KeyError: a name that is not a slot; ValueError: a value of the wrong size.
        """
        tail_values = np.asarray([] if tail is None else tail, dtype=self.dtype).reshape(-1)
        buf = self.new(len(tail_values), fill)
        for name, value in values.items():
            s = self.slot(name)
            if s is self.tail:
                raise KeyError(f"layout {self.name}: give the tail {name!r} as tail=")
            v = np.asarray(value, dtype=self.dtype).reshape(-1)
            if v.size != s.size:
                raise ValueError(
                    f"layout {self.name}: {name} takes {s.size} entries {s.shape}, got {v.size}"
                )
            buf[self.span(name)] = v
        buf[self.size :] = tail_values
        return buf

    def unpack(self, buf: np.ndarray, names: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Views of the named slots of ``buf`` (every fixed slot, and the tail, by default)."""
        if names is None:
            names = list(self.names) + ([self.tail.name] if self.tail is not None else [])
        return {name: self.view(buf, name) for name in names}

    def markdown(self) -> str:
        """The layout as a Markdown table: offset, name, shape, unit, what it holds."""
        lines = [
            f"`{self.name}` ({self.dtype.name}, {self.size} entries"
            f"{' + ' + self.tail.name if self.tail else ''}):",
            "",
            "| offset | slot | shape | unit | holds |",
            "|---|---|---|---|---|",
        ]
        for s in self.slots + ((self.tail,) if self.tail else ()):
            shape = "rest" if s is self.tail else (str(s.shape) if s.shape else "scalar")
            lines.append(f"| {self._offsets[s.name]} | `{s.name}` | {shape} | {s.unit} | {s.doc} |")
        return "\n".join(lines)
