"""The ideal plant's step-convergence study: each law's RMSE as the physics step shrinks
(scripts/step_convergence.py prints it, tests/test_convergence.py holds its criterion;
docs/design.md, "The ideal plant's step")."""

from __future__ import annotations

import numpy as np

from trimule_mj.control import bundled_gains
from trimule_mj.path.motion import s_path
from trimule_mj.plant.drive import ServoDrive
from trimule_mj.plant.robot import Robot
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5)
"""The physics steps studied (s): 1 ms halved six times."""


def seed_mean(
    robot: Robot, law: str, seeds: int, duration: float, drive: ServoDrive | None = None
) -> float:
    """``law``'s RMSE (rad) with its ideal-drive gains under dis1 over the first ``duration``
    s of the S path on ``robot``'s plant (and ``drive``), mean over seeds 0 .. seeds - 1."""
    trajectory = s_path()
    gains = bundled_gains(law, "ideal")
    spec = [
        RunSpec(law, "dis1", s, duration=duration, gains=gains, drive=drive) for s in range(seeds)
    ]
    return float(
        np.mean(
            [
                run_closed_loop(robot, trajectory, one, progress=False).metrics["rmse_rad_all"]
                for one in spec
            ]
        )
    )
