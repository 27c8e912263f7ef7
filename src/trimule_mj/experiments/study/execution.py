"""Running a study: one point per closed-loop run, stored as it arrives, resumable."""

from __future__ import annotations

import copy
import json
import os
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trimule_mj.errors import InputError, TriMuleError
from trimule_mj.experiments.runner import (
    RUN_LOCK,
    describe_failure,
    process_gains,
    process_robot,
    process_s_path,
    run_tasks,
)
from trimule_mj.experiments.study.columns import METRIC_SKIP
from trimule_mj.experiments.study.points import expand_points
from trimule_mj.experiments.study.report import write_outputs
from trimule_mj.experiments.study.spec import (
    StudySpec,
    canonical_json,
    load_study,
    resolve_spec_path,
)
from trimule_mj.experiments.study.uncertainty import PLANT_MODEL_KINDS
from trimule_mj.outputs import (
    atomic_write_text,
    check_out_path,
    json_text,
    make_parents,
    output_lock,
    remove_empty,
)
from trimule_mj.parameters import perturb
from trimule_mj.plant.robot import Robot
from trimule_mj.signals import signals_raise
from trimule_mj.sim.metrics import METRIC
from trimule_mj.tomlfile import TomlReader, is_int

FORMAT_VERSION = 1
"""Version of the study directory layout (``study.json``)."""

# ----------------------------------------------------------------------------- one point


def _user_law(spec: str) -> Any:
    """A fresh instance of the user law ``spec`` ("ABSOLUTE/FILE.py:NAME") for one point."""
    from trimule_mj.control.user import load_user_law

    return load_user_law(spec)


def load_laws(spec: StudySpec) -> None:
    """Load each user law of ``spec`` once, in this process, before any point runs: parsing
    the spec runs no user code, so this is where a law that does not import, a NAME its file
    does not define, or a class that fails to build stops the study (exit 2, nothing run).

    Raises:
        InputError: ``SPEC: law = 'FILE.py:NAME': cannot be loaded: <the reason>``.
    """
    r = TomlReader(spec.source)
    for item, resolved in spec.laws.items():
        try:
            _user_law(resolved)
        except InputError as exc:
            raise r.fail("law", item, f"cannot be loaded: {exc}") from None


def point_columns(point: Mapping[str, Any]) -> dict[str, Any]:
    """The point's parameters as flat table columns."""
    row: dict[str, Any] = {
        "id": point["id"],
        "controller": point["controller"],
        "disturbance": point["disturbance"],
        "seed": point["seed"],
        "sample": point["sample"],
        "variant": point["variant"],
        "plant": point.get("plant", "nominal"),
        "drive": point.get("drive", "ideal"),
        "gain_set": point_gain_set(point),
        "duration_s": point["duration_s"],
        "settle_s": float(point.get("settle_s", 0.0)),
    }
    row.update(point["uncertainty"])
    row["gains"] = canonical_json(point["gains"])
    return row


def point_gain_set(point: Mapping[str, Any]) -> str:
    """The bundled gain set a point's built-in law runs with: the spec's ``gain_set``, or
    that of the point's drive (:func:`~trimule_mj.control.gains.gain_set_of`)."""
    from trimule_mj.control.gains import gain_set_of

    given = point.get("gain_set", "drive")
    return gain_set_of(point.get("drive", "ideal")) if given == "drive" else given


