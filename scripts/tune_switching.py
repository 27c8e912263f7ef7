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

``--drive servo`` searches the servo drive's gain set (controllers/servo/, at the servo
bandwidth of trimule_mj.control.design). ``--bandwidth`` first searches that bandwidth: the
largest on BANDWIDTH_GRID at which the PID, motors and wrist alike, keeps the same 2x gain
margin (all its gains doubled keep the run bounded and its worst RMSE at most doubles). The PID
is the law that sets it: its velocity gain, 3 I w, is the largest of the laws' linear parts.

    .venv/bin/python scripts/tune_switching.py [--quick] [--drive servo] [--bandwidth]
        [--law smc --law bl_smc ...]
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Callable

import trimule_mj as tm
from trimule_mj.control import bundled_gains
from trimule_mj.control.design import design_inputs, wrist_gains
from trimule_mj.control.gains import GainSet, gain_set_of, parse_gains, plain_table
from trimule_mj.control.pid import PID
from trimule_mj.errors import SimulationError
from trimule_mj.names import PAPER_DISTURBANCES
from trimule_mj.plant.drive import ServoDrive, load_drive
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

TUNING_SEED = 100
GAIN_MARGIN = 2.0
CASES = PAPER_DISTURBANCES
BANDWIDTH_GRID = (100.0, 70.0, 50.0, 35.0, 25.0)
"""Bandwidths (rad/s) the servo search tries, from the ideal drive's down by about sqrt(2)."""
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


SERVO_GRIDS = {
    **GRIDS,
    "msmc": ({"h": [1.25e4 * 2**i for i in range(9)], "delta": [0.03, 0.1, 0.3]}, _same_on_three),
    "bl_smc": (
        {
            "epsilon": [125.0 * 2**i for i in range(8)],
            "phi": [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0],
        },
        _same_on_three,
    ),
}
"""The servo drive's grids: MSMC's h starts 8x lower (its switching gain h |e| meets errors
ten times the ideal drive's); boundary-layer SMC's phi reaches 100 rad/s (the servo search
chose phi = 10, the ideal grid's edge)."""


def worst_rmse(
    controller: str, gains: GainSet, drive: ServoDrive | None, duration: float | None, what: str
) -> float:
    """The worst RMSE of the three motors (rad) over CASES on the tuning seed; inf if a run
    diverged. Prints one line per case."""
    robot, path = tm.load_robot(), tm.s_path()
    worst = 0.0
    for case in CASES:
        spec = RunSpec(controller, case, TUNING_SEED, duration=duration, gains=gains, drive=drive)
        try:
            m = run_closed_loop(robot, path, spec).metrics
        except SimulationError as exc:
            print(f"{controller} {what} {case}: diverged ({exc})", flush=True)
            return float("inf")
        worst = max(worst, m["rmse_rad_all"])
        chat = sum(m["chattering"]) / 3 if m.get("chattering") else float("nan")
        print(
            f"{controller} {what} {case}: rmse_rad_all {m['rmse_rad_all']:.6f} rad, "
            f"max|e| {max(m['max_abs_err_rad']):.5f} rad, chattering {chat:.1f} N m/s",
            flush=True,
        )
    return worst


def pid_gains(bandwidth: float, scale: float) -> GainSet:
    """The PID's gains designed at ``bandwidth`` (rad/s), motors and wrist, times ``scale``."""
    robot = tm.load_robot()
    active = PID.design(design_inputs(robot, "servo", bandwidth))
    wrist = wrist_gains(robot, bandwidth)
    data = {
        "version": 1,
        "controller": "pid",
        "active": {k: v * scale if k != "integral_limit_Nm" else v for k, v in active.items()},
        "wrist": {k: v * scale if k != "integral_limit_Nm" else v for k, v in wrist.items()},
    }
    return parse_gains(plain_table_all(data), f"the PID at {bandwidth:g} rad/s times {scale:g}")


def plain_table_all(data: dict) -> dict:
    """``data`` with its arrays as lists (the TOML reader's types)."""
    return {k: plain_table(v) if isinstance(v, dict) else v for k, v in data.items()}


def bandwidth_search(drive: ServoDrive | None, duration: float | None) -> float:
    """The largest bandwidth of BANDWIDTH_GRID at which the PID keeps a GAIN_MARGIN margin and
    still gains from its bandwidth: its gains doubled at most double its worst RMSE, and its
    worst RMSE is no larger than at the next bandwidth down the grid (a loop already in a limit
    cycle passes the first test, not the second)."""
    base: dict[float, float] = {}

    def rmse(w: float, scale: float = 1.0) -> float:
        if scale != 1.0:
            return worst_rmse("pid", pid_gains(w, scale), drive, duration, f"w={w:g} x{scale:g}")
        if w not in base:
            base[w] = worst_rmse("pid", pid_gains(w, 1.0), drive, duration, f"w={w:g}")
        return base[w]

    for w, lower in itertools.pairwise(BANDWIDTH_GRID):
        if rmse(w) <= rmse(lower) and rmse(w, GAIN_MARGIN) <= GAIN_MARGIN * rmse(w):
            print(f"chosen bandwidth: {w:g} rad/s (worst rmse_rad_all {rmse(w):.6f} rad)")
            return w
    raise SystemExit(f"no bandwidth of {BANDWIDTH_GRID[:-1]} keeps a {GAIN_MARGIN:g}x margin")


def search(controller: str, duration: float | None, drive: ServoDrive | None = None) -> Point:
    """Evaluate the law's grid; return the best point with a GAIN_MARGIN margin."""
    grid, to_active = (GRIDS if drive is None else SERVO_GRIDS)[controller]
    base = bundled_gains(controller, gain_set_of(drive))
    rmse: dict[tuple[float, ...], float] = {}
    for values in itertools.product(*grid.values()):
        point = dict(zip(grid, values, strict=True))
        rmse[values] = worst_rmse(
            controller, base.with_active(**to_active(point)), drive, duration, str(point)
        )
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
    parser.add_argument("--drive", default=None, help="ideal (default) or servo")
    parser.add_argument(
        "--bandwidth", action="store_true", help="first search the bandwidth (servo drive)"
    )
    args = parser.parse_args()
    duration = 2.0 if args.quick else None
    drive = load_drive(args.drive)
    if args.bandwidth:
        bandwidth_search(drive, duration)
    for law in args.law or list(GRIDS):
        search(law, duration, drive)


if __name__ == "__main__":
    main()
