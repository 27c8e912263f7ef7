"""A built-in law is one file and one registration line: a throwaway law added to a copy of the
source tree is exported (``tm.Throwaway``), listed with the baselines (it does not declare
itself one of the paper's) and in ``trimule run --help``, and runs through ``tm.simulate``,
``trimule run --controller`` and a study, with no other file edited.

The copy gets its own numba cache (the built-in tick recompiles with the new law in its
dispatch), so this test costs one cold compile, about 20-40 s on two cores.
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

from trimule_mj.cli_parser import DEFAULT_CONTROLLER
from trimule_mj.control.registry import baseline_laws, paper_laws
from trimule_mj.names import LAWS, REGISTRY

REPO = Path(__file__).resolve().parents[1]
REGISTRY_LINE = '    "throwaway": "trimule_mj.control.throwaway:Throwaway",\n'
"""The one line the registry (``trimule_mj.names.REGISTRY``) needs, after the last built-in
law's."""

THROWAWAY = textwrap.dedent('''
    """A throwaway law: model-based PD with a bias, to show what adding a law takes."""

    from __future__ import annotations

    from typing import Any

    import numpy as np
    from numba import njit

    from trimule_mj.control.base import BuiltinLaw, gain, model_torque
    from trimule_mj.control.observation import O, OUT
    from trimule_mj.jit import JIT
    from trimule_mj.layout import Layout, slot

    GAINS = Layout("throwaway_gains", [
        gain("wn", 3, "rad/s", "natural frequency"),
        gain("zeta", (), "", "damping ratio"),
    ])
    G = GAINS.at
    STATE = Layout("throwaway_state", [slot("ticks", (), "", "ticks run")])


    @njit(**JIT)
    def throwaway_law(obs, gains, state, out):
        acc = np.empty(3)
        for i in range(3):
            w = gains[G.wn + i]
            acc[i] = (obs[O.theta_r_ddot + i] - 2.0 * gains[G.zeta] * w * obs[O.e_dot + i]
                      - w * w * obs[O.e + i])
        model_torque(obs, acc, out[OUT.tau : OUT.tau + 3])
        state[0] += 1.0


    class Throwaway(BuiltinLaw):
        """Model-based PD: tau = M_J (theta_r_ddot - 2 zeta wn e_dot - wn^2 e) + C_J theta_dot
        + G_J."""

        name = "throwaway"
        summary = "A throwaway model-based PD."
        uses_model = True
        kernel = staticmethod(throwaway_law)
        gains = GAINS
        state_layout = STATE

        @classmethod
        def design(cls, d: Any) -> dict[str, Any]:
            return {"wn": np.full(3, d.bandwidth), "zeta": 1.0}
''')

STUDY = textwrap.dedent("""
    name = "throwaway"
    controllers = ["throwaway", "msmc"]
    disturbances = ["dis1"]
    seeds = [0]
    duration_s = 0.2

    [uncertainty]
    mode = "random"
    samples = 1
    seed = 7
    mass_scale = { parts = ["all"], range = [0.9, 1.1] }
""")

SIMULATE = textwrap.dedent("""
    import json
    import numpy as np
    import trimule_mj as tm
    from trimule_mj import control
    from trimule_mj.control.registry import baseline_laws, paper_laws
    from trimule_mj.experiments import case_study
    from trimule_mj.names import LAWS
    from trimule_mj.sim import native

    before = native.python_registrations()
    r = tm.simulate("throwaway", disturbance="dis0", duration=0.2)
    law = tm.simulate("msmc", disturbance="dis0", duration=0.2)
    print(json.dumps({
        "laws": list(LAWS), "baselines": list(baseline_laws()), "paper": list(paper_laws()),
        "case_study_baselines": list(case_study.BASELINES),
        "exported": [tm.Throwaway is control.Throwaway, "Throwaway" in tm.__all__,
                     "Throwaway" in control.__all__, "Throwaway" in dir(tm)],
        "python_runs": native.python_registrations() - before,
        "rmse": r.metrics["rmse_rad_all"], "msmc_rmse": law.metrics["rmse_rad_all"],
        "tau_differs": bool(np.any(r.traces["tau"][1:, :3] != law.traces["tau"][1:, :3])),
        "s_is_nan": bool(np.isnan(r.traces["s"]).all()),
    }))
""")


