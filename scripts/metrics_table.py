"""Rewrite docs/metrics.md's table of metrics.json's keys from trimule_mj.sim.metrics.METRICS.

Run after declaring a metric: ``.venv/bin/python scripts/metrics_table.py`` (``--check``
exits 1 if the file differs, naming it). tests/test_metrics.py fails while the two differ.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from trimule_mj.sim.metrics import with_metrics_table

DOC = Path(__file__).resolve().parents[1] / "docs" / "metrics.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check, write nothing")
    args = parser.parse_args()
    text = DOC.read_text()
    new = with_metrics_table(text)
    if args.check:
        if new != text:
            print(f"{DOC}: the metrics table differs from METRICS", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
