"""Cost of writing a run's Rerun recording against the run itself, in one process.

    .venv/bin/python benchmarks/bench_recording.py            # the full 16 s S path
    .venv/bin/python benchmarks/bench_recording.py --quick    # 2 s
    .venv/bin/python benchmarks/bench_recording.py --baseline old_recording.py

Runs msmc/dis1/seed 0 with ``run_closed_loop`` and times it, then times
``write_run_recording`` of its traces (best of ``--repeat``), and prints the ratio (target
< 10 %) and one JSON line. The reference tool-tip path is the trajectory's tool tip at every
40th row, computed once beforehand as ``trimule run`` does. A short warm-up run and write come
first, so neither side pays for first-call costs (numba cache load, rerun's batcher thread, the
per-process prepared scene and blueprint chunks) inside the measurement. ``--baseline`` loads
a one-file module that defines ``write_run_recording`` (e.g. the recording module before
``trimule_mj.record`` was split: ``git show 47d5b73:src/trimule_mj/record/recording.py >
old_recording.py``) and times it too, alternating with this one in the same process on the
same traces, so both ratios see the same machine load.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

import trimule_mj as tm
from trimule_mj.record import write_run_recording
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

TARGET = 0.10


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 2 s run instead of 16 s")
    parser.add_argument("--repeat", type=int, default=3, help="writes to time (best is kept)")
    parser.add_argument(
        "--check", action="store_true", help="exit 1 when the overhead is above the target"
    )
    parser.add_argument(
        "--baseline",
        type=Path,
        help="another recording.py to time side by side (alternating, same process)",
    )
    args = parser.parse_args(argv)
    baseline = _load_baseline(args.baseline) if args.baseline else None
    duration = 2.0 if args.quick else None

    robot = tm.load_robot()
    trajectory = tm.s_path()
    with tempfile.TemporaryDirectory() as tmp:
        warm = run_closed_loop(robot, trajectory, RunSpec("msmc", "dis1", 0, duration=0.1))
        warm_args = (warm.traces, warm.metrics, robot.model, "warm")
        warm_tip = trajectory.tool_tip(warm.traces["t"][::40])
        write_run_recording(Path(tmp) / "warm.rrd", *warm_args, reference_tip=warm_tip)
        if baseline is not None:
            baseline.write_run_recording(
                Path(tmp) / "warm0.rrd", *warm_args, reference_tip=warm_tip
            )

        spec = RunSpec("msmc", "dis1", 0, duration=duration)
        t0, c0 = time.perf_counter(), time.process_time()
        result = run_closed_loop(robot, trajectory, spec)
        run_wall, run_cpu = time.perf_counter() - t0, time.process_time() - c0
        tip = trajectory.tool_tip(result.traces["t"][::40])

        writes, base_writes = [], []
        for i in range(max(1, args.repeat)):
            path = Path(tmp) / f"run{i}.rrd"  # a new file each time, as in real use
            t0, c0 = time.perf_counter(), time.process_time()
            write_run_recording(
                path, result.traces, result.metrics, robot.model, spec.label(), reference_tip=tip
            )
            writes.append((time.perf_counter() - t0, time.process_time() - c0))
            if baseline is not None:
                base_path = Path(tmp) / f"baseline{i}.rrd"
                t0, c0 = time.perf_counter(), time.process_time()
                baseline.write_run_recording(
                    base_path,
                    result.traces,
                    result.metrics,
                    robot.model,
                    spec.label(),
                    reference_tip=tip,
                )
                base_writes.append((time.perf_counter() - t0, time.process_time() - c0))
        write_wall, write_cpu = min(writes)
        base_size = base_path.stat().st_size if baseline is not None else 0
        size = path.stat().st_size

    ratio = write_wall / run_wall
    sim_time = float(result.metrics["sim_time_s"])
    print(f"run   {spec.label()} {sim_time:.1f} s simulated: {run_wall:.3f} s wall")
    print(
        f"write run.rrd ({size / 1e6:.2f} MB): {write_wall:.3f} s wall "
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
    extra = {}
    if baseline is not None:
        base_wall, base_cpu = min(base_writes)
        print(
            f"baseline {args.baseline} ({base_size / 1e6:.2f} MB): {base_wall:.3f} s wall "
            f"(best of {len(base_writes)}: {', '.join(f'{w:.3f}' for w, _ in base_writes)}), "
            f"{100 * base_wall / run_wall:.1f} % of the run; this version "
            f"{100 * ratio:.1f} % ({base_wall / write_wall:.2f}x faster)"
        )
        extra = {
            "baseline_write_wall_s": round(base_wall, 4),
            "baseline_write_cpu_s": round(base_cpu, 4),
            "baseline_ratio": round(base_wall / run_wall, 4),
            "baseline_rrd_bytes": base_size,
        }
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
                **extra,
            }
        )
    )
    return 1 if args.check and ratio >= TARGET else 0


def _load_baseline(path: Path) -> ModuleType:
    """``path`` (a recording.py) imported as a module of its own, beside trimule_mj's."""
    spec = importlib.util.spec_from_file_location("trimule_mj._recording_baseline", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot load {path} as a module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


if __name__ == "__main__":
    sys.exit(main())
