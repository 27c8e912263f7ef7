"""Runs in threads cannot corrupt each other: any mix of built-in, numba and Python laws run
from a thread pool gives every run the bits it gives alone, and the control callback a user
had installed is put back."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np
import pytest
from numba import njit

import trimule_mj as tm
from trimule_mj.control.observation import OUT, O
from trimule_mj.sim import native

DURATION = 1.0


class GravityPD:
    """A Python law: tau = G_J - diag(M_J) (w^2 e + 2 w e_dot), w = 100 1/s."""

    name, uses_model = "gravity_pd", True

    def reset(self) -> None:
        pass

    def __call__(self, obs: tm.Observation) -> np.ndarray:
        w = 100.0
        return obs.G_J - np.diag(obs.M_J) * (w * w * obs.e + 2.0 * w * obs.e_dot)


class PlainPD:
    """A Python law without the model."""

    name = "plain_pd"

    def __call__(self, obs: tm.Observation) -> np.ndarray:
        return -20.0 * obs.e - 0.2 * obs.e_dot


@njit(cache=True, error_model="numpy")
def gravity_pd_kernel(
    obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray
) -> None:
    w = gains[0]
    for i in range(3):
        m_ii = obs[O.M_J + 4 * i]
        out[OUT.tau + i] = obs[O.G_J + i] - m_ii * (w * w * obs[O.e + i] + 2 * w * obs[O.e_dot + i])


def _cases() -> list[tuple[Any, str, int]]:
    numba_law = tm.NumbaLaw(gravity_pd_kernel, [100.0], uses_model=True, name="numba_gpd")
    return [
        ("msmc", "dis1", 0),
        (GravityPD(), "dis1", 1),
        ("pid", "dis2", 2),
        (numba_law, "dis1", 3),
        (PlainPD(), "dis0", 4),
        ("st_smc", "cut", 5),
        (tm.NumbaLaw(gravity_pd_kernel, [80.0], uses_model=True, name="numba_80"), "dis2", 6),
        ("smc", "dis1", 7),
    ]


def _run(case: tuple[Any, str, int]) -> tm.RunResult:
    law, disturbance, seed = case
    return tm.simulate(law, disturbance=disturbance, seed=seed, duration=DURATION)


def test_a_thread_pool_of_mixed_laws_gives_each_run_its_own_bits() -> None:
    alone = [_run(case) for case in _cases()]

    def users_callback(m: mujoco.MjModel, d: mujoco.MjData) -> None:  # never our mjData
        pass

    mujoco.set_mjcb_control(users_callback)
    try:
        python_before = native.python_registrations()
        with ThreadPoolExecutor(max_workers=4) as pool:
            pooled = list(pool.map(_run, _cases()))
        assert native.python_registrations() == python_before + 2  # the two Python laws
        assert mujoco.get_mjcb_control() is users_callback  # put back after the last run
    finally:
        mujoco.set_mjcb_control(None)
    for a, b in zip(alone, pooled, strict=True):
        assert a.spec.label() == b.spec.label()
        assert a.traces.keys() == b.traces.keys()
        for key in a.traces:
            x, y = a.traces[key], b.traces[key]
            assert x.shape == y.shape and np.array_equal(
                np.ascontiguousarray(x).view(np.uint8), np.ascontiguousarray(y).view(np.uint8)
            ), (
                a.spec.label(),
                key,
            )
        assert a.metrics["rmse_rad_all"] == b.metrics["rmse_rad_all"]
        # Each ran the whole second and tracked: measured 2026-12-18, 1.1e-3 (st_smc) to
        # 8.2e-3 rad (pid), and 4.4e-2 rad for the weak PD without gravity; a run corrupted by
        # another's callback reached hundreds of rad (issue 24). Bound: twice the largest.
        assert a.metrics["rmse_rad_all"] < 0.09, a.spec.label()


def test_a_failing_run_in_one_thread_leaves_the_others_alone() -> None:
    class Raises:
        name = "raises_late"

        def __call__(self, obs: tm.Observation) -> np.ndarray:
            if obs.t >= 0.2:
                raise RuntimeError("late")
            return np.zeros(3)

    alone = _run(("msmc", "dis1", 0))
    with ThreadPoolExecutor(max_workers=2) as pool:
        bad = pool.submit(lambda: tm.simulate(Raises(), duration=DURATION))
        good = pool.submit(_run, ("msmc", "dis1", 0))
        with pytest.raises(tm.SimulationError, match="raised RuntimeError: late at t = 0.200 s"):
            bad.result()
        assert np.array_equal(good.result().traces["tau"], alone.traces["tau"])
    assert mujoco.get_mjcb_control() is None


class Slow:
    """A Python law that takes 2 ms a tick: slower than real time."""

    name = "slow_pd"

    def __call__(self, obs: tm.Observation) -> np.ndarray:
        import time

        time.sleep(0.002)
        return -20.0 * obs.e - 0.2 * obs.e_dot


def test_a_run_slower_than_real_time_shows_its_progress(monkeypatch, capsys) -> None:
    from trimule_mj.sim import stepping

    monkeypatch.setattr(stepping, "PROGRESS_AFTER_S", 0.05)
    tm.simulate(Slow(), duration=0.2, progress=True)
    shown = capsys.readouterr().err
    assert "slow_pd-dis1-seed0 (simulated s)" in shown and "real time" in shown
    assert "left" in shown and "0.20 s" in shown
    tm.simulate(Slow(), duration=0.2)  # stderr is no terminal here: quiet
    tm.simulate(Slow(), duration=0.2, progress=False)
    assert capsys.readouterr().err == ""
    tm.simulate("msmc", duration=0.2, progress=True)  # faster than real time: quiet
    assert capsys.readouterr().err == ""
