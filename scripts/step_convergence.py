"""The ideal plant's physics step: each law's RMSE along the S path as the step shrinks, and
against the servo plant's rigid limit.

The ideal plant is built at each step with its loops' solref at twice the step
(``plant_model(timestep=...)``); every built-in law runs with its ideal-drive gains under dis1
over the first ``--duration`` seconds, seeds 0 .. ``--seeds`` - 1, and the table gives each
law's seed mean and its change from the step twice as long. ``--rigid`` adds the rigid limit
(drives/rigid_limit.toml: the servo drive with every non-ideality off, screws and reducers
1000 times stiffer; about 10 s a run). docs/design.md ("The ideal plant's step") quotes a run.

    .venv/bin/python scripts/step_convergence.py [--seeds 8] [--duration 4] [--rigid] [--quick]
"""

from __future__ import annotations

import argparse
import json
import sys

from trimule_mj.experiments.convergence import STEPS, seed_mean
from trimule_mj.names import LAWS
from trimule_mj.plant.drive import bundled_drive_path, load_drive
from trimule_mj.plant.robot import Robot, load_robot, plant_model


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="seeds per law and step (default 8)")
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of the path (4)")
    parser.add_argument("--rigid", action="store_true", help="add the servo plant's rigid limit")
    parser.add_argument("--json", default=None, help="also write the table as JSON here")
    parser.add_argument("--quick", action="store_true", help="2 steps, 1 seed, 0.2 s: a smoke run")
    args = parser.parse_args()
    if args.seeds < 1 or args.duration <= 0:
        print("step_convergence: --seeds must be >= 1 and --duration > 0", file=sys.stderr)
        return 2
    steps = STEPS[3:5] if args.quick else STEPS
    seeds, duration = (1, 0.2) if args.quick else (args.seeds, args.duration)
    base = load_robot()
    table: dict[str, dict[str, float]] = {}
    print("| step (us) | " + " | ".join(LAWS) + " |\n|---|" + "---|" * len(LAWS))
    previous: dict[str, float] | None = None
    for h in steps:
        robot = Robot(plant_model(base.params, timestep=h), base.params)
        row = {law: seed_mean(robot, law, seeds, duration) for law in LAWS}
        cells = [
            f"{v:.6f}" + ("" if previous is None else f" ({100 * (v / previous[k] - 1):+.2f} %)")
            for k, v in row.items()
        ]
        print(f"| {1e6 * h:g} | " + " | ".join(cells) + " |", flush=True)
        table[f"{h:g}"] = row
        previous = row
    if args.rigid and not args.quick:
        drive = load_drive(bundled_drive_path("rigid_limit"))
        row = {law: seed_mean(base, law, seeds, duration, drive) for law in LAWS}
        print("| rigid limit | " + " | ".join(f"{v:.6f}" for v in row.values()) + " |")
        table["rigid_limit"] = row
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"seeds": seeds, "duration_s": duration, "rmse_rad_all": table}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
