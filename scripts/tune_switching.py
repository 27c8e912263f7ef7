"""Grid search of the switching parameters of every sliding-mode law (docs/tuning.md).

Demonstrates how the bundled gains were chosen. C = k are fixed by the fairness rule of
trimule_mj.control.design (one closed-loop bandwidth for every law; computed-torque control
has no other parameter and is not searched); each law's switching parameters are then chosen
once for every disturbance case: they minimise the worst RMSE of the three motor errors (rad)
over dis0, dis1 and dis2 (full S path, a tuning seed, 100, that differs from the seed the
report uses, 0), among the points with a 2x gain margin: doubling the switching gain (SMC's
and boundary-layer SMC's epsilon, MSMC's h, super-twisting's square-root gain k1) keeps the
run bounded and its RMSE at most doubles. The grids step by 2x in the switching gain so that
each point's margin test is the next point up. Prints one line per grid point and the chosen
point per law.

    .venv/bin/python scripts/tune_switching.py [--quick] [--law smc --law bl_smc ...]
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Callable

import trimule_mj as tm
from trimule_mj.control import bundled_gains_path, load_gains
from trimule_mj.errors import SimulationError
from trimule_mj.names import PAPER_DISTURBANCES
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

TUNING_SEED = 100
GAIN_MARGIN = 2.0
CASES = PAPER_DISTURBANCES
Point = dict[str, float]


def _same_on_three(point: Point) -> dict[str, list[float]]:
    return {k: [v] * 3 for k, v in point.items()}


# Per law: the grid (first key = the switching gain, doubling along it) and the map from a
# grid point to the gain file's active keys.
GRIDS: dict[str, tuple[dict[str, list[float]], Callable[[Point], dict[str, list[float]]]]] = {
    "smc": ({"epsilon": [125.0 * 2**i for i in range(8)]}, _same_on_three),
    "msmc": ({"h": [1e5 * 2**i for i in range(7)], "delta": [0.03, 0.1, 0.3]}, _same_on_three),
    "bl_smc": (
        {"epsilon": [125.0 * 2**i for i in range(8)], "phi": [0.1, 0.3, 1.0, 3.0, 10.0]},
        _same_on_three,
    ),
    "st_smc": (
        {"k1": [125.0 * 2**i for i in range(8)], "k2": [1e3, 1e4, 1e5, 1e6]},
        _same_on_three,
    ),
}


def search(controller: str, duration: float | None) -> Point:
    """Evaluate the law's grid; return the best point with a GAIN_MARGIN margin."""
    grid, to_active = GRIDS[controller]
    robot, path = tm.load_robot(), tm.s_path()
    base = load_gains(bundled_gains_path(controller))
    rmse: dict[tuple[float, ...], float] = {}
    for values in itertools.product(*grid.values()):
        point = dict(zip(grid, values, strict=True))
        gains = base.with_active(**to_active(point))
        worst = 0.0
        for case in CASES:
            spec = RunSpec(controller, case, TUNING_SEED, duration=duration, gains=gains)
            try:
                m = run_closed_loop(robot, path, spec).metrics
            except SimulationError as exc:
                worst = float("inf")
                print(f"{controller} {point} {case}: diverged ({exc})", flush=True)
                break
            worst = max(worst, m["rmse_rad_all"])
            chat = sum(m["chattering"]) / 3
            print(
                f"{controller} {point} {case}: rmse_rad_all {m['rmse_rad_all']:.6f} rad, "
                f"max|e| {max(m['max_abs_err_rad']):.5f} rad, chattering {chat:.1f} N m/s",
                flush=True,
            )
        rmse[values] = worst
    gain_values = list(grid.values())[0]
    qualified = {}
    for values, r in rmse.items():
        i = gain_values.index(values[0])
        if i + 1 < len(gain_values):
            doubled = (gain_values[i + 1], *values[1:])
            if rmse[doubled] <= GAIN_MARGIN * r:
                qualified[values] = r
    best = min(qualified, key=qualified.__getitem__)
    point = dict(zip(grid, best, strict=True))
    label = (
        "chosen"
        if duration is None
        else (f"SMOKE TEST ONLY ({duration:g} s horizon, not gains for use): would choose")
    )
    print(
        f"{label} {controller}: {point} (worst rmse_rad_all {qualified[best]:.6f} rad; without "
        f"the margin rule {min(rmse.values()):.6f} rad)"
    )
    return point


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke test: 2 s horizon instead of 16 s; its result checks the "
        "script, it is not a set of gains for use",
    )
    parser.add_argument(
        "--law",
        action="append",
        choices=list(GRIDS),
        help="search only this law (repeatable; default: all)",
    )
    args = parser.parse_args()
    duration = 2.0 if args.quick else None
    for law in args.law or list(GRIDS):
        search(law, duration)


if __name__ == "__main__":
    main()
