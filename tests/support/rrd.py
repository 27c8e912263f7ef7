"""Reading .rrd files back with the SDK's chunk reader (``rerun.chunk.RrdReader``), for tests.

The package writes recordings and never reads them; the tests and the benchmarks read them
back here, to compare entity paths, times and values with what was logged.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

from trimule_mj.errors import InputError
from trimule_mj.record import TIMELINE, check_recording_file


@dataclass
class EntityData:
    """What one entity holds.

    Attributes:
        path: entity path as the SDK writes it, without the leading "/".
        sim_time: (n,) sim_time of the temporal rows (s), sorted; empty if only static.
        sim_time_ns: the same in integer nanoseconds.
        values: {component ("Scalars:scalars", ...): temporal values}: an (n, ...) array when
            every row has the same number of numbers (one scalar a row gives (n,), k scalars
            a row (n, k)), else a list of rows.
        static: {component: value of the last static row}.
    """

    path: str
    sim_time: np.ndarray
    sim_time_ns: np.ndarray
    values: dict[str, Any] = field(default_factory=dict)
    static: dict[str, Any] = field(default_factory=dict)

    @property
    def scalars(self) -> np.ndarray:
        """The Scalars:scalars values: (n,) for one series, (n, k) for k (see series_layout)."""
        return self.values["Scalars:scalars"]


@dataclass
class RecordingData:
    """A recording read from an .rrd file: its properties and its entities by path."""

    path: Path
    application_id: str
    recording_id: str
    name: str | None
    entities: dict[str, EntityData]
    blueprints: int

    def __getitem__(self, entity: str) -> EntityData:
        return self.entities[entity.lstrip("/")]

    def __contains__(self, entity: object) -> bool:
        return isinstance(entity, str) and entity.lstrip("/") in self.entities

    def __iter__(self) -> Iterator[str]:
        return iter(self.entities)

    def __len__(self) -> int:
        return len(self.entities)

    def under(self, prefix: str) -> dict[str, EntityData]:
        """The entities at or below ``prefix``."""
        prefix = prefix.strip("/")
        return {p: e for p, e in self.entities.items() if p == prefix or p.startswith(prefix + "/")}


def _inner_numpy(arr: pa.Array) -> np.ndarray | None:
    """A flat arrow array of numbers (or fixed-size lists of them) as numpy, else None."""
    shape: list[int] = []
    while pa.types.is_fixed_size_list(arr.type):
        if arr.null_count:
            return None
        shape.append(arr.type.list_size)
        arr = arr.flatten()
    if (
        not (
            pa.types.is_integer(arr.type)
            or pa.types.is_floating(arr.type)
            or pa.types.is_boolean(arr.type)
        )
        or arr.null_count
    ):
        return None
    flat = arr.to_numpy(zero_copy_only=False)
    size = int(np.prod(shape)) if shape else 1
    return flat.reshape((len(flat) // size, *shape)) if shape else flat


def _column_values(arr: pa.Array) -> Any:
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if (pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type)) and not arr.null_count:
        lengths = np.diff(np.asarray(arr.offsets))
        inner = _inner_numpy(arr.flatten())
        if inner is not None and len(lengths) and np.all(lengths == lengths[0]):
            out = inner.reshape((len(arr), int(lengths[0]), *inner.shape[1:]))
            return out[:, 0] if lengths[0] == 1 else out
        if inner is not None:
            return list(np.split(inner, np.cumsum(lengths)[:-1]))
    rows = arr.to_pylist()
    if rows and all(isinstance(r, list) and len(r) == 1 for r in rows):
        return [r[0] for r in rows]
    return rows


def _concat(parts: list[Any]) -> Any:
    if all(isinstance(p, np.ndarray) for p in parts):
        try:
            return np.concatenate(parts)
        except ValueError:
            pass
    out: list[Any] = []
    for p in parts:
        out.extend(list(p))
    return out


def _take(values: Any, order: np.ndarray) -> Any:
    if isinstance(values, np.ndarray):
        return values[order]
    return [values[i] for i in order]


def read_recording(path: str | os.PathLike[str]) -> RecordingData:
    """Read an .rrd back with the SDK's reader (``rerun.chunk.RrdReader``).

    Returns:
        Per entity path: its sim_time and values of the temporal rows, its static values;
        and the recording's application id, recording id and name.

    Raises:
        InputError: the file is missing, unreadable or not an .rrd holding a recording.
    """
    path = check_recording_file(path)
    reader = rr.chunk.RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise InputError(f"{path} holds no recording")
    store = stores[0]
    temporal: dict[str, list[tuple[np.ndarray, dict[str, Any]]]] = {}
    static: dict[str, dict[str, Any]] = {}
    name = None
    for chunk in reader.stream(store=store):
        entity = chunk.entity_path.lstrip("/")
        batch = chunk.to_record_batch()
        timelines = set(chunk.timeline_names)
        comps = {
            f.name: batch.column(i)
            for i, f in enumerate(batch.schema)
            if f.name not in timelines and not f.name.startswith("rerun.controls")
        }
        if chunk.is_static:
            for comp, arr in comps.items():
                vals = _column_values(arr)
                static.setdefault(entity, {})[comp] = vals[-1] if len(vals) else None
                if entity == "__properties" and comp == "RecordingInfo:name" and len(vals):
                    name = vals[-1]
            continue
        if TIMELINE not in timelines:
            continue
        times = np.asarray(batch.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False))
        temporal.setdefault(entity, []).append(
            (times, {c: _column_values(a) for c, a in comps.items()})
        )
    entities: dict[str, EntityData] = {}
    for entity in sorted(set(temporal) | set(static)):
        if entity.startswith("__"):
            continue
        parts = temporal.get(entity, [])
        ns = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, np.int64)
        order = np.argsort(ns, kind="stable")
        values: dict[str, Any] = {}
        comp_names = dict.fromkeys(c for _, comps in parts for c in comps)
        for comp in comp_names:
            if all(comp in comps for _, comps in parts):
                values[comp] = _take(_concat([comps[comp] for _, comps in parts]), order)
        entities[entity] = EntityData(
            entity, ns[order] / 1e9, ns[order], values, static.get(entity, {})
        )
    return RecordingData(
        path, store.application_id, store.recording_id, name, entities, len(reader.blueprints())
    )


def chunk_ids(path: str | os.PathLike[str]) -> list[str]:
    """The ids of the chunks of an .rrd's recording (not its blueprint), in file order."""
    reader = rr.chunk.RrdReader(check_recording_file(path))
    stores = reader.recordings()
    return [c.id for c in reader.stream(store=stores[0])] if stores else []


