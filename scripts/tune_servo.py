"""Search every law's servo gain set under the acceptance limits, then for RMSE (docs/tuning.md,
section 5).

Demonstrates how controllers/servo/ was chosen. For every law of the registry, on the bundled
servo drive: each point of a grid over the bandwidth of its linear part (C = k, the PID's and
computed torque's poles; SERVO_BANDWIDTH, the largest the PID's gain margin allows, and lower)
and over its switching parameters (GRIDS; a law without one is searched over the bandwidth
alone) runs the first HORIZON_S seconds of the S path on a tuning seed (100, not the report's
0):

1. under dis0, judged by every acceptance limit (trimule_mj.sim.acceptance: no self-excited
   vibration, torque within rating);
2. the points accepted under dis0 also under dis1 and dis2, judged by the torque limits;
3. among the points accepted in all three, in order of their worst RMSE over the three cases
   (rmse_rad_all, rad), the first with a 2x gain margin (its switching gain doubled keeps the
   runs bounded and at most doubles that worst RMSE; docs/tuning.md section 2) whose whole
   16 s path on the tuning seed is accepted under all three cases is chosen.

A law with no point accepted is reported as unable, with the point nearest the limits (the
smallest worst ratio of a limited metric to its bound under dis0). Prints one line per run and
per law the chosen point; ``--workers`` (default 2) runs in parallel processes.

    .venv/bin/python scripts/tune_servo.py [--law smc --law st_smc ...] [--workers 2]
"""

from __future__ import annotations

import argparse
import itertools
import time
import tomllib
from collections.abc import Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

import trimule_mj as tm
from trimule_mj.control.design import SERVO_BANDWIDTH, design_inputs, gain_file_text
from trimule_mj.control.gains import GainSet, parse_gains
from trimule_mj.control.registry import law_class, searched_laws
from trimule_mj.errors import SimulationError
from trimule_mj.names import PAPER_DISTURBANCES
from trimule_mj.plant.drive import load_drive
from trimule_mj.sim.acceptance import acceptance, acceptance_limits
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

TUNING_SEED = 100
HORIZON_S = 4.0
"""The search's runs (s of the S path): past its first arc and the 0.5 s the vibration metrics
leave out; a limit cycle through the axial modes (hundreds of Hz) shows in the first second.
The chosen point is then checked over the whole path."""
GAIN_MARGIN = 2.0
CASES = PAPER_DISTURBANCES
BANDWIDTHS = tuple(SERVO_BANDWIDTH / np.sqrt(2.0) ** i for i in range(4))
"""The linear part's bandwidths (rad/s): SERVO_BANDWIDTH and three steps of sqrt(2) below it
(35, 24.7, 17.5, 12.4), where an axial-mode limit cycle would be cured by a lower loop gain."""

Point = dict[str, float]

GRIDS: dict[str, dict[str, list[float]]] = {
    "smc": {"epsilon": [15.625 * 2**i for i in range(9)]},
    "msmc": {"h": [390.625 * 2**i for i in range(7)], "delta": [0.03, 0.1, 0.3]},
    "bl_smc": {
        "epsilon": [125.0 * 2**i for i in range(6)],
        "phi": [10.0, 30.0, 100.0, 300.0, 1000.0],
    },
    "st_smc": {"k1": [3.90625 * 2**i for i in range(7)], "k2": [1e2, 3e2, 1e3, 3e3, 1e4]},
}
"""Per law its switching parameters' grid, the first key the switching gain (doubling along
it, so that a point's margin test is the next point up); each up to the previous servo
search's choice (docs/tuning.md section 4) and down until the ripple is gone. A registry law
without an entry is searched over the bandwidth alone."""


def candidate_gains(law: str, bandwidth: float, point: Mapping[str, float]) -> GainSet:
    """``law``'s servo gains designed at ``bandwidth`` (rad/s; the wrist's PID at the servo
    set's own) with its switching parameters set to ``point`` (the same on the three motors)."""
    robot = tm.load_robot()
    text = gain_file_text(law_class(law), robot, design_inputs(robot, "servo", bandwidth))
    gains = parse_gains(tomllib.loads(text), f"{law} at {bandwidth:.3g} rad/s {dict(point)}")
    return gains.with_active(**{k: [v] * 3 for k, v in point.items()}) if point else gains


def run(job: tuple[str, float, tuple[tuple[str, float], ...], str, float | None]) -> Any:
    """One run of a search point: (law, bandwidth, point, case, duration) -> its metrics, or
    None if it diverged."""
    law, w, point, case, duration = job
    spec = RunSpec(
        law,
        case,
        TUNING_SEED,
        duration=duration,
        gains=candidate_gains(law, w, dict(point)),
        drive=load_drive("servo"),
    )
    try:
        return run_closed_loop(tm.load_robot(), tm.s_path(), spec).metrics
    except SimulationError:
        return None


