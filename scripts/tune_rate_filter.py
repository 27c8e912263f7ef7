"""Search the servo drive's rate filter and the bandwidth it allows, at the bundled step
(docs/tuning.md, section 7).

The drive's velocity estimate is the difference of the encoder counts over a tick, low-passed
by a first-order filter of cut-off ``velocity_filter_hz`` (drives/servo.toml, [encoder]). The
filter trades the counts' noise, which the laws' derivative action amplifies, against its lag,
which erodes the phase margin. For each cut-off of FILTERS_HZ (0: the plain difference) on the
bundled servo drive as it is (62.5 us, 16 physics steps a tick), and each bandwidth of
BANDWIDTHS, the PID designed by pole placement at that bandwidth (motors and wrist, as
scripts/tune_switching.py designs it) runs the first HORIZON_S s of the S path on the tuning
seed (100) under dis0, dis1 and dis2, with its gains as designed and doubled. A bandwidth is
allowed when the PID as designed is accepted in all three cases (trimule_mj.sim.acceptance:
under dis0 no self-excited vibration, in every case torque within rating) and keeps the 2x
gain margin of docs/tuning.md section 2 (its gains doubled keep every run bounded and at most
double its worst RMSE). The cut-off chosen is the one that allows the largest bandwidth, the
lower worst RMSE at it among equals. Prints one line per run, the table and the choice;
``--workers`` (default 2) runs in parallel processes.

    .venv/bin/python scripts/tune_rate_filter.py [--filter 50 --filter 100 ...] [--workers 2]
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

FILTERS_HZ = (0.0, 25.0, 50.0, 100.0, 200.0, 400.0)
"""The rate filter's cut-offs searched (Hz; 0: the plain difference of the counts)."""

BANDWIDTHS = (100.0, 70.0, 50.0, 35.0, 25.0)
"""The PID's closed-loop poles searched (rad/s): scripts/tune_switching.py's grid."""

CASES = ("dis0", "dis1", "dis2")
HORIZON_S = 4.0
"""Seconds of the S path per run, as scripts/tune_servo.py's search (a limit cycle through the
axial modes shows in the first second)."""
TUNING_SEED = 100
GAIN_MARGIN = 2.0


def _run(job: tuple[float, float, str, float, float | None]) -> dict[str, Any] | None:
    """One run: (cut-off Hz, bandwidth rad/s, case, gain scale, horizon s or None: the whole
    path) -> its metrics (None: diverged)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import tune_switching  # the PID's design at a bandwidth

    import trimule_mj as tm
    from trimule_mj.errors import SimulationError
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    cutoff, w, case, scale, horizon = job
    drive = load_drive("servo").with_changes(velocity_filter_hz=cutoff)
    spec = RunSpec(
        "pid",
        case,
        TUNING_SEED,
        duration=horizon,
        gains=tune_switching.pid_gains(w, scale),
        drive=drive,
    )
    try:
        return run_closed_loop(tm.load_robot(), tm.s_path(), spec, progress=False).metrics
    except SimulationError:
        return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--filter",
        type=float,
        action="append",
        default=None,
        metavar="HZ",
        help="a cut-off to search (Hz, 0: none; repeatable; default: FILTERS_HZ)",
    )
    parser.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    parser.add_argument(
        "--horizon",
        type=float,
        default=HORIZON_S,
        help=f"seconds of the S path per run (default {HORIZON_S:g}; 0: the whole path)",
    )
    args = parser.parse_args()
    horizon = args.horizon if args.horizon > 0 else None
    cutoffs = tuple(args.filter) if args.filter else FILTERS_HZ
    if any(c < 0 for c in cutoffs) or args.workers < 1:
        print("tune_rate_filter: --filter must be >= 0 Hz and --workers >= 1", file=sys.stderr)
        return 2
    keys = list(itertools.product(cutoffs, BANDWIDTHS, CASES, (1.0, GAIN_MARGIN)))
    with ProcessPoolExecutor(args.workers) as pool:
        runs = pool.map(_run, [(*k, horizon) for k in keys])
        metrics = dict(zip(keys, runs, strict=True))
    for (cutoff, w, case, scale), m in metrics.items():
        what = f"filter {cutoff:g} Hz w={w:g} x{scale:g} {case}"
        if m is None:
            print(f"{what}: diverged")
        else:
            print(
                f"{what}: rmse_rad_all {m['rmse_rad_all']:.6f} rad, accepted {m['accepted']}"
                + (f" ({m['acceptance_failures']})" if m["acceptance_failures"] else "")
            )

    def worst(cutoff: float, w: float, scale: float) -> float:
        ms = [metrics[(cutoff, w, c, scale)] for c in CASES]
        return math.inf if any(m is None for m in ms) else max(m["rmse_rad_all"] for m in ms)  # type: ignore[index]

    print(
        "\n| rate filter (Hz) | " + " | ".join(f"{w:g} rad/s" for w in BANDWIDTHS) + " | allowed |"
    )
    print("|---|" + "---|" * (len(BANDWIDTHS) + 1))
    allowed: dict[float, float] = {}
    for cutoff in cutoffs:
        cells = []
        for w in BANDWIDTHS:
            ms = [metrics[(cutoff, w, c, 1.0)] for c in CASES]
            accepted = all(m is not None and m["accepted"] for m in ms)
            margin = worst(cutoff, w, GAIN_MARGIN) <= GAIN_MARGIN * worst(cutoff, w, 1.0)
            ok = accepted and margin
            if ok and cutoff not in allowed:
                allowed[cutoff] = w
            mark = "allowed" if ok else ("no margin" if accepted else "not accepted")
            cells.append(f"{worst(cutoff, w, 1.0):.4g} ({mark})")
        best_w = allowed.get(cutoff)
        print(f"| {cutoff:g} | " + " | ".join(cells) + f" | {best_w or 'none'} |")
    if not allowed:
        print("no cut-off allows a bandwidth of the grid")
        return 1
    best = max(allowed, key=lambda c: (allowed[c], -worst(c, allowed[c], 1.0)))
    print(
        f"\nchosen: velocity_filter_hz = {best:g} Hz, bandwidth {allowed[best]:g} rad/s "
        f"(worst rmse_rad_all {worst(best, allowed[best], 1.0):.6f} rad over "
        f"{'the whole path' if horizon is None else f'{horizon:g} s'})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
