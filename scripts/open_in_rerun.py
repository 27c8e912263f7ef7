"""Record closed-loop runs as Rerun files and open them in the Rerun viewer.

Runs SMC and MSMC along the S path under dis1 (seed 0), writes one ``<controller>.rrd`` per
run into ``--out`` with ``trimule_mj.record.write_run_recording`` (the plant's motion, the
reference tool-tip path, reference and measured joints, errors, torques), then opens them with
``trimule_mj.record.view``; without a display it prints how to open them instead.

Units: time in s; positions in m; motor angles and errors in rad (theta_i = 2 pi q_i / p);
torques in N m.

    python scripts/open_in_rerun.py --quick --out out/rerun_example
    python scripts/open_in_rerun.py --web     # the browser viewer instead of the native one
"""

from __future__ import annotations

import argparse
from pathlib import Path

import trimule_mj as tm
from trimule_mj.record import view, write_run_recording
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="simulate 1 s instead of 16 s")
    parser.add_argument("--out", default="out/rerun_example", help="output directory")
    parser.add_argument("--web", action="store_true", help="open the web viewer")
    args = parser.parse_args()

    robot = tm.load_robot()
    path = tm.s_path()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for controller in ("smc", "msmc"):
        spec = RunSpec(controller, "dis1", 0, duration=1.0 if args.quick else None)
        result = run_closed_loop(robot, path, spec)
        name = spec.label()
        print(f"{name}: rmse {result.metrics['rmse_rad_all']:.3e} rad")
        rrd = out / f"{controller}.rrd"
        tip = path.tool_tip(result.traces["t"][::40])
        write_run_recording(
            rrd, result.traces, result.metrics, robot.model, name, reference_tip=tip
        )
        paths.append(rrd)
    print("wrote " + ", ".join(str(p) for p in paths))
    return view(paths, web=args.web)


if __name__ == "__main__":
    raise SystemExit(main())
