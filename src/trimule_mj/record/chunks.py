"""Recording streams, the sim_time timeline, and chunks prepared once per process.

Every recording is logged through an explicit :class:`rerun.RecordingStream` (never the
global one), so a process or a worker process can write several. What does not depend on
the run (a model's scene, the series styling, the blueprint) is logged once per process into
chunks (:func:`prepared`, :func:`logged_chunks`) that are re-sent to each recording with fresh
chunk ids (:func:`fresh`).
"""

from __future__ import annotations

import math
import tempfile
import uuid
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from rerun.error_utils import catch_and_log_exceptions

from trimule_mj.errors import InputError

APPLICATION_IDS = {
    "run": "trimule-mj-run",
    "torques": "trimule-mj-torques",
    "compare": "trimule-mj-compare",
}
"""Application id of each kind of recording the package writes.

One id per kind: the viewer keeps one blueprint per application id, so with one id shared a
run opened beside a torque check would be shown in the other's layout (empty plots).
"""
APPLICATION_ID = APPLICATION_IDS["run"]
"""Application id of a run recording (and of scratch recordings)."""
TIMELINE = "sim_time"
"""The duration timeline (s of simulated time) every temporal entity is logged on."""

_PREPARED: dict[Any, Any] = {}
"""Chunks prepared once per process: scenes by model fingerprint, blueprints by arguments."""
_PREPARED_LIMIT = 16


def new_recording(kind: str = "run") -> rr.RecordingStream:
    """A fresh RecordingStream of kind ``kind`` (APPLICATION_IDS) with a random recording id.

    Explicit ids: the SDK's default id is shared by a process and its children.
    """
    return rr.RecordingStream(APPLICATION_IDS[kind], recording_id=uuid.uuid4())


def strict() -> AbstractContextManager[Any]:
    """The SDK in strict mode: a logging error raises instead of becoming a warning."""
    return catch_and_log_exceptions(context="trimule_mj.record", strict=True)


def time_column(t: np.ndarray) -> rr.TimeColumn:
    """A sim_time duration column from times ``t`` (s), rounded to whole nanoseconds."""
    ns = np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def decimation_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Row indices that sample the evenly spaced times ``t`` (s) at about ``rate_hz`` (Hz)."""
    t = np.asarray(t, dtype=float)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate must be a positive number of Hz, got {rate_hz!r}")
    if len(t) < 2:
        return np.arange(len(t))
    dt = float(np.median(np.diff(t)))
    step = max(1, round(1.0 / (rate_hz * dt))) if dt > 0 else 1
    return np.arange(0, len(t), step)


def prepared(key: Any, make: Callable[[], Any]) -> Any:
    """``make()``, made once per process for ``key`` (the oldest of 16 keys is dropped)."""
    if key not in _PREPARED:
        while len(_PREPARED) >= _PREPARED_LIMIT:
            del _PREPARED[next(iter(_PREPARED))]
        _PREPARED[key] = make()
    return _PREPARED[key]


def logged_chunks(log: Callable[[rr.RecordingStream], None]) -> list[rr.chunk.Chunk]:
    """The chunks that ``log`` logs to a recording (a throwaway one, through a temporary file)."""
    with tempfile.TemporaryDirectory(prefix="trimule-rrd-") as tmp:
        path = Path(tmp) / "prepared.rrd"
        rec = new_recording()
        rec.save(path)
        try:
            with strict():
                log(rec)
            rec.flush()
        finally:
            rec.disconnect()
        reader = rr.chunk.RrdReader(path)
        chunks = reader.stream(store=reader.recordings()[0]).to_chunks()
    return [c for c in chunks if not c.entity_path.lstrip("/").startswith("__")]


def fresh(chunks: Iterable[rr.chunk.Chunk]) -> list[rr.chunk.Chunk]:
    """Copies of prepared chunks with new chunk ids, to send to one more recording."""
    return [c.with_entity_path(c.entity_path) for c in chunks]
