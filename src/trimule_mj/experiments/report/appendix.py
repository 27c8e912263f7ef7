"""The report's closing sections: the versions that produced the numbers and the gain files."""

from __future__ import annotations

import platform
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.control import GainSet
from trimule_mj.experiments.report.common import fmt4, vector
from trimule_mj.experiments.report.inputs import ReportInputs


def versions() -> dict[str, str]:
    """Versions of what produced the numbers."""
    import matplotlib
    import mujoco
    import numba

    import trimule_mj

    return {
        "trimule_mj": trimule_mj.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
        "matplotlib": matplotlib.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def gain_lines(gains: dict[str, GainSet], out: Path) -> list[str]:
    from trimule_mj.outputs import relative_to

    lines = []
    for c in gains:
        g = gains[c]
        lines.append(f"- **{c}**: `{relative_to(g.source, out)}` (format version {g.version})")
        for part, table in (("active", g.active), ("wrist", g.wrist)):
            values = ", ".join(
                f"{k} = {vector(v) if isinstance(v, np.ndarray) else fmt4(v)}"
                for k, v in table.items()
            )
            lines.append(f"  - {part}: {values}")
    return lines


def section(report: ReportInputs) -> list[str]:
    """The versions table and each gain set's files and values."""
    L = ["## Versions", "", "| package | version |", "|---|---|"]
    L += [f"| {k} | {val} |" for k, val in report.summary["versions"].items()]
    for name, table in report.gains.items():
        title = "## Gain files" + ("" if name == "ideal" else f", {name} drive")
        L += ["", title, ""] + gain_lines(dict(table), report.out)
    return L


def gain_summary(
    paths: Mapping[str, Path], gains: Mapping[str, GainSet], out: Path
) -> dict[str, dict[str, Any]]:
    """summary.json's entry of one gain set (``gains``, ``servo_gains``): per law its file
    (named as the report names files, :func:`trimule_mj.outputs.relative_to` of ``out``) and
    its gains."""
    from trimule_mj.control.gains import plain_table
    from trimule_mj.outputs import relative_to

    return {
        c: {
            "path": relative_to(p, out),
            "active": plain_table(gains[c].active),
            "wrist": plain_table(gains[c].wrist),
        }
        for c, p in paths.items()
    }
