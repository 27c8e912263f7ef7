"""The main job's budget per section, as the markdown table docs/design.md quotes.

Reads a finished ``trimule reproduce``'s summary.json (its ``floor`` entry,
:mod:`trimule_mj.experiments.job_floor`) and prints, per section, its jobs, its floor (MuJoCo
stepping its runs along their own torques, s on one worker), its jobs' summed wall time and
their ratio, then the job's whole wall time against its floor on its workers.

    .venv/bin/python scripts/job_budget.py out/reproduce/summary.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def budget_table(summary: dict[str, Any]) -> list[str]:
    """The table's lines from summary.json's contents."""
    floor = summary["floor"]
    lines = [
        "| section | jobs | floor (s, one worker) | wall (s, summed) | wall / floor |",
        "|---|---|---|---|---|",
    ]
    for name, s in floor["sections"].items():
        lines.append(
            f"| {name} | {s['jobs']} | {s['floor_s']:.1f} | {s['wall_s']:.1f} | "
            f"{s['wall_s'] / s['floor_s']:.2f} |"
        )
    total = sum(s["floor_s"] for s in floor["sections"].values())
    wall = summary["wall_time_s"] - floor["measured_in_s"]
    lines.append(
        f"| **the job** on {floor['workers']} workers | {summary['jobs']} | "
        f"{total / floor['workers']:.1f} | {wall:.1f} (its wall time) | {floor['ratio']:.2f} |"
    )
    return lines


def main() -> int:
    if len(sys.argv) != 2 or not Path(sys.argv[1]).is_file():
        print("usage: job_budget.py SUMMARY.json (a finished trimule reproduce's)", file=sys.stderr)
        return 2
    summary = json.loads(Path(sys.argv[1]).read_text())
    if "floor" not in summary:
        print(f"job_budget: {sys.argv[1]} has no floor entry (an older job)", file=sys.stderr)
        return 2
    print("\n".join(budget_table(summary)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
