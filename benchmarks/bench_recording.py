"""Cost of writing a run's Rerun recording against the run itself, in one process.

    /work/venv/bin/python benchmarks/bench_recording.py            # the full 16 s S path
    /work/venv/bin/python benchmarks/bench_recording.py --quick    # 2 s

Runs msmc/dis1/seed 0 with ``run_closed_loop`` and times it, then times
``write_run_recording`` of its traces (best of ``--repeat``), and prints the ratio (target
< 10 %) and one JSON line. A short warm-up run and write come first, so neither side pays for
first-call costs (numba cache load, rerun's batcher thread) inside the measurement.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import trimule_mj as tm
from trimule_mj.recording import read_recording, write_run_recording
from trimule_mj.simulation import RunSpec, run_closed_loop

TARGET = 0.10


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 2 s run instead of 16 s")
    parser.add_argument("--repeat", type=int, default=3, help="writes to time (best is kept)")
    parser.add_argument(
        "--check", action="store_true", help="exit 1 when the overhead is above the target"
    )
    args = parser.parse_args(argv)
    duration = 2.0 if args.quick else None

    robot = tm.load_robot()
    trajectory = tm.s_path()
    with tempfile.TemporaryDirectory() as tmp:
        warm = run_closed_loop(robot, trajectory, RunSpec("msmc", "dis1", 0, duration=0.1))
        write_run_recording(Path(tmp) / "warm.rrd", warm.traces, warm.metrics, robot.model, "warm")

        spec = RunSpec("msmc", "dis1", 0, duration=duration)
        t0, c0 = time.perf_counter(), time.process_time()
        result = run_closed_loop(robot, trajectory, spec)
        run_wall, run_cpu = time.perf_counter() - t0, time.process_time() - c0

        writes = []
        for i in range(max(1, args.repeat)):
            path = Path(tmp) / f"run{i}.rrd"  # a new file each time, as in real use
            t0, c0 = time.perf_counter(), time.process_time()
            write_run_recording(path, result.traces, result.metrics, robot.model, spec.label())
            writes.append((time.perf_counter() - t0, time.process_time() - c0))
        write_wall, write_cpu = min(writes)
        size = path.stat().st_size
        t0 = time.perf_counter()
        n_entities = len(read_recording(path))
        read_wall = time.perf_counter() - t0

    ratio = write_wall / run_wall
    sim_time = float(result.metrics["sim_time_s"])
    print(f"run   {spec.label()} {sim_time:.1f} s simulated: {run_wall:.3f} s wall")
    print(
        f"write run.rrd ({size / 1e6:.2f} MB, {n_entities} entities): {write_wall:.3f} s wall "
        f"(best of {len(writes)}: {', '.join(f'{w:.3f}' for w, _ in writes)})"
    )
    print(
        f"cpu   run {run_cpu:.3f} s, write {write_cpu:.3f} s (all threads): "
        f"{100 * write_cpu / run_cpu:.1f} %"
    )
    print(
        f"logging overhead {100 * ratio:.1f} % of the run (target < {100 * TARGET:.0f} %): "
        f"{'ok' if ratio < TARGET else 'TOO SLOW'}"
    )
    print(
        json.dumps(
            {
                "benchmark": "recording",
                "sim_time_s": sim_time,
                "run_wall_s": round(run_wall, 4),
                "write_wall_s": round(write_wall, 4),
                "run_cpu_s": round(run_cpu, 4),
                "write_cpu_s": round(write_cpu, 4),
                "ratio": round(ratio, 4),
                "target": TARGET,
                "rrd_bytes": size,
                "entities": n_entities,
                "read_wall_s": round(read_wall, 4),
            }
        )
    )
    return 1 if args.check and ratio >= TARGET else 0


if __name__ == "__main__":
    sys.exit(main())
