"""The viewer layouts (blueprints) of the three kinds of recording, and sending them.

Each kind has its own application id (:data:`~trimule_mj.record.chunks.APPLICATION_IDS`) and
blueprint, so that files of different kinds opened together each show their own layout:

* run: the 3-D robot (framed on the robot and the whole path) beside one error plot per
  joint, and tabs of per-joint torque and angle plots, the sliding variables and loop
  closure, and the metrics table;
* torques: per plant and motor, the plant's torque against the analytic ones and their
  residuals, beside the summary table and the robot;
* compare: per joint, every run's error, and every run's torque, one series per run.

Every plot holds only the entities it draws (one series each), its unit in its title, its
legend hidden when it draws one series and otherwise in the corner the data cross least. A
blueprint's chunks are built once per process for its arguments and re-sent to each
recording with fresh chunk ids.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from trimule_mj.names import JOINT_NAMES, MOTOR_NAMES
from trimule_mj.record.chunks import APPLICATION_IDS, fresh, prepared
from trimule_mj.record.framing import Frame

Corners = tuple[tuple[str, rrb.components.Corner2D], ...]
"""(view name, legend corner) of the plots whose legend is shown."""


def plot(name: str, entities: Sequence[str], corners: Corners) -> rrb.TimeSeriesView:
    """A plot of ``entities``; its legend in ``corners``' corner for ``name``, else hidden."""
    corner = dict(corners).get(name)
    legend = (
        rrb.PlotLegend(corner, visible=True)
        if corner is not None
        else rrb.PlotLegend(visible=False)
    )
    return rrb.TimeSeriesView(
        name=name, origin="/", contents=[f"+ /{e}" for e in entities], plot_legend=legend
    )


def _robot_view(frame: Frame | None) -> rrb.Spatial3DView:
    return rrb.Spatial3DView(
        name="TriMule",
        origin="/world",
        contents=["+ /world/**"],
        eye_controls=None if frame is None else frame.controls(),
    )


def run_plots(sliding: bool) -> dict[str, list[tuple[str, list[str]]]]:
    """The run layout's plots: per group (tab), (view name, its entities) in order."""
    groups: dict[str, list[tuple[str, list[str]]]] = {
        "tracking error": [(f"{j} error (mrad)", [f"joints/{j}/error"]) for j in JOINT_NAMES],
        "torque": [
            (
                f"{j} torque (N m)",
                [f"joints/{j}/torque"] + ([f"joints/{j}/disturbance"] if j in MOTOR_NAMES else []),
            )
            for j in JOINT_NAMES
        ],
        "angles": [
            (f"{j} angle (rad)", [f"joints/{j}/command", f"joints/{j}/actual"]) for j in JOINT_NAMES
        ],
        "sliding mode": [],
    }
    if sliding:
        groups["sliding mode"] += [
            ("s", [f"joints/{m}/s" for m in MOTOR_NAMES]),
            ("epsilon", [f"joints/{m}/epsilon" for m in MOTOR_NAMES]),
        ]
    groups["sliding mode"].append(("loop closure (nm)", ["loop_closure"]))
    return groups


def run_blueprint(
    frame: Frame | None, corners: Corners, sliding: bool, program: bool = False
) -> rrb.Blueprint:
    """The run recording's blueprint (see the module docstring); a part program's run adds a
    "program" tab: its block log and the contour error."""
    groups = run_plots(sliding)

    def column(group: str, name: str | None = None) -> rrb.Vertical:
        return rrb.Vertical(*[plot(v, e, corners) for v, e in groups[group]], name=name or group)

    layout = rrb.Horizontal(
        _robot_view(frame),
        column("tracking error"),
        rrb.Tabs(
            column("torque"),
            column("angles"),
            column("sliding mode", "sliding mode" if sliding else "loop closure"),
            rrb.TextDocumentView(name="metrics", origin="/metrics"),
            *(
                [
                    rrb.Vertical(
                        rrb.TextLogView(name="program blocks", origin="/program"),
                        plot("contour error (µm)", ["tool_tip/contour_error"], corners),
                        name="program",
                    )
                ]
                if program
                else []
            ),
            active_tab=0,
        ),
        column_shares=[2, 1, 1],
        name="run",
    )
    return _with_panels(layout)


def torque_plots(
    plants: Sequence[str], variants: Sequence[str]
) -> list[list[tuple[tuple[str, list[str]], tuple[str, list[str]]]]]:
    """Per plant, per motor: (the torque plot, the residual plot), each (name, entities)."""
    return [
        [
            (
                (
                    f"{plant}: {motor} (N m)",
                    [f"torques/{plant}/{motor}/plant"]
                    + [f"torques/{plant}/{motor}/{v}" for v in variants],
                ),
                (
                    f"{plant}: {motor} analytic - plant (N m)",
                    [f"torques/{plant}/{motor}/residual/{v}" for v in variants],
                ),
            )
            for motor in MOTOR_NAMES
        ]
        for plant in plants
    ]


