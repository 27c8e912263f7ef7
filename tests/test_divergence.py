"""Divergence is caught on every motor, under both callbacks, and the native and Python
callbacks agree bit for bit over the whole S path for every law."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import trimule_mj as tm
from trimule_mj.control.observation import OUT, O
from trimule_mj.names import LAWS
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

W = 100.0
"""The holding motors' bandwidth (rad/s)."""


@njit(cache=True, error_model="numpy")
def _limp_kernel(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    """Gravity PD on every motor but number gains[0], which gets no torque."""
    limp = int(gains[0])
    for i in range(3):
        m_ii = obs[O.M_J + 4 * i]
        pd = obs[O.G_J + i] - m_ii * (W * W * obs[O.e + i] + 2.0 * W * obs[O.e_dot + i])
        out[OUT.tau + i] = 0.0 if i == limp else pd


class LimpPython:
    """The same law in Python."""

    uses_model = True

    def __init__(self, limp: int) -> None:
        self.limp, self.name = limp, f"limp_{limp}"

    def __call__(self, obs: tm.Observation) -> np.ndarray:
        tau = obs.G_J - np.diag(obs.M_J) * (W * W * obs.e + 2.0 * W * obs.e_dot)
        tau[self.limp] = 0.0
        return tau


@pytest.mark.parametrize("motor", [0, 1, 2])
@pytest.mark.parametrize("kind", ["native", "numba_through_python", "python"])
def test_a_single_limp_motor_is_caught_as_divergence(motor: int, kind: str) -> None:
    """One motor without torque falls under gravity past the 50 rad limit while the other two
    hold: the run must end with that motor named, whichever motor and callback."""
    robot, path = tm.load_robot(), tm.s_path()
    if kind == "python":
        law = LimpPython(motor)
    else:
        law = tm.NumbaLaw(_limp_kernel, [float(motor)], uses_model=True, name=f"limp_{motor}")
    spec = RunSpec(law.name, "dis0", 0, duration=2.0, law=law)
    name = tm.names.MOTOR_NAMES[motor]
    with pytest.raises(tm.SimulationError, match=rf"\|e\| beyond 50.0 rad on {name} "):
        run_closed_loop(robot, path, spec, native=None if kind == "native" else False)


def test_every_law_with_every_motor_held_does_not_diverge() -> None:
    """The limp law with no limp motor (number 3) tracks: the divergence above is the limp
    motor's, not the holding law's (measured 2026-12-18 under dis0: RMSE 3.0e-4 rad, max
    |e| 1.0e-3 rad, against 50 rad for divergence; bound: ten times the measured max)."""
    law = tm.NumbaLaw(_limp_kernel, [3.0], uses_model=True, name="held")
    result = tm.simulate(law, disturbance="dis0", duration=2.0)
    assert max(result.metrics["max_abs_err_rad"]) < 1e-2


def _same_bits(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        x, y = np.ascontiguousarray(a[key]), np.ascontiguousarray(b[key])
        assert x.shape == y.shape and np.array_equal(x.view(np.uint8), y.view(np.uint8)), key


@pytest.mark.parametrize("controller", LAWS)
def test_native_and_python_callbacks_agree_over_the_whole_s_path(controller: str) -> None:
    """16 s, every tick: a tick index off by one anywhere (int(t / dt) in place of
    round(t / dt) drifts from tick 1007 on) would change the bits."""
    robot, path = tm.load_robot(), tm.s_path()
    spec = RunSpec(controller, "dis1", 1)
    native = run_closed_loop(robot, path, spec)
    python = run_closed_loop(robot, path, spec, native=False)
    assert native.traces["t"].shape == (16000,)
    _same_bits(native.traces, python.traces)


def test_a_run_length_between_ticks_agrees_too() -> None:
    robot, path = tm.load_robot(), tm.s_path()
    spec = RunSpec("msmc", "dis2", 4, duration=1.2345)
    native = run_closed_loop(robot, path, spec)
    python = run_closed_loop(robot, path, spec, native=False)
    assert native.traces["t"].shape == (1234,)  # round(1.2345 / 1e-3) ticks
    _same_bits(native.traces, python.traces)


def test_every_tick_acts_at_its_time_over_the_whole_path() -> None:
    """MuJoCo's own rollout, fed the run's torques held over each tick from the run's first
    state, retraces the run's qpos exactly: a tick that ran a physics step late (a tick index
    taken as int(t / dt), below k from tick 1007 on) would shift every torque after it. The
    oracle shares no code with either callback."""
    from trimule_mj.experiments.bench import floor_replay

    robot, path = tm.load_robot(), tm.s_path()
    spec = RunSpec("msmc", "dis1", 0)
    run = run_closed_loop(robot, path, spec)
    _, replay_error = floor_replay(robot, path, spec, run.traces)
    assert replay_error == 0.0
