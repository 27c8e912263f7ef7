"""Scalar series: every sample of an entity in one send_columns call, and its static styling."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr


def log_series_style(
    rec: rr.RecordingStream,
    entity: str,
    names: str | Sequence[str],
    colours: tuple[int, int, int] | Sequence[tuple[int, int, int]],
    width: float = 1.5,
) -> None:
    """Static SeriesLines of an entity: a name and a colour per series (instance), a width
    (UI points) for all."""
    names = [names] if isinstance(names, str) else list(names)
    rgb: list[Any] = [colours] * len(names) if isinstance(colours[0], int) else list(colours)
    rec.log(
        entity,
        rr.SeriesLines(names=names, colors=rgb, widths=[width] * len(names)),
        static=True,
    )


def send_scalars(
    rec: rr.RecordingStream, entity: str, times: rr.TimeColumn, values: np.ndarray
) -> None:
    """Every sample of an entity's series in one send_columns call.

    ``values`` (n,) is one series (one scalar a row); (n, k) is k series, the k scalars of a
    row being the instances of its Scalars batch (one chunk, one time and row-id column for all).
    """
    values = np.asarray(values, dtype=np.float64)
    k = 1 if values.ndim == 1 else values.shape[1]
    flat = np.ascontiguousarray(values).reshape(-1)
    offsets = np.arange(0, len(flat) + 1, k, dtype=np.int32)
    column = rr.ComponentColumn(
        rr.Scalars.descriptor_scalars(), rr.components.ScalarBatch(flat), offsets=offsets
    )
    rec.send_columns(entity, indexes=[times], columns=[column])


def send_series(
    rec: rr.RecordingStream,
    entity: str,
    times: rr.TimeColumn,
    values: np.ndarray,
    name: str,
    colour: tuple[int, int, int],
    width: float = 1.5,
) -> None:
    """Every sample in one send_columns call, then the static styling (width in UI points)."""
    send_scalars(rec, entity, times, values)
    log_series_style(rec, entity, name, colour, width)


def format_value(value: Any) -> str:
    """A value for a markdown table: floats to 6 significant digits, lists bracketed."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)