def flatten_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """metrics.json as flat columns: a declared list gets its entries' suffixes (motor and
    screw lists .1 .2 .3, wrist lists .C .A; :data:`trimule_mj.sim.metrics.OVER_SUFFIXES`),
    tables (``mujoco_warnings``) their keys."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if key in METRIC_SKIP:
            continue
        if isinstance(value, list | tuple):
            declared = key in METRIC and METRIC[key].over
            names = METRIC[key].columns if declared else [f"{key}.{i}" for i in range(len(value))]
            for name, v in zip(names, value, strict=False):
                out[name] = float(v)
        elif isinstance(value, Mapping):  # mujoco_warnings: one column per warning
            for name, v in value.items():
                out[f"{key}.{name}"] = float(v)
        else:
            out[key] = value
    return out


def damped_robot(robot: Robot, damping: float) -> Robot:
    """``robot`` with ``damping`` (N m s/rad) of unmodelled viscous damping on each active
    motor, on a copy of its model; the params, hence the law's model, stay nominal.

    Applied as dis2 applies its motor damping: c s^2 (N s/m) on each slide, s = 2 pi / p.
    """
    model = copy.copy(robot.model)
    model.dof_damping[robot.actuated_dof[:3]] += damping * robot.params.screw_ratio**2
    return Robot(model, robot.params)


def run_point(point: Mapping[str, Any]) -> dict[str, Any]:
    """Run one point (a pure function of it) and return its table row.

    The plant is built from the nominal parameters perturbed by the point's uncertainty; the
    controller keeps the nominal model. The row holds :func:`point_columns`, ``status``
    ("ok" or "failed"), ``error`` (the message, "" when ok), ``undefined`` (the metrics the
    run leaves undefined and why, :func:`undefined_text`) and, when ok, every metric of
    metrics.json (:func:`flatten_metrics`; an undefined one is absent, never 0). A
    TriMuleError (a divergence, SimulationError; a rejected input, InputError) is caught and
    recorded; anything else propagates.
    """
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    row = point_columns(point)
    row["status"], row["error"], row["undefined"] = "ok", "", ""
    with RUN_LOCK:
        robot = process_robot()
        try:
            plant = perturb(robot.params, point["uncertainty"], skip=PLANT_MODEL_KINDS)
            gains = None
            if "law" not in point:
                gains = process_gains(point["controller"], point_gain_set(point))
                gains = gains.with_active(**point["gains"]) if point["gains"] else gains
            law = _user_law(point["law"]) if "law" in point else None
            from trimule_mj.model.identified import model_fields

            spec = RunSpec(
                point["controller"],
                point["disturbance"],
                int(point["seed"]),
                point["variant"],
                float(point["duration_s"]),
                gains,
                name=f"point {point['id']}",
                law=law,
                plant=point.get("plant", "nominal"),
                settle=float(point.get("settle_s", 0.0)),
                drive=load_drive(point.get("drive", "ideal")),
                **model_fields(point.get("model"), bool(point.get("friction_ff", False))),  # type: ignore[arg-type]
            )
            if "motor_damping" in point["uncertainty"]:
                robot = damped_robot(robot, float(point["uncertainty"]["motor_damping"]))
            result = run_closed_loop(
                robot, process_s_path(), spec, plant_params=plant, progress=False
            )
        except TriMuleError as exc:
            row["status"], row["error"] = "failed", f"{type(exc).__name__}: {exc}"
            return row
    row.update(flatten_metrics(result.metrics))
    row["undefined"] = undefined_text(result.metrics)
    return row


def undefined_text(metrics: Mapping[str, Any]) -> str:
    """The ``undefined`` column of a row: each metric the run leaves undefined (absent from
    the row, an empty cell of the table) with its reason, ``name: reason; ...``; "" if none."""
    return "; ".join(f"{name}: {why}" for name, why in metrics.get("undefined", {}).items())


# ----------------------------------------------------------------------------- the study


@dataclass
class StudyOutcome:
    """What :func:`execute_study` did."""

    table: Path
    points: int
    ok: int
    failed: int
    ran: int
    skipped: int
    unfinished: int
    """Points without a stored result (a worker error, not the run): re-run to retry them."""
    first_error: str = ""
    """The first failed point's id and message, in point order ("" if none failed)."""


