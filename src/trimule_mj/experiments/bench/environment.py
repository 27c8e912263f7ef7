"""(h) The Gymnasium environment's step, one control tick a step."""

from __future__ import annotations

import numpy as np

from trimule_mj.experiments.bench.common import best_of


def env_costs(duration: float, repeats: int) -> dict[str, float]:
    """(h) The Gymnasium environment (:mod:`trimule_mj.envs`): best us per ``step`` over an
    episode of ``duration`` s with MSMC's torque and a zero residual (``residual_to="msmc"``;
    the same bits as the native run), and the steps per second on this one core."""
    from trimule_mj.envs.tracking import TrackingEnv

    env = TrackingEnv("dis1", residual_to="msmc", duration=duration)
    zero = np.zeros(3)

    def episode() -> int:
        env.reset(seed=0)
        n, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(zero)
            n, done = n + 1, terminated or truncated
        return n

    steps = episode()  # loads the kernels
    best = best_of(episode, repeats)
    return {"us_per_step": 1e6 * best / steps, "steps_per_s": steps / best, "steps": steps}
