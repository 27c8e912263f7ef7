"""A run recording as a user sees it: Rerun's web viewer in headless Chromium (WebGL).

A fresh 3 s msmc/dis1 run recording (the reference path over the whole S path) is served
with ``rerun --web-viewer`` on 127.0.0.1 and opened in headless Chromium, WebGL on SwiftShader
(software rendering). Screenshots are taken until the page shows the robot and every plot
(or 90 s pass). The test then asserts what the screenshot shows: the robot's orange base, the
reference path's green and the trail's magenta in the 3-D view; red error lines in each of the
five error plots; green torque lines in each of the five torque plots; and that the viewer's
console holds no warning or error naming one of the recording's entities or components (the
viewer reports there a component it cannot draw, e.g. a strip column of the wrong arrow type).

``TRIMULE_UPDATE_FIGURES=1`` also copies the screenshot to docs/figures/viewer.png. Skipped,
saying why, where no Chromium is installed (.ci/run installs Debian's).
"""

from __future__ import annotations

import io
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from support.browser import WINDOW, find_chromium, view_in_chromium
from support.rrd import read_recording

import trimule_mj as tm
from trimule_mj.names import JOINT_NAMES
from trimule_mj.record import viewer_command, write_run_recording
from trimule_mj.record.run import REFERENCE_COLOUR, SERIES_BY_ENTITY, TRAIL_COLOUR
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

Image = pytest.importorskip("PIL.Image")
CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium installed (.ci/run installs Debian's chromium)"
)
UPDATE_FIGURE = os.environ.get("TRIMULE_UPDATE_FIGURES") == "1"
DURATION = 16.0 if UPDATE_FIGURE else 3.0
"""Simulated time of the run shown (s): 3 s in the suite; the whole path for the figure."""
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "viewer.png"
BASE_RGB = (217, 140, 38)
"""The robot base's rgba 0.85 0.55 0.15 (lit, so matched by hue)."""

# Where the blueprint puts things, as fractions of the page (1600 x 1000 CSS px): the
# recordings / blueprint panel on the left (about 200 px), then the 3-D view, the error
# column and the torque column in shares 2 : 1 : 1, under a 36 px top bar and above the
# 30 px time bar.
LEFT, TOP, BOTTOM = 200 / WINDOW[0], 36 / WINDOW[1], 1 - 30 / WINDOW[1]
_W = (1 - LEFT) / 4
REGION_3D = (LEFT + 0.02, TOP + 0.04, LEFT + 2 * _W - 0.02, BOTTOM - 0.02)
ERROR_COLUMN = (LEFT + 2 * _W + 0.03, LEFT + 3 * _W - 0.01)
TORQUE_COLUMN = (LEFT + 3 * _W + 0.03, 0.99)
TORQUE_TOP = TOP + 24 / WINDOW[1]  # below the column's tab bar
MIN_PIXELS = 25
"""Pixels of a colour a region must hold to count as drawing it."""


def _near(rgb: np.ndarray, colour: tuple[int, int, int], tol: int = 40) -> np.ndarray:
    return np.all(np.abs(rgb.astype(int) - np.array(colour)) <= tol, axis=-1)


def _crop(rgb: np.ndarray, box: tuple[float, float, float, float]) -> np.ndarray:
    h, w, _ = rgb.shape
    x0, y0, x1, y1 = box
    return rgb[int(y0 * h) : int(y1 * h), int(x0 * w) : int(x1 * w)]


def _orange(rgb: np.ndarray) -> np.ndarray:
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    return (r > 120) & (r > g + 40) & (g > b + 40) & (b < 90)


def _bands(column: tuple[float, float], top: float) -> list[tuple[float, float, float, float]]:
    """The interiors of the five stacked plots of a column (title bar and axis left out)."""
    h = (BOTTOM - top) / 5
    return [
        (column[0], top + k * h + 0.35 * h, column[1], top + (k + 1) * h - 0.1 * h)
        for k in range(5)
    ]


def what_it_shows(png: bytes) -> dict[str, int]:
    """Pixel counts of each thing the screenshot must show (see the module docstring)."""
    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    view3d = _crop(rgb, REGION_3D)
    counts = {
        "robot base (orange)": int(_orange(view3d).sum()),
        "reference path": int(_near(view3d, REFERENCE_COLOUR).sum()),
        "tool-tip trail": int(_near(view3d, TRAIL_COLOUR, 60).sum()),
    }
    error = SERIES_BY_ENTITY["joints/theta_1/error"].colour
    torque = SERIES_BY_ENTITY["joints/theta_1/torque"].colour
    for j, box in zip(JOINT_NAMES, _bands(ERROR_COLUMN, TOP), strict=True):
        counts[f"{j} error plot"] = int(_near(_crop(rgb, box), error).sum())
    for j, box in zip(JOINT_NAMES, _bands(TORQUE_COLUMN, TORQUE_TOP), strict=True):
        counts[f"{j} torque plot"] = int(_near(_crop(rgb, box), torque).sum())
    return counts


def _ready(png: bytes) -> bool:
    return min(what_it_shows(png).values()) >= MIN_PIXELS


@pytest.fixture(scope="module")
def run_rrd(robot, tmp_path_factory) -> Path:
    path = tm.s_path()
    run = run_closed_loop(robot, path, RunSpec("msmc", "dis1", 0, duration=DURATION))
    reference = path.tool_tip(np.linspace(0.0, path.duration, 400))
    out = tmp_path_factory.mktemp("browser") / "run.rrd"
    return write_run_recording(
        out, run.traces, run.metrics, robot.model, "msmc-dis1-seed0", reference_tip=reference
    )


def _own_names(rrd: Path) -> list[str]:
    """The recording's entity paths and its component names (``Archetype:field``).

    A one-part path (``world``, ``metrics``) only with its leading slash: bare, it is a word.
    """
    data = read_recording(rrd)
    names = {p if "/" in p else f"/{p}" for p in data}
    for entity in data.entities.values():
        names |= set(entity.values) | set(entity.static)
    return sorted(names, key=len, reverse=True)


def test_the_web_viewer_draws_the_robot_the_path_and_every_plot(run_rrd, tmp_path) -> None:
    assert CHROMIUM is not None
    shown = view_in_chromium(run_rrd, viewer_command([]), CHROMIUM, _ready)
    (tmp_path / "viewer.png").write_bytes(shown.png)
    if UPDATE_FIGURE:
        FIGURE.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(tmp_path / "viewer.png", FIGURE)
    counts = what_it_shows(shown.png)
    if UPDATE_FIGURE:
        # Over the whole path the trail lies on the reference all the way (errors of
        # micrometres): the reference is drawn but hidden under it, as it should be.
        counts.pop("reference path")
    missing = {k: v for k, v in counts.items() if v < MIN_PIXELS}
    assert not missing, f"not drawn (pixel counts): {missing}; screenshot {tmp_path}/viewer.png"
    own = _own_names(run_rrd)
    pattern = re.compile("|".join(re.escape(n) for n in own))
    complaints = [
        text
        for level, text in shown.console
        if level in ("warning", "error", "exception") and pattern.search(text)
    ]
    assert not complaints, complaints
    assert any("rerun" in text.lower() or "wasm" in text.lower() for _, text in shown.console)
