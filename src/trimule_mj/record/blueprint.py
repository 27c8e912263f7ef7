"""The package's blueprint (viewer layout) and sending it, prepared once, to each recording.

Both kinds of recording carry the same blueprint (the viewer keeps one blueprint per
application id): a "run" tab (the 3-D view beside per-joint error and torque plots, each a
view of ``joints/error`` or ``joints/torque`` whose default ``visible_series`` shows that
joint's series only) and a "torques" tab; each file activates its own tab.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from trimule_mj.names import JOINT_NAMES, MOTOR_NAMES, TORQUE_PLANTS, VARIANTS
from trimule_mj.record.chunks import APPLICATION_ID, fresh, prepared
from trimule_mj.record.run import series_layout


def _series_view(name: str, paths: Sequence[str]) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin="/", contents=[f"+ /{p}" for p in paths])


def _joint_view(name: str, entity: str, joint: str) -> rrb.TimeSeriesView:
    """A plot of one joint's series of a run's scalar entity, its other series hidden.

    A view default, ``visible_series`` true at the joint's instances (:func:`series_layout`),
    picks them (the entity logs no visible_series of its own); the hidden series stay in
    the legend, where a click shows them.
    """
    visible = [j == joint for _, j in series_layout(entity)]
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=[f"+ /{entity}"],
        defaults=[rr.SeriesLines(visible_series=visible)],
    )


def _run_layout() -> rrb.Container:
    errors = [_joint_view(f"{j} error", "joints/error", j) for j in JOINT_NAMES]
    torques = [_joint_view(f"{j} torque", "joints/torque", j) for j in JOINT_NAMES]
    sliding = [
        _series_view("s, epsilon", ["joints/sliding"]),
        _series_view("loop closure", ["loop_closure"]),
    ]
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial3DView(name="TriMule", origin="/world", contents=["+ /world/**"]),
            rrb.TextDocumentView(name="metrics", origin="/metrics"),
            row_shares=[3, 1],
        ),
        rrb.Vertical(*errors, name="tracking error"),
        rrb.Tabs(
            rrb.Vertical(*torques, name="torque"),
            _series_view("command / actual", ["joints/angle"]),
            rrb.Vertical(*sliding, name="sliding mode"),
            active_tab=0,
        ),
        column_shares=[2, 1, 1],
        name="run",
    )


def _torque_layout(plants: Sequence[str], variants: Sequence[str]) -> rrb.Container:
    rows = [
        rrb.Horizontal(
            *[
                _series_view(
                    f"{plant}: {motor}",
                    [f"torques/{plant}/{motor}/plant"]
                    + [f"torques/{plant}/{motor}/{v}" for v in variants],
                )
                for motor in MOTOR_NAMES
            ],
            name=plant,
        )
        for plant in plants
    ]
    return rrb.Horizontal(
        rrb.Vertical(*rows, name="driving torque"),
        rrb.Vertical(
            rrb.Spatial3DView(name="TriMule", origin="/world", contents=["+ /world/**"]),
            rrb.TextDocumentView(name="summary", origin="/torques/summary"),
        ),
        column_shares=[3, 1],
        name="torques",
    )


def blueprint(
    active: str = "run",
    plants: Sequence[str] = TORQUE_PLANTS,
    variants: Sequence[str] = VARIANTS,
) -> rrb.Blueprint:
    """The package's blueprint: tabs "run" and "torques"; ``active`` is the one shown."""
    tabs = rrb.Tabs(
        _run_layout(), _torque_layout(plants, variants), active_tab=0 if active == "run" else 1
    )
    return rrb.Blueprint(
        tabs,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded"),
        collapse_panels=False,
    )


def _blueprint_chunks(
    active: str, plants: Sequence[str], variants: Sequence[str]
) -> list[rr.chunk.Chunk]:
    """The chunks of :func:`blueprint` (built once per process for its arguments).

    The SDK consumes a blueprint's in-memory storage when it sends it, so what is kept is
    the blueprint's chunks, read back from a blueprint file written once.
    """

    def make() -> list[rr.chunk.Chunk]:
        with tempfile.TemporaryDirectory(prefix="trimule-rbl-") as tmp:
            path = Path(tmp) / "trimule.rbl"
            blueprint(active, plants, variants).save(APPLICATION_ID, path)
            reader = rr.chunk.RrdReader(path)
            return reader.stream(store=reader.blueprints()[0]).to_chunks()

    key = ("blueprint", active, tuple(plants), tuple(variants))
    return prepared(key, make)  # type: ignore[no-any-return]


def blueprint_stream() -> rr.RecordingStream:
    """A new blueprint stream of the application (what ``rec.send_blueprint`` logs into).

    Its SDK threads start in the background: create it well before :func:`send_blueprint`
    uses it, and its in-memory sink is attached without waiting for them.
    """
    return rr.RecordingStream._from_native(
        rr.bindings.new_blueprint(
            application_id=APPLICATION_ID,
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )


def send_blueprint(
    rec: rr.RecordingStream,
    active: str = "run",
    plants: Sequence[str] = TORQUE_PLANTS,
    variants: Sequence[str] = VARIANTS,
    *,
    stream: rr.RecordingStream | None = None,
) -> None:
    """Send :func:`blueprint` to ``rec``, active and default (as ``rec.send_blueprint`` does).

    Its chunks are prepared once per process (:func:`_blueprint_chunks`) and streamed, with
    fresh chunk ids, into ``stream`` (a fresh :func:`blueprint_stream`, used once, by
    default), whose in-memory storage is then sent to ``rec``.
    """
    chunks = _blueprint_chunks(active, plants, variants)
    stream = blueprint_stream() if stream is None else stream
    storage = stream.memory_recording().storage
    stream.send_chunks(fresh(chunks))
    rr.bindings.send_blueprint(storage, True, True, recording=rec.to_native())
