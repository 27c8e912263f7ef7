"""Benchmark of the closed loop against MuJoCo's own stepping (same as ``trimule bench``).

Run on demand: ``.venv/bin/python benchmarks/bench.py [--quick] [--json FILE]``. It prints
one JSON document: floor_us_per_step, closed_loop_us_per_step, step_cost_ratio,
realtime_factor, model_eval_us, batched_samples_per_s, reproduce_wall_s, versions, machine.
Ratios are measured side by side in one process; absolute seconds drift on shared machines.
"""

from __future__ import annotations

import sys

from trimule_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
