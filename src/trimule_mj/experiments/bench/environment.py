"""(h) The Gymnasium environment's step: one control tick a step, and k ticks a step."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

HELD_TICKS = 10
"""The held measurement's ``ticks_per_step``: a 100 Hz learner on the 1 kHz loop."""


def env_costs(
    duration: float, repeats: int, ticks_per_step: tuple[int, ...] = (1, HELD_TICKS)
) -> dict[int, dict[str, Any]]:
    """(h) The Gymnasium environment (:mod:`trimule_mj.envs`) at each ``ticks_per_step``:
    best us per ``step`` and per tick over an episode of ``duration`` s with MSMC's torque and
    a zero residual (``residual_to="msmc"``; the same bits as the native run at any k), and
    the steps and ticks per second on this one core. The k's episodes are interleaved, repeat
    by repeat, so that each k meets the same machine."""
    from trimule_mj.envs.tracking import TrackingEnv

    zero = np.zeros(3)
    envs = {
        k: TrackingEnv("dis1", residual_to="msmc", duration=duration, ticks_per_step=k)
        for k in ticks_per_step
    }

    def episode(env: TrackingEnv) -> tuple[int, int]:
        env.reset(seed=0)
        steps = ticks = 0
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(zero)
            steps, ticks, done = steps + 1, ticks + info["ticks"], terminated or truncated
        return steps, ticks

    counts = {k: episode(env) for k, env in envs.items()}  # loads the kernels
    best = dict.fromkeys(envs, float("inf"))
    for _ in range(repeats):
        for k, env in envs.items():
            t0 = time.perf_counter()
            episode(env)
            best[k] = min(best[k], time.perf_counter() - t0)
    return {
        k: {
            "ticks_per_step": k,
            "us_per_step": 1e6 * best[k] / steps,
            "us_per_tick": 1e6 * best[k] / ticks,
            "steps_per_s": steps / best[k],
            "ticks_per_s": ticks / best[k],
            "steps": steps,
        }
        for k, (steps, ticks) in counts.items()
    }
