"""The main job's floor: what MuJoCo's own stepping of its runs costs, measured in the same job.

A run's floor is MuJoCo stepping the run's own plant along the run's own torques (each tick's
torque held over its physics steps, ``mujoco.rollout``: :func:`~trimule_mj.experiments.bench.
floor.floor_replay`). Replaying every run would double the job, so the floor is measured once
per plant (plant and drive) on the longest seed-0 run of that plant without a tool force, as
seconds per control tick, and each run's floor is its ticks times its plant's figure (a
rollout's cost per step varies with the state by a few per cent, the solver's iterations). The
torque checks step nothing: they count at their own measured time. The job's floor is the sum
over its jobs divided by the workers; :func:`job_floor` also splits it by section
(:func:`section_of`), the budget docs/design.md quotes.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

from trimule_mj.experiments.jobs import Job, JobOutcome, job_reference
from trimule_mj.plant.drive import drive_label
from trimule_mj.sim.closed_loop import CONTROL_DT


def section_of(job: Job) -> str:
    """The main job's section a job belongs to, for the budget: the torque checks, the drive
    ablation, the part program, or the S-path runs by drive, plant and start."""
    if job.kind == "torques":
        return "torque checks"
    if job.kind == "ablation":
        return "drive ablation"
    if job.program:
        return f"part program {job.program} ({job.drive} drive)"
    start = ", settled" if job.settle else ""
    return f"S path, {job.drive_name} drive, {job.plant} plant{start}"


def _ticks(job: Job, outcome: JobOutcome) -> int:
    """Control ticks a run stepped: its settled hold and its motion."""
    return int(round((outcome.metrics["sim_time_s"] + job.settle) / CONTROL_DT))


def _plant_costs(
    jobs: Sequence[Job], outcomes: Mapping[tuple[str, int], JobOutcome]
) -> dict[tuple[str, str], float]:
    """Seconds of ``mujoco.rollout`` per control tick for each (plant, drive) of the runs,
    replaying that plant's longest seed-0 run without a tool force."""
    from trimule_mj.experiments.bench.floor import floor_replay
    from trimule_mj.experiments.runner import process_robot

    chosen: dict[tuple[str, str], tuple[int, Job, JobOutcome]] = {}
    for job in jobs:
        outcome = outcomes[(job.name, job.seed)]
        if job.kind == "torques" or not outcome.traces or job.disturbance == "cut":
            continue
        key, n = (job.plant, job.drive), len(outcome.traces["t"])
        if key not in chosen or n > chosen[key][0]:
            chosen[key] = (n, job, outcome)
    costs = {}
    for key, (n, job, outcome) in chosen.items():
        replay, _ = floor_replay(
            process_robot(), job_reference(job), outcome.result.spec, outcome.traces
        )
        t0 = time.perf_counter()
        replay()
        costs[key] = (time.perf_counter() - t0) / n
    return costs


def job_floor(
    jobs: Sequence[Job], outcomes: Mapping[tuple[str, int], JobOutcome], workers: int
) -> dict[str, Any]:
    """The job's floor (s) on ``workers`` workers, its plants' cost per tick (us), each
    section's floor (s, on one worker) beside its jobs' summed wall time (s), and how long
    measuring it took (s, which the job's ratio to its floor leaves out).

    Raises:
        KeyError: a run whose plant has no run to measure it on (every plant has a seed-0 run
            in the main job's plan).
    """
    start = time.perf_counter()
    costs = _plant_costs(jobs, outcomes)
    sections: dict[str, dict[str, float]] = {}
    for job in jobs:
        outcome = outcomes[(job.name, job.seed)]
        if job.kind != "torques":
            floor = _ticks(job, outcome) * costs[(job.plant, job.drive)]
        else:
            floor = outcome.wall_time_s
        entry = sections.setdefault(section_of(job), {"jobs": 0, "floor_s": 0.0, "wall_s": 0.0})
        entry["jobs"] += 1
        entry["floor_s"] += floor
        entry["wall_s"] += outcome.wall_time_s
    total = sum(s["floor_s"] for s in sections.values())
    return {
        "workers": workers,
        "floor_s": total / workers,
        "us_per_tick": {
            f"{p} plant, {drive_label(d)} drive": 1e6 * c for (p, d), c in costs.items()
        },
        "sections": sections,
        "measured_in_s": time.perf_counter() - start,
    }
