"""(f) One control tick under each law: the built-in laws, a Python and a compiled user law."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

import trimule_mj
from trimule_mj.control.base import NumbaLaw
from trimule_mj.control.observation import OUT, O, Observation
from trimule_mj.jit import JIT
from trimule_mj.names import LAWS
from trimule_mj.sim.closed_loop import CONTROL_DT, RunSpec, run_closed_loop


class _PythonGravityPD:
    """A Python user law (numpy on the Observation): tau = G_J - diag(M_J)(w^2 e + 2 w e_dot)."""

    name = "python_user_law"
    uses_model = True

    def reset(self) -> None:
        """Stateless."""

    def __call__(self, obs: Observation) -> np.ndarray:
        w = 100.0
        assert obs.M_J is not None and obs.G_J is not None
        return obs.G_J - np.diag(obs.M_J) * (w * w * obs.e + 2.0 * w * obs.e_dot)


@njit(**JIT)
def _gravity_pd_kernel(
    obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray
) -> None:
    """The same law as a compiled user kernel (gains: w)."""
    w = gains[0]
    for i in range(3):
        pd = w * w * obs[O.e + i] + 2.0 * w * obs[O.e_dot + i]
        out[OUT.tau + i] = obs[O.G_J + i] - obs[O.M_J + 4 * i] * pd


def tick_laws(quick: bool) -> dict[str, Any]:
    """The laws :func:`tick_costs` times, by name: every built-in law (quick mode: MSMC), a
    Python user law and a compiled user law."""
    laws: dict[str, Any] = {name: name for name in (("msmc",) if quick else LAWS)}
    laws["python_user_law"] = _PythonGravityPD()
    laws["compiled_user_law"] = NumbaLaw(
        _gravity_pd_kernel, [100.0], uses_model=True, name="compiled_user_law"
    )
    return laws


def tick_costs(
    robot: trimule_mj.Robot,
    path: trimule_mj.Trajectory,
    duration: float,
    repeats: int,
    quick: bool = False,
    done: Callable[[], object] | None = None,
) -> dict[str, float]:
    """(f) best us per control tick (the tick's physics steps, the callback and the law) per
    law of :func:`tick_laws`; ``done`` is called after each law's runs."""
    n_ticks = int(round(duration / CONTROL_DT))
    out = {}
    for name, law in tick_laws(quick).items():
        obj = None if isinstance(law, str) else law
        short = RunSpec(name, "dis1", 0, duration=0.05, law=obj)
        run_closed_loop(robot, path, short, progress=False)  # compile
        spec = RunSpec(name, "dis1", 0, duration=duration, law=obj)
        walls = [
            run_closed_loop(robot, path, spec, progress=False).metrics["stepping_wall_s"]
            for _ in range(repeats)
        ]
        out[name] = 1e6 * min(walls) / n_ticks
        if done is not None:
            done()
    return out
