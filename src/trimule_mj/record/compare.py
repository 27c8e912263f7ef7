"""``trimule view --compare``: several runs' joint errors and torques in one recording.

Each run recording's ``joints/<j>/error`` (mrad) and ``joints/<j>/torque`` (N m) chunks are
copied, as the SDK's chunk reader gives them (same times, same values), to
``runs/<run>/joints/<j>/{error,torque}`` of one recording of the ``compare`` kind, each styled
with the run's name and a colour of its own; its blueprint
(:func:`trimule_mj.record.blueprint.compare_blueprint`) overlays the runs in one plot per
joint and quantity. A run is named by its recording name (the file's stem if it has none);
names that repeat get ``-2``, ``-3``, ... appended in the order of the files.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from trimule_mj.errors import InputError
from trimule_mj.names import JOINT_NAMES
from trimule_mj.record.blueprint import blueprint_stream, compare_plots, send_blueprint
from trimule_mj.record.chunks import APPLICATION_IDS
from trimule_mj.record.files import corners_for, recording_file
from trimule_mj.record.series import log_series_style
from trimule_mj.record.viewer import check_recording_file

COMPARED = ("error", "torque")
"""The per-joint series of a run that the comparison holds."""
RUN_COLOURS = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
"""Colour of the k-th run (cycled beyond ten)."""
_SERIES = re.compile(r"/?joints/([^/]+)/([^/]+)")
_SCALARS = "Scalars:scalars"


def _run_chunks(path: Path) -> tuple[str, list[rr.chunk.Chunk]]:
    """A run file's name (recording name, else the file's stem) and its temporal chunks."""
    reader = rr.chunk.RrdReader(path)
    stores = reader.recordings()
    if not stores or stores[0].application_id != APPLICATION_IDS["run"]:
        raise InputError(f"not a run recording ({APPLICATION_IDS['run']}): {path}")
    name = path.stem
    chunks = []
    for chunk in reader.stream(store=stores[0]).to_chunks():
        entity = chunk.entity_path.lstrip("/")
        if entity == "__properties":
            batch = chunk.to_record_batch()
            if "RecordingInfo:name" in batch.schema.names:
                names = batch.column("RecordingInfo:name").flatten().to_pylist()
                name = str(names[-1]) if names else name
        elif not chunk.is_static:
            chunks.append(chunk)
    return name, chunks


def _unique(names: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name}-{seen[name]}")
    return out


def _values(chunks: Sequence[rr.chunk.Chunk]) -> np.ndarray:
    """The scalars of a series' chunks, in time order."""
    times, values = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        values.append(batch.column(_SCALARS).flatten().to_numpy(zero_copy_only=False))
        times.append(batch.column("sim_time").cast("int64").to_numpy())
    t, v = np.concatenate(times), np.concatenate(values)
    return np.asarray(v[np.argsort(t, kind="stable")], dtype=float)


def compare_output(paths: Sequence[str | os.PathLike[str]]) -> Path:
    """The temporary .rrd a comparison of ``paths`` is written to when no file is given.

    Named after the files compared, so that comparing the same files again replaces it.
    """
    key = "\0".join(str(Path(p).resolve()) for p in paths).encode()
    digest = hashlib.blake2b(key, digest_size=6).hexdigest()
    return Path(tempfile.gettempdir()) / f"trimule-compare-{digest}.rrd"


def write_compare_recording(
    out: str | os.PathLike[str], paths: Sequence[str | os.PathLike[str]]
) -> Path:
    """Write one recording of every run's joint errors and torques, overlaid by joint.

    Args:
        out: the .rrd to write (replaced whole, on success only).
        paths: two or more run recordings (:func:`trimule_mj.record.write_run_recording`).

    Returns:
        ``out``.

    Raises:
        InputError: fewer than two files; a file missing, not an .rrd, not a run recording
            or without a joint error or torque series (each naming the file).
    """
    if len(paths) < 2:
        raise InputError("--compare needs two or more run recordings")
    files = [check_recording_file(p) for p in paths]
    runs = [_run_chunks(f) for f in files]
    names = [rr.escape_entity_path_part(n) for n in _unique([n for n, _ in runs])]
    values: dict[str, np.ndarray] = {}
    with recording_file(out, "compare", kind="compare") as rec:
        bp_stream = blueprint_stream("compare")  # its threads start while the rest is logged
        for k, (file, name, (label, chunks)) in enumerate(zip(files, names, runs, strict=True)):
            by_entity: dict[str, list[rr.chunk.Chunk]] = {}
            for chunk in chunks:
                match = _SERIES.fullmatch(chunk.entity_path)
                if match and match[1] in JOINT_NAMES and match[2] in COMPARED:
                    if _SCALARS in chunk.to_record_batch().schema.names:
                        entity = f"runs/{name}/joints/{match[1]}/{match[2]}"
                        by_entity.setdefault(entity, []).append(chunk)
            if not by_entity:
                raise InputError(f"no joint error or torque series in {file}")
            colour = RUN_COLOURS[k % len(RUN_COLOURS)]
            for entity, series in by_entity.items():
                rec.send_chunks([c.with_entity_path(f"/{entity}") for c in series])
                log_series_style(rec, entity, label, colour)
                values[entity] = _values(series)
        plots = [p for views in compare_plots(names).values() for p in views]
        send_blueprint(rec, "compare", tuple(names), corners_for(plots, values), stream=bp_stream)
    return Path(out)