CLI = "from trimule_mj.cli import main; import sys; sys.exit(main())"


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the source tree with the throwaway law's file and its registration line."""
    root = tmp_path_factory.mktemp("added-law")
    for part in ("src", "models", "controllers", "studies"):
        shutil.copytree(
            REPO / part, root / part, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
        )
    package = root / "src" / "trimule_mj"
    (package / "control" / "throwaway.py").write_text(THROWAWAY)
    registry = package / "names.py"  # names.REGISTRY
    text = registry.read_text()
    last = list(REGISTRY)[-1]  # the throwaway goes last, after every registered law
    anchor = f'    "{last}": "{REGISTRY[last]}",\n'
    assert anchor in text
    registry.write_text(text.replace(anchor, anchor + REGISTRY_LINE))
    (root / "throwaway.toml").write_text(STUDY)
    return root


def _run(tree: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": str(tree / "cache")}
    return subprocess.run(
        [sys.executable, *args], cwd=tree, env=env, capture_output=True, text=True, timeout=600
    )


def test_an_added_law_runs_through_simulate(tree: Path) -> None:
    done = _run(tree, "-c", SIMULATE)
    assert done.returncode == 0, done.stderr[-3000:]
    facts = json.loads(done.stdout.strip().splitlines()[-1])
    assert facts["laws"][-1] == "throwaway"
    # It declares no ``paper = True``: a baseline, wherever the baselines are read.
    assert (
        facts["baselines"]
        == facts["case_study_baselines"]
        == [*baseline_laws(), "throwaway"]  # this tree's, the throwaway last
    )
    assert facts["paper"] == list(paper_laws())
    assert facts["exported"] == [True] * 4  # tm.Throwaway and trimule_mj.control.Throwaway
    assert facts["python_runs"] == 0  # the added law runs natively, as the built-ins do
    assert facts["tau_differs"] and facts["s_is_nan"]
    # A critically damped PD at the same bandwidth as MSMC's surface tracks as well to within
    # a factor of a few (dis0 measured 2026-12-18: both below 1e-4 rad).
    assert 0.0 < facts["rmse"] < 10 * facts["msmc_rmse"] + 1e-6


def test_an_added_law_is_in_the_command_line_help(tree: Path) -> None:
    done = _run(tree, "-c", CLI, "run", "--help")
    assert done.returncode == 0, done.stderr[-3000:]
    text = " ".join(done.stdout.split())
    assert f"--controller {{{','.join([*LAWS, 'throwaway'])}}}" in text
    paper = ", ".join(f"{n} (default)" if n == DEFAULT_CONTROLLER else n for n in paper_laws())
    baselines = ", ".join([*baseline_laws(), "throwaway"])
    assert f"the paper's {paper} or the baselines {baselines}" in text


def test_an_added_law_runs_from_the_command_line_and_in_a_study(tree: Path) -> None:
    run = _run(
        tree,
        "-c",
        CLI,
        "run",
        "--controller",
        "throwaway",
        "--duration",
        "0.2",
        "--out",
        str(tree / "out" / "run"),
    )
    assert run.returncode == 0, run.stderr[-3000:]
    metrics = json.loads((tree / "out" / "run" / "metrics.json").read_text())
    assert metrics["controller"] == "throwaway" and metrics["rmse_rad_all"] > 0
    study = _run(
        tree,
        "-c",
        CLI,
        "study",
        "throwaway.toml",
        "--out",
        str(tree / "out" / "st"),
        "--workers",
        "1",
    )
    assert study.returncode == 0, study.stderr[-3000:]
    assert "throwaway" in study.stdout + study.stderr
