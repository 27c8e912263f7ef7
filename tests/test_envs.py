"""The Gymnasium environment: the same bits as tm.simulate, Gymnasium's own checker, seeding,
vectorised processes, failures and outputs."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trimule_mj as tm
from trimule_mj.control import bundled_gains
from trimule_mj.envs import ENV_ID, TrackingEnv, observation
from trimule_mj.path.programs import bundled_program_path

TRACES = ("theta", "theta_dot", "tau", "qpos", "e", "e_dot", "s", "epsilon")


def _episode(env: gym.Env, seed: int, act) -> tuple[list[np.ndarray], dict]:
    obs, _ = env.reset(seed=seed)
    seen, info, done = [obs], {}, False
    while not done:
        obs, _, terminated, truncated, info = env.step(act(obs))
        seen.append(obs)
        done = terminated or truncated
    return seen, info


@pytest.mark.parametrize("drive", [None, "servo"])
def test_a_zero_residual_to_msmc_is_simulate_msmc_bit_for_bit(drive) -> None:
    duration = 0.4 if drive is None else 0.15
    env = gym.make(ENV_ID, disturbance="dis1", residual_to="msmc", duration=duration, drive=drive)
    _, info = _episode(env, 3, lambda obs: np.zeros(3))
    ours = env.unwrapped.result
    ref = tm.simulate("msmc", disturbance="dis1", seed=3, duration=duration, drive=drive)
    for key in TRACES:
        np.testing.assert_array_equal(ours.traces[key], ref.traces[key], err_msg=key)
    assert info["metrics"]["rmse_rad_all"] == ref.metrics["rmse_rad_all"]
    timing = ("wall_time_s", "realtime_factor", "stepping_wall_s", "setup_wall_s", "startup_s")
    assert {k for k in ref.metrics if k not in timing} <= set(info["metrics"])


@pytest.mark.parametrize("drive", [None, "servo"])
def test_a_residual_to_the_cascade_acts_on_either_drive(drive) -> None:
    # Zero: simulate's cascade bit for bit; 0.5 N m: the torque it first acts in (tick 0 on
    # the ideal drive, tick 1 behind the servo drive's delay, from the same state) is 0.5 N m
    # higher, on the servo drive through the torque feedforward its velocity loop adds.
    duration = 0.05
    env = TrackingEnv("dis1", residual_to="cascade", duration=duration, drive=drive)
    _episode(env, 3, lambda obs: np.zeros(3))
    ref = tm.simulate("cascade", disturbance="dis1", seed=3, duration=duration, drive=drive)
    for key in TRACES:
        np.testing.assert_array_equal(env.result.traces[key], ref.traces[key], err_msg=key)
    _episode(env, 3, lambda obs: np.full(3, 0.5))
    moved = env.result.traces["tau"][:, :3] - ref.traces["tau"][:, :3]
    first = 0 if drive is None else 1
    np.testing.assert_allclose(moved[first], 0.5, rtol=0, atol=1e-12)
    assert np.all(moved[:first] == 0.0)


@pytest.mark.parametrize("drive", [None, "servo"])
def test_four_ticks_a_step_hold_a_zero_residual_and_give_simulate_bit_for_bit(drive) -> None:
    duration = 0.4 if drive is None else 0.15  # 400 ticks, and 150: a last step of 2
    env = TrackingEnv("dis1", residual_to="msmc", duration=duration, drive=drive, ticks_per_step=4)
    env.reset(seed=3)
    rewards, ticks, done = [], [], False
    while not done:
        _, reward, terminated, truncated, info = env.step(np.zeros(3))
        rewards.append(reward)
        ticks.append(info["ticks"])
        done = terminated or truncated
    assert truncated and not terminated
    ours = env.unwrapped.result
    ref = tm.simulate("msmc", disturbance="dis1", seed=3, duration=duration, drive=drive)
    for key in TRACES:
        np.testing.assert_array_equal(ours.traces[key], ref.traces[key], err_msg=key)
    n = len(ref.traces["t"])
    assert len(rewards) == math.ceil(n / 4) and sum(ticks) == n
    assert ticks[:-1] == [4] * (len(ticks) - 1) and ticks[-1] == n - 4 * (len(ticks) - 1)
    # Each tick's reward is -|e|^2 at the observation after it (the last tick's: the last one
    # sensed), and a step's the sum of its ticks'.
    e = ref.traces["e"][:, :3]
    per_tick = [-float(e[min(i + 1, n - 1)] @ e[min(i + 1, n - 1)]) for i in range(n)]
    assert rewards == [sum(per_tick[i : i + 4], 0.0) for i in range(0, n, 4)]


def test_a_held_custom_reward_sees_each_ticks_observation() -> None:
    env = TrackingEnv("dis1", duration=0.01, reward=lambda o, a: float(o.t), ticks_per_step=4)
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(3))
    assert info["tick"] == 0 and info["ticks"] == 4 and info["t"] == pytest.approx(0.004)
    assert reward == pytest.approx(0.001 + 0.002 + 0.003 + 0.004)


def test_a_held_action_stops_at_the_failed_tick_with_the_same_reason() -> None:
    push = np.array([20.0, -20.0, 20.0])
    seen = []
    for k in (1, 10):
        env = TrackingEnv("dis0", duration=2.0, ticks_per_step=k)
        _, info = _episode(env, 0, lambda obs: push)
        seen.append((info["failure"], info["tick"] + info["ticks"]))
    assert "diverged" in seen[0][0] and seen[1] == seen[0]


def test_msmc_torques_from_each_observation_give_simulate_msmc() -> None:
    law, _ = bundled_gains("msmc").build()
    law.reset()
    env = gym.make(ENV_ID, disturbance="dis2", model_terms=True, duration=0.4)
    assert env.observation_space.shape == (44,)
    _episode(env, 5, lambda obs: law(observation(obs)))
    ours = env.unwrapped.result
    ref = tm.simulate("msmc", disturbance="dis2", seed=5, duration=0.4)
    for key in ("theta", "theta_dot", "tau", "qpos", "e"):
        np.testing.assert_allclose(ours.traces[key], ref.traces[key], rtol=0, atol=1e-12)
    # ... and the torque matters: a residual of +1 N m on theta_1 moves the run.
    env = gym.make(ENV_ID, disturbance="dis2", residual_to="msmc", duration=0.4)
    _episode(env, 5, lambda obs: np.array([1.0, 0.0, 0.0]))
    assert np.max(np.abs(env.unwrapped.result.traces["theta"] - ref.traces["theta"])) > 1e-4


def test_gymnasiums_checker_passes() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its advice on unbounded and unnormalised Boxes
        check_env(TrackingEnv(duration=0.05), skip_render_check=True)
        check_env(
            TrackingEnv(duration=0.05, residual_to="st_smc", model_terms=True),
            skip_render_check=True,
        )
        check_env(TrackingEnv(duration=0.05, ticks_per_step=10), skip_render_check=True)


def test_seeding_is_deterministic() -> None:
    env = TrackingEnv("dis1", residual_to="pid", duration=0.05)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(50, 3))
    runs = []
    for seed in (7, 7, 8):
        env.reset(seed=seed)
        runs.append(np.array([env.step(a)[0] for a in actions]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])  # another seed, another noise
    # Without a seed the environment's own generator picks one, reproducibly after a seed.
    env.reset(seed=11)
    first = env.reset()[0], [env.step(a)[0] for a in actions[:5]]
    env.reset(seed=11)
    again = env.reset()[0], [env.step(a)[0] for a in actions[:5]]
    np.testing.assert_array_equal(np.array(first[1]), np.array(again[1]))


def test_four_environments_in_processes() -> None:
    envs = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="async", duration=0.02)
    try:
        obs, _ = envs.reset(seed=[0, 1, 2, 3])
        assert obs.shape == (4, 23)
        for _ in range(25):  # past the end: the vector resets the finished episodes itself
            obs, reward, terminated, truncated, info = envs.step(np.zeros((4, 3)))
        assert np.all(np.isfinite(reward)) and not terminated.any()
    finally:
        envs.close()
    # Held for 3 ticks: 7 steps an episode (the last of 2 ticks), the option passed through.
    envs = gym.make_vec(
        ENV_ID, num_envs=2, vectorization_mode="async", duration=0.02, ticks_per_step=3
    )
    try:
        envs.reset(seed=[0, 1])
        ticks = []
        for _ in range(7):
            obs, reward, terminated, truncated, info = envs.step(np.zeros((2, 3)))
            ticks.append(info["ticks"].tolist())
        assert ticks == [[3, 3]] * 6 + [[2, 2]] and truncated.all() and not terminated.any()
        assert obs.shape == (2, 23) and np.all(np.isfinite(reward))
    finally:
        envs.close()


def test_divergence_terminates_with_the_packages_reason() -> None:
    env = TrackingEnv("dis0", duration=2.0)
    _, info = _episode(env, 0, lambda obs: np.array([20.0, -20.0, 20.0]))
    assert "diverged" in info["failure"] and "beyond 50.0 rad" in info["failure"]
    with pytest.raises(tm.InputError, match="after the episode ended"):
        env.step(np.zeros(3))


def test_the_end_of_the_path_truncates_with_the_metrics_and_a_recording(tmp_path) -> None:
    rrd = tmp_path / "episode.rrd"
    env = TrackingEnv("dis1", residual_to="msmc", duration=0.1, record=rrd)
    obs, info = _episode(env, 0, lambda obs: np.zeros(3))
    assert len(obs) == 101 and info["metrics"]["sim_time_s"] == pytest.approx(0.1)
    env.close()
    assert rrd.is_file() and rrd.stat().st_size > 10_000


def test_a_part_program_and_a_custom_reward() -> None:
    program = bundled_program_path("five_axis.nc")
    env = TrackingEnv(
        "dis1", path=program, residual_to="msmc", duration=0.05, reward=lambda o, a: float(o.t)
    )
    env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(3))
    assert reward == pytest.approx(0.001)
    assert env.unwrapped.trajectory.blocks  # the program, placed and timed


def test_bad_arguments_are_refused_before_any_run() -> None:
    with pytest.raises(tm.InputError, match="residual_to = 'nope'"):
        TrackingEnv(residual_to="nope")
    with pytest.raises(tm.InputError, match="render_mode"):
        TrackingEnv(render_mode="human")
    with pytest.raises(tm.InputError, match="does not evaluate the analytic model"):
        TrackingEnv(residual_to="pid", model_terms=True)
    with pytest.raises(tm.InputError, match="disturbance"):
        TrackingEnv(disturbance="dis9")
    for bad in (0, -2, 2.5, True, "4"):
        with pytest.raises(tm.InputError, match=f"ticks_per_step = {bad!r}: expected a whole"):
            TrackingEnv(ticks_per_step=bad)
    env = TrackingEnv(duration=0.05)
    with pytest.raises(tm.InputError, match="before reset"):
        env.step(np.zeros(3))
    env.reset(seed=0)
    for bad in ([1.0, 2.0], [np.nan, 0, 0]):
        with pytest.raises(tm.InputError, match="expected 3 finite motor torques"):
            env.step(bad)
    with pytest.raises(tm.InputError, match="seed"):
        env.reset(seed=-1)


RENDER = """
import numpy as np
from trimule_mj.envs import TrackingEnv
env = TrackingEnv(duration=0.01, render_mode="rgb_array", width=160, height=120)
env.reset(seed=0)
frame = env.render()
assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 1.0
print("rendered")
"""


def test_rgb_array_frames_where_the_machine_can_render() -> None:
    probe = "import mujoco; mujoco.GLContext(8, 8).make_current()"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    if subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True).returncode:
        pytest.skip(f"no OpenGL context for MuJoCo here (MUJOCO_GL={env['MUJOCO_GL']})")
    done = subprocess.run(
        [sys.executable, "-c", RENDER], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0 and "rendered" in done.stdout, done.stderr


def test_the_learning_example_says_so_without_its_extra() -> None:
    import importlib.util
    from pathlib import Path

    if importlib.util.find_spec("stable_baselines3") is not None:
        pytest.skip("the rl extra is installed here")
    script = Path(__file__).resolve().parents[1] / "scripts" / "learn_residual.py"
    done = subprocess.run(
        [sys.executable, str(script), "--quick"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 2 and 'pip install -e ".[rl]"' in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_a_residual_bound_sets_the_action_space() -> None:
    env = TrackingEnv(residual_to="msmc", duration=0.01, action_limit=0.5)
    assert env.action_space.high.tolist() == [0.5] * 3
    with pytest.raises(tm.InputError, match="action_limit = 50"):
        TrackingEnv(action_limit=50)
