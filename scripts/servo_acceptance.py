"""Every law on the servo drive against the acceptance limits, before and after a gain change.

Runs every registry law on the bundled servo drive along the whole S path on one seed (the
report's, 0) under dis0 and dis1, with the bundled servo gains and, given ``--before REV``, with
the servo gain files of that git revision, and prints a markdown table: under dis0 the worst
screw's ripple (N), the tip vibration (µm) and the worst drive's RMS torque over rated, under
dis1 the motors' RMSE (rad), and the verdict of each run against the acceptance limits
(trimule_mj.sim.acceptance; docs/tuning.md section 5 quotes its output).

    .venv/bin/python scripts/servo_acceptance.py [--before REV] [--seed 0] [--workers 2]
"""

from __future__ import annotations

import argparse
import subprocess
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import trimule_mj as tm
from trimule_mj.control import bundled_gains
from trimule_mj.control.gains import GainSet, parse_gains
from trimule_mj.control.registry import REGISTRY
from trimule_mj.plant.drive import load_drive
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

ROOT = Path(__file__).resolve().parents[1]
CASES = ("dis0", "dis1")


def gains_at(law: str, rev: str | None) -> GainSet | None:
    """``law``'s servo gains: the bundled file (rev None) or the file at git revision ``rev``
    (None if that revision has none)."""
    if rev is None:
        return bundled_gains(law, "servo")
    shown = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{rev}:controllers/servo/{law}.toml"],
        capture_output=True,
        text=True,
        check=False,
    )
    if shown.returncode:
        return None
    return parse_gains(tomllib.loads(shown.stdout), f"controllers/servo/{law}.toml at {rev}")


def run(job: tuple[str, GainSet, str, int]) -> dict[str, Any]:
    """One whole-path servo run's metrics: (law, gains, case, seed)."""
    law, gains, case, seed = job
    spec = RunSpec(law, case, seed, gains=gains, drive=load_drive("servo"))
    return run_closed_loop(tm.load_robot(), tm.s_path(), spec).metrics


def verdict(m: dict[str, Any]) -> str:
    return "yes" if m["accepted"] else "no (" + m["acceptance_failures"] + ")"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default=None, help="git revision of the gains before")
    parser.add_argument("--seed", type=int, default=0, help="noise seed (0, the report's)")
    parser.add_argument("--workers", type=int, default=2, help="parallel processes (2)")
    args = parser.parse_args()
    sets = {"before": args.before, "after": None} if args.before else {"bundled": None}
    rows = [
        (law, label, g)
        for law in REGISTRY
        for label, rev in sets.items()
        if (g := gains_at(law, rev)) is not None
    ]
    jobs = [(law, g, case, args.seed) for law, _, g in rows for case in CASES]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run, jobs))
    print(
        "| law | gains | screw ripple, dis0, worst screw (N) | tip vibration, dis0 (µm) | "
        "RMS / rated torque, dis0 | RMSE, dis1 (rad) | accepted, dis0 | accepted, dis1 |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for i, (law, label, _) in enumerate(rows):
        quiet, noisy = results[2 * i], results[2 * i + 1]
        print(
            f"| {law} | {label} | {max(quiet['screw_ripple_N']):.4g} | "
            f"{quiet['tip_vibration_um']:.3g} | {max(quiet['torque_rms_ratio']):.3g} | "
            f"{noisy['rmse_rad_all']:.4g} | {verdict(quiet)} | {verdict(noisy)} |"
        )


if __name__ == "__main__":
    main()
