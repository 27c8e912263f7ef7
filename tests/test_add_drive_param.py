"""A drive non-ideality is one declaration plus its physics: a throwaway one (a constant torque
offset of the screw motors' current loop) added to a copy of the source tree is read from a
drive file, bounded, packed into the plant side and acts in a servo-drive run.

Two edits, no more: the declaration (one ``DriveParam`` appended to
``trimule_mj.plant.drive_params.PARAMS``: key, unit, bound, default, ideal value and the
``consts`` slot it packs into) and its physics, the kernel line of
``trimule_mj.sim.plant_side.actuate`` that adds the slot's value to the screw motors' torque.
The drive file's key and its check, the ``ServoDrive`` field, the ``consts`` slot and its
packing follow from the declaration.

The copy gets its own numba cache (the plant kernels recompile with the new line), so this test
costs one cold compile, about 20-60 s on two cores.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from trimule_mj.errors import InputError
from trimule_mj.plant.drive import load_drive

REPO = Path(__file__).resolve().parents[1]

DECLARATION = textwrap.indent(
    textwrap.dedent("""\
    DriveParam(
        "torque_offset",
        "current_loop.torque_offset_N_m",
        "number",
        doc="a constant torque the current loop adds to each screw motor's command",
        unit="N m",
        bound=Bound(-5.0, 5.0),
        default=0.0,
        ideal=0.0,
        acts=Acts("consts", slot("torque_offset", (), "N m", "the screw motors' offset")),
    ),
"""),
    "    ",
)
"""The one declaration (appended to PARAMS)."""
PARAMS_END = '\n)\n"""Every parameter of a servo drive'

KERNEL_ANCHOR = "    for j in range(5):\n        limit = consts[F.limits + j]\n"
PHYSICS = "    for j in range(3):\n        tau[j] += consts[F.torque_offset]\n"
"""Its physics: the line of ``actuate`` that applies it (before the saturation)."""

OFFSET = 2.0
"""N m: a tenth of the motors' 20 N m limit."""

RUN = textwrap.dedent(f"""
    import json, sys
    import numpy as np
    import trimule_mj as tm
    from trimule_mj.errors import InputError
    from trimule_mj.plant.drive import load_drive

    def drive_file(name, offset):
        path = f"{{name}}.toml"
        with open(path, "w") as f:
            f.write('version = 1\\nbase = "servo"\\n[current_loop]\\n')
            f.write(f"torque_offset_N_m = {{offset}}\\n")
        return path

    try:
        load_drive(drive_file("too_much", 8.0))
        refused = ""
    except InputError as exc:
        refused = str(exc)
    runs = {{}}
    for name, offset in (("plus", {OFFSET}), ("minus", -{OFFSET}), ("zero", 0.0)):
        drive = load_drive(drive_file(name, offset))
        r = tm.simulate("smc", disturbance="dis0", duration=0.4, drive=drive)
        runs[name] = (drive, r)
    servo = tm.simulate("smc", disturbance="dis0", duration=0.4, drive="servo")
    t = runs["zero"][1].traces["t"]
    steady = t >= 0.2
    def mean_e(name):
        return runs[name][1].traces["e"][steady, :3].mean(axis=0)
    tau = {{n: r.traces["tau"] for n, (d, r) in runs.items()}}
    print(json.dumps({{
        "refused": refused,
        "field": runs["plus"][0].torque_offset,
        "default": load_drive("servo").torque_offset,
        "zero_is_servo": bool(
            np.array_equal(runs["zero"][1].traces["theta"], servo.traces["theta"])
        ),
        "shift_plus": (mean_e("plus") - mean_e("zero")).tolist(),
        "shift_minus": (mean_e("minus") - mean_e("zero")).tolist(),
        # tick 0 is the same state in every run and its torque acts from tick 1 (the delay):
        # tick 1's applied torque differs by the offset, the wrist's not at all
        "tick1_screws": (tau["plus"][1, :3] - tau["zero"][1, :3]).tolist(),
        "tick1_wrist": (tau["plus"][1, 3:] - tau["zero"][1, 3:]).tolist(),
    }}))
""")


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the source tree with the declaration and its physics line."""
    root = tmp_path_factory.mktemp("added-drive-param")
    for part in ("src", "models", "controllers", "drives"):
        shutil.copytree(
            REPO / part, root / part, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
        )
    params = root / "src" / "trimule_mj" / "plant" / "drive_params.py"
    text = params.read_text()
    assert text.count(PARAMS_END) == 1
    params.write_text(text.replace(PARAMS_END, "\n" + DECLARATION.rstrip("\n") + PARAMS_END))
    kernel = root / "src" / "trimule_mj" / "sim" / "plant_side.py"
    text = kernel.read_text()
    assert text.count(KERNEL_ANCHOR) == 1
    kernel.write_text(text.replace(KERNEL_ANCHOR, PHYSICS + KERNEL_ANCHOR))
    return root


def test_the_key_is_unknown_without_its_declaration(tmp_path: Path) -> None:
    bad = tmp_path / "offset.toml"
    bad.write_text('version = 1\nbase = "servo"\n[current_loop]\ntorque_offset_N_m = 1.0\n')
    with pytest.raises(InputError, match=r"unknown key current_loop\.torque_offset_N_m"):
        load_drive(bad)


def test_an_added_non_ideality_is_read_bounded_and_acts(tree: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": str(tree / "cache")}
    done = subprocess.run(
        [sys.executable, "-c", RUN], cwd=tree, env=env, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr[-3000:]
    facts = json.loads(done.stdout.strip().splitlines()[-1])
    # The key is accepted in a drive file, and refused out of its bound in one line.
    assert facts["refused"] == (
        "too_much.toml: current_loop.torque_offset_N_m = 8.0: expected -5..5 N m"
    )
    assert facts["field"] == OFFSET and facts["default"] == 0.0
    # At its default (the ideal value) the plant is the servo drive's, bit for bit.
    assert facts["zero_is_servo"]
    # The offset acts on the applied torque, exactly, and only on the screw motors ...
    assert facts["tick1_screws"] == pytest.approx([OFFSET] * 3, abs=1e-9)
    assert facts["tick1_wrist"] == [0.0, 0.0]
    # ... and pushes each motor the way it turns: a positive torque leaves the motor ahead of
    # its reference (e = theta - theta_r > 0), a negative one behind.
    assert all(x > 0 for x in facts["shift_plus"]), facts
    assert all(x < 0 for x in facts["shift_minus"]), facts