def read_blueprint(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """The first blueprint an .rrd holds: per blueprint entity, its components' last values.

    Entity paths without the leading "/" (``view/<id>``, ``view/<id>/ViewContents``,
    ``view/<id>/defaults``, ``container/<id>``, ...); empty if the file holds no blueprint.

    Raises:
        InputError: the file is missing, unreadable or not an .rrd.
    """
    path = check_recording_file(path)
    reader = rr.chunk.RrdReader(path)
    stores = reader.blueprints()
    out: dict[str, dict[str, Any]] = {}
    if not stores:
        return out
    for chunk in reader.stream(store=stores[0]):
        batch = chunk.to_record_batch()
        skip = set(chunk.timeline_names)
        for i, f in enumerate(batch.schema):
            if f.name in skip or f.name.startswith("rerun.controls"):
                continue
            vals = _column_values(batch.column(i))
            if len(vals):
                out.setdefault(chunk.entity_path.lstrip("/"), {})[f.name] = vals[-1]
    return out


def declared_arrow_type(component_type: str) -> pa.DataType | None:
    """The arrow type rerun-sdk declares for a component type (``rerun.components.X``).

    None for a component type the SDK has no batch class for (not one of Rerun's own).
    """
    prefix = "rerun.components."
    if not component_type.startswith(prefix):
        return None
    batch = getattr(rr.components, component_type[len(prefix) :] + "Batch", None)
    return None if batch is None else batch._ARROW_DATATYPE


def arrow_type_mismatches(
    path: str | os.PathLike[str], checked: list[int] | None = None
) -> list[str]:
    """Every data column of the recording whose arrow type differs from the declared one.

    A column holds a list of its component per row; its item type must equal (nullability
    of nested fields included, as the viewer requires) the type the SDK declares for the
    column's ``rerun:component_type``. Also a column without a component type is reported.

    Returns:
        ``"<entity> <component>: <type> != <declared>"`` per mismatch (empty: all match);
        ``checked`` (if given) gets the number of data columns compared appended.
    """
    reader = rr.chunk.RrdReader(check_recording_file(path))
    out = []
    seen = 0
    for store in reader.recordings():
        for chunk in reader.stream(store=store):
            if chunk.entity_path.lstrip("/").startswith("__"):
                continue
            schema = chunk.to_record_batch().schema
            for f in schema:
                meta = f.metadata or {}
                if meta.get(b"rerun:kind") != b"data":
                    continue
                ctype = meta.get(b"rerun:component_type", b"").decode()
                want = declared_arrow_type(ctype)
                got = f.type.value_type if pa.types.is_list(f.type) else f.type
                seen += 1
                if want is None or not got.equals(want):
                    out.append(f"{chunk.entity_path} {f.name}: {got} != {want} ({ctype!r})")
    if checked is not None:
        checked.append(seen)
    return out