def torque_blueprint(
    plants: Sequence[str], variants: Sequence[str], frame: Frame | None, corners: Corners
) -> rrb.Blueprint:
    """The torque check's blueprint (see the module docstring)."""
    rows = [
        rrb.Horizontal(
            *[
                rrb.Vertical(plot(*torque, corners), plot(*residual, corners), row_shares=[2, 1])
                for torque, residual in by_motor
            ],
            name=plant,
        )
        for plant, by_motor in zip(plants, torque_plots(plants, variants), strict=True)
    ]
    layout = rrb.Horizontal(
        rrb.Vertical(*rows, name="driving torque"),
        rrb.Vertical(
            rrb.TextDocumentView(name="summary", origin="/torques/summary"),
            _robot_view(frame),
            row_shares=[3, 2],
        ),
        column_shares=[5, 2],
        name="torques",
    )
    return _with_panels(layout)


def compare_plots(runs: Sequence[str]) -> dict[str, list[tuple[str, list[str]]]]:
    """The comparison's plots: per column, (view name, one entity per run) per joint."""
    return {
        what: [
            (f"{j} {what} ({unit})", [f"runs/{r}/joints/{j}/{leaf}" for r in runs])
            for j in JOINT_NAMES
        ]
        for what, leaf, unit in (("error", "error", "mrad"), ("torque", "torque", "N m"))
    }


def compare_blueprint(runs: Sequence[str], corners: Corners) -> rrb.Blueprint:
    """The comparison's blueprint: per joint the runs' errors, and their torques."""
    columns = [
        rrb.Vertical(*[plot(v, e, corners) for v, e in views], name=what)
        for what, views in compare_plots(runs).items()
    ]
    return _with_panels(rrb.Horizontal(*columns, name="compare"))


def _with_panels(layout: rrb.Container) -> rrb.Blueprint:
    # The recordings list stays open: with several files open it is how one switches.
    return rrb.Blueprint(
        layout,
        rrb.BlueprintPanel(state="expanded"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )


_BUILDERS: dict[str, Callable[..., rrb.Blueprint]] = {
    "run": run_blueprint,
    "torques": torque_blueprint,
    "compare": compare_blueprint,
}


def _blueprint_chunks(kind: str, args: tuple[object, ...]) -> list[rr.chunk.Chunk]:
    """The chunks of the ``kind`` blueprint of ``args`` (built once per process).

    The SDK consumes a blueprint's in-memory storage when it sends it, so what is kept is
    the blueprint's chunks, read back from a blueprint file written once.
    """

    def make() -> list[rr.chunk.Chunk]:
        with tempfile.TemporaryDirectory(prefix="trimule-rbl-") as tmp:
            path = Path(tmp) / "trimule.rbl"
            _BUILDERS[kind](*args).save(APPLICATION_IDS[kind], path)
            reader = rr.chunk.RrdReader(path)
            return reader.stream(store=reader.blueprints()[0]).to_chunks()

    return prepared(("blueprint", kind, args), make)  # type: ignore[no-any-return]


def blueprint_stream(kind: str = "run") -> rr.RecordingStream:
    """A new blueprint stream of the kind's application (what ``rec.send_blueprint`` uses).

    Its SDK threads start in the background: create it well before :func:`send_blueprint`
    uses it, and its in-memory sink is attached without waiting for them.
    """
    return rr.RecordingStream._from_native(
        rr.bindings.new_blueprint(
            application_id=APPLICATION_IDS[kind],
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )


def send_blueprint(
    rec: rr.RecordingStream,
    kind: str,
    *args: object,
    stream: rr.RecordingStream | None = None,
) -> None:
    """Send the ``kind`` blueprint of ``args`` to ``rec``, active and default.

    ``args`` are the builder's (:func:`run_blueprint`, :func:`torque_blueprint`,
    :func:`compare_blueprint`), hashable. Its chunks are prepared once per process and
    streamed, with fresh chunk ids, into ``stream`` (a fresh :func:`blueprint_stream`, used
    once, by default), whose in-memory storage is then sent to ``rec``.
    """
    chunks = _blueprint_chunks(kind, args)
    stream = blueprint_stream(kind) if stream is None else stream
    storage = stream.memory_recording().storage
    stream.send_chunks(fresh(chunks))
    rr.bindings.send_blueprint(storage, True, True, recording=rec.to_native())