def nearness(m: Mapping[str, Any] | None) -> float:
    """The worst ratio of a limited metric to its bound under a dis0 run (1 or less: within
    every limit; inf: diverged)."""
    if m is None:
        return float("inf")
    return max(lim.value(m) / lim.bound for lim in acceptance_limits())


class Search:
    """The runs of one law's search, each run once (cached), in parallel batches."""

    def __init__(self, law: str, pool: ProcessPoolExecutor) -> None:
        self.law, self.pool = law, pool
        self.grid = GRIDS.get(law, {})
        self.results: dict[tuple[Any, ...], Any] = {}

    def points(self) -> list[tuple[float, tuple[tuple[str, float], ...]]]:
        """Every (bandwidth, point) of the law's grid."""
        values = list(itertools.product(*self.grid.values()))
        return [(w, tuple(zip(self.grid, v, strict=True))) for w in BANDWIDTHS for v in values]

    def metrics(
        self, keys: Iterable[tuple[float, tuple[tuple[str, float], ...], str, float | None]]
    ) -> list[Any]:
        """The runs' metrics (None: diverged) for (bandwidth, point, case, duration) keys."""
        keys = list(keys)
        todo = [k for k in dict.fromkeys(keys) if k not in self.results]
        jobs = [(self.law, *k) for k in todo]
        for k, m in zip(todo, self.pool.map(run, jobs), strict=True):
            self.results[k] = m
            self.report(k, m)
        return [self.results[k] for k in keys]

    def report(self, key: tuple[Any, ...], m: Mapping[str, Any] | None) -> None:
        w, point, case, duration = key
        where = f"{self.law} w={w:.3g} {dict(point)} {case} {duration or 16:g}s"
        if m is None:
            print(f"{where}: diverged", flush=True)
            return
        ok, failures = acceptance(m)
        print(
            f"{where}: rmse_rad_all {m['rmse_rad_all']:.5f} rad, screw ripple "
            f"{max(m['screw_ripple_N']):.4g} N, tip vibration {m['tip_vibration_um']:.3g} um, "
            f"RMS/rated {max(m['torque_rms_ratio']):.3f}: "
            + ("accepted" if ok else "; ".join(failures)),
            flush=True,
        )

    def worst(self, w: float, point: tuple[tuple[str, float], ...], duration: float | None) -> Any:
        """(all three cases accepted, worst rmse_rad_all over them; inf if one diverged)."""
        ms = self.metrics((w, point, c, duration) for c in CASES)
        if any(m is None for m in ms):
            return False, float("inf")
        return all(acceptance(m)[0] for m in ms), max(m["rmse_rad_all"] for m in ms)

    def doubled(self, point: tuple[tuple[str, float], ...]) -> tuple[tuple[str, float], ...] | None:
        """The point with its switching gain doubled, if on the grid (None: at its top)."""
        (key, value), rest = point[0], point[1:]
        gains = self.grid[key]
        i = gains.index(value)
        return ((key, gains[i + 1]), *rest) if i + 1 < len(gains) else None

    def choose(self) -> str:
        """Search the law; the line that says what it chose."""
        points = self.points()
        quiet = self.metrics((w, p, "dis0", HORIZON_S) for w, p in points)
        accepted = [wp for wp, m in zip(points, quiet, strict=True) if m and acceptance(m)[0]]
        scored = []
        for w, p in accepted:
            ok, worst = self.worst(w, p, HORIZON_S)
            if ok:
                scored.append((worst, w, p))
        for worst, w, p in sorted(scored):
            if self.grid:
                up = self.doubled(p)
                if up is None or not self.worst(w, up, HORIZON_S)[1] <= GAIN_MARGIN * worst:
                    continue
            ok, whole = self.worst(w, p, None)
            if ok:
                return (
                    f"chosen {self.law}: w={w:.4g} {dict(p)} (worst rmse_rad_all "
                    f"{worst:.5f} rad over {HORIZON_S:g} s, {whole:.5f} rad over the path; "
                    f"{len(accepted)} of {len(points)} points accepted under dis0)"
                )
        near = min(range(len(points)), key=lambda i: nearness(quiet[i]))
        w, p = points[near]
        return (
            f"unable {self.law}: no point accepted over the path and with the margin "
            f"({len(accepted)} of {len(points)} accepted under dis0 over {HORIZON_S:g} s); "
            f"nearest w={w:.4g} {dict(p)} at {nearness(quiet[near]):.3g}x its worst bound"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--law", action="append", choices=list(searched_laws()), help="only this law (repeatable)"
    )
    parser.add_argument("--workers", type=int, default=2, help="parallel processes (2)")
    args = parser.parse_args()
    start = time.perf_counter()
    lines = []
    with ProcessPoolExecutor(args.workers) as pool:
        for law in args.law or list(searched_laws()):
            lines.append(Search(law, pool).choose())
            print(lines[-1], flush=True)
    print(f"search done in {time.perf_counter() - start:.0f} s on {args.workers} workers")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
