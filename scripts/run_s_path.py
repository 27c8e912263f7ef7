"""Run the scripted S-path experiment: PID, SMC and MSMC track the paper's S path (Fig. 8).

Each controller drives the MuJoCo plant along the S path of Table 3 under one disturbance
case (default dis1: white-noise motor torque N(0, 0.02)), all from the same seed, and the
script prints each run's tracking metrics and writes ``metrics.json`` and one
``<controller>_traces.npz`` per run into ``--out``.

Units: time in s; errors e = theta - theta_r of the three active motors in motor-angle
coordinates (rad, theta_i = 2 pi q_i / p); torques in N m; chattering in N m/s.

    python scripts/run_s_path.py --quick --out out/s_path
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import trimule_mj as tm
from trimule_mj.control.registry import paper_laws
from trimule_mj.names import PAPER_DISTURBANCES
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="simulate 1 s instead of 16 s")
    parser.add_argument("--out", default="out/s_path", help="output directory")
    parser.add_argument("--disturbance", choices=PAPER_DISTURBANCES, default="dis1")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    robot = tm.load_robot()
    path = tm.s_path()
    duration = 1.0 if args.quick else None  # None: the whole path
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    metrics = {}
    print(f"{'controller':>10} {'RMSE (rad)':>11} {'max |e| (rad)':>14} {'chattering (N m/s)':>19}")
    for controller in paper_laws():
        spec = RunSpec(controller, args.disturbance, args.seed, duration=duration)
        result = run_closed_loop(robot, path, spec)  # raises SimulationError if it diverges
        m = result.metrics
        metrics[controller] = m
        print(
            f"{controller:>10} {m['rmse_rad_all']:11.3e} {max(m['max_abs_err_rad']):14.3e} "
            f"{np.mean(m['chattering']):19.4g}"
        )
        tr = result.traces
        np.savez(
            out / f"{controller}_traces.npz",
            t=tr["t"],
            e=tr["e"],
            tau=tr["tau"],
            theta=tr["theta"],
            theta_r=tr["theta_r"],
        )
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
