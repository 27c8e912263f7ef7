"""The inputs of ``trimule reproduce``, validated before any run starts: the gain files of
both gain sets, the drive, the seed counts and every run's spec (:class:`Plan`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from trimule_mj.control import GainSet, bundled_gains, bundled_gains_path, load_gains
from trimule_mj.errors import InputError
from trimule_mj.experiments.case_study import (
    QUICK_SEEDS,
    QUICK_SERVO_SEEDS,
    SEEDS,
    SERVO_SEEDS,
    VARIANT,
    commissioned_label,
)
from trimule_mj.experiments.jobs import Job, drive_label, job_list
from trimule_mj.names import LAWS
from trimule_mj.plant.drive import ServoDrive


def gain_files(
    gains_dir: str | os.PathLike[str] | None, gain_set: str = "ideal"
) -> dict[str, Path]:
    """The gain file of each law (:data:`trimule_mj.names.LAWS`) in ``gain_set``: the bundled
    one unless ``gains_dir`` holds ``<law>.toml`` (``<gain_set>/<law>.toml`` for a set other
    than the ideal drive's).

    Raises:
        InputError: ``gains_dir`` is not a directory or holds none of the laws' files.
    """
    paths = {c: bundled_gains_path(c, gain_set) for c in LAWS}
    if gains_dir is None:
        return paths
    folder = Path(gains_dir)
    if not folder.is_dir():
        raise InputError(f"--gains-dir {folder}: not a directory")
    folder = folder if gain_set == "ideal" else folder / gain_set
    found = {c: folder / f"{c}.toml" for c in LAWS if (folder / f"{c}.toml").is_file()}
    if not found and gain_set == "ideal":
        raise InputError(
            f"--gains-dir {folder}: holds none of " + ", ".join(f"{c}.toml" for c in LAWS)
        )
    paths.update(found)
    return paths


def validate_inputs(
    gain_paths: Mapping[str, Mapping[str, Path]], jobs: Sequence[Job]
) -> dict[str, dict[str, GainSet]]:
    """Load every gain file of every gain set and drive file, and check every run's spec,
    before any work starts. Returns {gain set: {law: gains}}."""
    from trimule_mj.control.gains import gain_set_of
    from trimule_mj.path.motion import s_path
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, validate_spec

    gains = {
        name: {
            c: load_gains(p, c) if p.is_file() else bundled_gains(c, name) for c, p in paths.items()
        }
        for name, paths in gain_paths.items()
    }
    drives = {j.drive: load_drive(j.drive) for j in jobs if j.kind != "torques"}
    trajectory = s_path()
    for job in jobs:
        if job.kind != "torques":
            drive = drives[job.drive]
            validate_spec(
                RunSpec(
                    job.controller,
                    job.disturbance,
                    job.seed,
                    VARIANT,
                    job.duration,
                    gains[gain_set_of(drive)][job.controller],
                    plant=job.plant,
                    settle=job.settle,
                    drive=drive,
                ),
                trajectory,
            )
    return gains


@dataclass(frozen=True)
class Plan:
    """A reproduction's validated inputs: everything is checked before any run starts."""

    out: Path
    quick: bool
    workers: int
    seeds: int
    servo_seeds: int
    drive: ServoDrive | None
    drives: tuple[str, ...]
    gain_paths: dict[str, dict[str, Path]]
    jobs: list[Job]
    gains: dict[str, dict[str, GainSet]]
    model: str = ""
    identified: Path | None = None

    @property
    def labels(self) -> list[str]:
        """The drives as the report and the run names name them (:func:`drive_label`), the
        commissioned servo drive last (:func:`commissioned_label`) when there is a model."""
        labels = [drive_label(d) for d in self.drives]
        return labels + [commissioned_label(x) for x in labels[1:] if self.model]


def plan_reproduction(
    out_dir: str | os.PathLike[str],
    quick: bool,
    jobs: int | None,
    gains_dir: str | os.PathLike[str] | None,
    seeds: int | None,
    drive: str,
    servo_seeds: int | None,
    model: str | os.PathLike[str] | None = None,
) -> Plan:
    """Check the output folder, counts, drive and gain files and every run's spec
    (:func:`reproduce`'s arguments); raises InputError before any work is done.

    With a servo drive the servo cases run once more commissioned: on ``model`` (an
    identified model file, checked here), or, if None, on what :func:`commission`
    identifies on that drive now (its folder is ``Plan.identified``)."""
    from trimule_mj.outputs import check_out_dir
    from trimule_mj.plant.drive import load_drive

    out = check_out_dir(out_dir, "reproduce")
    workers = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if workers < 1:
        raise InputError(f"--jobs must be at least 1, got {workers}")
    n_seeds = (QUICK_SEEDS if quick else SEEDS) if seeds is None else int(seeds)
    if n_seeds < 1:
        raise InputError(f"--seeds must be at least 1, got {n_seeds}")
    n_servo = (QUICK_SERVO_SEEDS if quick else SERVO_SEEDS) if servo_seeds is None else servo_seeds
    if n_servo < 1:
        raise InputError(f"--servo-seeds must be at least 1, got {n_servo}")
    servo = load_drive(drive)  # a bad drive file stops here, before any run
    drives = ("ideal",) if servo is None else ("ideal", drive)
    if model is not None and servo is None:
        raise InputError("--model commissions the servo drive; with --drive ideal there is none")
    gain_paths = {name: gain_files(gains_dir, name) for name in ("ideal", "servo")}
    identified = None
    if model is not None:
        from trimule_mj.model.identified import load_identified

        model_file = load_identified(model).source
    elif servo is not None:
        identified = commission(servo)
        model_file = str(identified / "identified.toml")
    else:
        model_file = ""
    job_defs = job_list(gain_paths, quick, n_seeds, n_servo, drives, model_file)
    gains = validate_inputs(gain_paths, job_defs)
    return Plan(
        out,
        quick,
        workers,
        n_seeds,
        n_servo,
        servo,
        drives,
        gain_paths,
        job_defs,
        gains,
        model_file,
        identified,
    )


def commission(servo: ServoDrive) -> Path:
    """Identify the nominal plant on ``servo`` (``trimule identify``'s run, seed 0) into a new
    temporary folder: identified.toml, report.md and friction.png (the caller removes it)."""
    import tempfile

    from trimule_mj.experiments.identify import identify
    from trimule_mj.experiments.identify_outputs import write_identification

    folder = Path(tempfile.mkdtemp(prefix="trimule-commission-"))
    write_identification(identify(drive=servo), folder)
    return folder
