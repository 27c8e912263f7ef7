"""What the measurements share: the measured run, a best-of-N timer, the progress bar."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import trimule_mj
from trimule_mj.sim.closed_loop import RunSpec

BENCH_SPEC = RunSpec("msmc", "dis1", 0, name="bench")
"""The measured run (its duration set by the mode): dis1 puts no force on the tool."""


def bench_spec(duration: float) -> RunSpec:
    """:data:`BENCH_SPEC` for ``duration`` s of simulated time."""
    return RunSpec(
        BENCH_SPEC.controller,
        BENCH_SPEC.disturbance,
        BENCH_SPEC.seed,
        duration=duration,
        name=BENCH_SPEC.name,
    )


class BenchProgress:
    """A tqdm bar on stderr over the benchmark's steps (a run, a repeat, a study point...),
    naming the measurement under way; its updates fall between the timed sections (but for
    the study's, one a point: microseconds against a run's tenths of a second).

    The steps differ in cost (``trimule reproduce`` alone is one step), so the bar shows the
    steps done and the elapsed time, not tqdm's estimate of the time left."""

    def __init__(self, total: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            desc="trimule bench",
            unit="step",
            file=sys.stderr,
            disable=not enabled,
            bar_format="{desc}: {n}/{total} steps |{bar}| {elapsed} elapsed{postfix}",
        )

    def start(self, what: str) -> None:
        """Name the measurement under way (shown at once)."""
        self.bar.set_postfix_str(what)

    def step(self) -> None:
        """One step done."""
        self.bar.update(1)

    def refresh(self) -> None:
        """Redraw (the elapsed time) during a long step."""
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def best_of(fn: Callable[[], object], repeats: int) -> float:
    """The least wall time (s) of ``repeats`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def physics_steps(robot: trimule_mj.Robot, duration: float) -> int:
    """The physics steps of ``duration`` s of simulated time on the ideal drive's plant."""
    return int(round(duration / robot.model.opt.timestep))