def _prepare_out_dir(spec: StudySpec, out: Path, spec_text: str) -> None:
    """Bind ``out`` to the spec (study.json), or refuse a directory that holds another one."""
    meta_path = out / "study.json"
    if meta_path.is_file():
        try:
            meta = json.loads(meta_path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{meta_path}: unreadable study record: {exc}") from None
        if meta.get("spec_hash") != spec.hash():
            raise InputError(
                f"{out} holds study {meta.get('name')!r} with spec hash "
                f"{meta.get('spec_hash')!r}, not {spec.name!r} with spec hash {spec.hash()!r} "
                f"({spec.source}); choose another output directory or delete it"
            )
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError(
            f"{out} exists and is not a study directory (no study.json); "
            f"choose another output directory"
        )
    (out / "points").mkdir(parents=True, exist_ok=True)
    if not meta_path.is_file():
        meta = {
            "format": FORMAT_VERSION,
            "name": spec.name,
            "spec_hash": spec.hash(),
            "n_points": spec.n_points,
            "spec": spec.canonical(),
        }
        atomic_write_text(out / "spec.toml", spec_text)
        atomic_write_text(meta_path, json_text(meta))


def _load_finished(out: Path, points: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Stored rows of this study's points (a missing or unreadable file is not finished)."""
    rows = {}
    for p in points:
        path = out / "points" / f"{p['id']}.json"
        try:
            stored = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(stored, dict) and stored.get("point") == p and "row" in stored:
            rows[p["id"]] = stored["row"]
    return rows


def _store(out: Path, point: Mapping[str, Any], row: Mapping[str, Any]) -> None:
    atomic_write_text(
        out / "points" / f"{point['id']}.json", json_text({"point": dict(point), "row": dict(row)})
    )


def with_model(
    spec: StudySpec, model: str | os.PathLike[str] | None, friction_ff: bool
) -> StudySpec:
    """``spec`` with its laws on an identified model (``trimule study --model FILE
    [--friction-ff]``); the file is checked now.

    Raises:
        InputError: a bad model file, or feedforward without a model.
    """
    from dataclasses import replace

    from trimule_mj.model.identified import load_identified

    path = spec.model if model is None else str(Path(model).resolve())
    if not path:
        raise InputError("--friction-ff needs an identified model (--model FILE)")
    load_identified(path)
    return replace(spec, model=path, friction_ff=friction_ff or spec.friction_ff)


def execute_study(
    spec_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    model: str | os.PathLike[str] | None = None,
    friction_ff: bool = False,
) -> StudyOutcome:
    """Run the points of a study not yet finished in ``out_dir``, then assemble its outputs.

    Args:
        spec_path: the spec (a path, or the name of a bundled study).
        out_dir: the study directory (created; must be empty or hold this same spec).
        scheduler: address of a running Dask scheduler; None runs local worker processes.
        workers: local worker processes (default: one per CPU).
        progress: show a tqdm bar (done, failed) on stderr.
        model, friction_ff: an identified model file for the laws and its friction
            feedforward, in place of the spec's ``model`` and ``friction_ff`` (None: the
            spec's); the study is then another study (its hash).

    Raises:
        InputError: a bad spec or option, a user law that cannot be loaded
            (:func:`load_laws`), or a directory holding another spec (nothing runs).
        TriMuleError: the cluster could not be started or reached.
    """
    spec = load_study(spec_path)
    if model is not None or friction_ff:
        spec = with_model(spec, model, friction_ff)
    if workers is not None and (not is_int(workers) or workers <= 0):
        raise InputError(f"workers = {workers!r}: must be a positive integer")
    if workers is not None and scheduler:
        raise InputError(
            f"workers = {workers!r} sizes the local cluster only; it cannot be "
            f"used with scheduler = {scheduler!r}"
        )
    out = check_out_path(out_dir, "--out")
    load_laws(spec)  # the user's code runs here first, before any folder is made
    spec_text = resolve_spec_path(spec_path).read_bytes().decode("utf-8")  # checked by load_study
    points = expand_points(spec)
    created = make_parents(out.parent, "--out", out)
    began = False
    try:
        with output_lock(out), signals_raise():
            # Only a folder missing or empty before this run may be undone on a failure.
            began = not os.path.lexists(out) or (out.is_dir() and not any(out.iterdir()))
            outcome, wall = _execute(spec, out, spec_text, points, scheduler, workers, progress)
            summary = {
                "name": spec.name,
                "spec_hash": spec.hash(),
                "points": outcome.points,
                "ok": outcome.ok,
                "failed": outcome.failed,
                "ran": outcome.ran,
                "skipped": outcome.skipped,
                "unfinished": outcome.unfinished,
                "wall_time_s": wall,
                "table": outcome.table.name,
            }
            atomic_write_text(out / "summary.json", json_text(summary))
    except BaseException:
        if began and not any((out / "points").glob("*.json")):
            _unmake(out)
        remove_empty(created)
        raise
    return outcome


def _unmake(out: Path) -> None:
    """Undo a study folder that this run began and nothing finished in: the folder was missing
    or empty before (:func:`_prepare_out_dir` refuses anything else)."""
    if not out.is_dir():
        return
    for entry in out.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
    try:
        out.rmdir()
    except OSError:
        pass


def _execute(
    spec: StudySpec,
    out: Path,
    spec_text: str,
    points: Sequence[dict[str, Any]],
    scheduler: str | None,
    workers: int | None,
    progress: bool,
) -> tuple[StudyOutcome, float]:
    """Bind ``out``, run the missing points and write the table; returns it and the wall time."""
    _prepare_out_dir(spec, out, spec_text)
    finished = _load_finished(out, points)
    todo = [p for p in points if p["id"] not in finished]
    transient: dict[str, dict[str, Any]] = {}
    wall0 = time.perf_counter()
    failed_before = sum(r.get("status") != "ok" for r in finished.values())
    if todo:
        transient = _run_points(
            todo, out, spec, scheduler, workers, progress, len(finished), failed_before
        )
    rows = {**_load_finished(out, points)}
    for pid, row in transient.items():
        rows.setdefault(pid, row)
    ordered = [rows[p["id"]] for p in sorted(points, key=lambda p: p["id"]) if p["id"] in rows]
    table = write_outputs(out, spec, ordered)
    n_failed = sum(r["status"] != "ok" for r in ordered)
    failures = [r for r in ordered if r["status"] != "ok"]
    outcome = StudyOutcome(
        table=table,
        points=len(points),
        ok=len(ordered) - n_failed,
        failed=n_failed,
        ran=len(todo) - len(transient),
        skipped=len(finished),
        unfinished=len(transient),
        first_error=f"{failures[0]['id']}: {failures[0]['error']}" if failures else "",
    )
    return outcome, time.perf_counter() - wall0


def run_study(
    spec_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> Path:
    """Run a study (see :func:`execute_study`); returns the path of ``results.parquet``."""
    return execute_study(spec_path, out_dir, scheduler, workers, progress).table


def _run_points(
    todo: Sequence[dict[str, Any]],
    out: Path,
    spec: StudySpec,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
    done_before: int,
    failed_before: int,
) -> dict[str, dict[str, Any]]:
    """Run ``todo`` (:func:`trimule_mj.experiments.runner.run_tasks`), store each row as it
    arrives; returns rows of points that had a worker error (not stored, so a re-run retries
    them)."""
    from tqdm import tqdm

    transient: dict[str, dict[str, Any]] = {}
    failed = failed_before
    bar = tqdm(
        total=spec.n_points,
        initial=done_before,
        desc=spec.name,
        unit="point",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )
    bar.set_postfix(failed=failed)
    try:
        keys = [f"trimule-point-{p['id']}" for p in todo]
        for outcome in run_tasks(run_point, todo, workers=workers, scheduler=scheduler, keys=keys):
            point = todo[outcome.index]
            if outcome.error is not None:  # a worker died or a bug: not the run's own failure
                row = point_columns(point)
                row["status"], row["undefined"] = "failed", ""
                row["error"] = (
                    f"worker error, not stored (re-run to retry): {describe_failure(outcome.error)}"
                )
                transient[point["id"]] = row
            else:
                assert outcome.value is not None
                row = outcome.value
                _store(out, point, row)
            failed += row["status"] != "ok"
            bar.update(1)
            bar.set_postfix(failed=failed)
    finally:
        bar.close()
    return transient
