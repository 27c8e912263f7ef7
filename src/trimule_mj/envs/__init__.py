"""Gymnasium environments of the TriMule plant (``import trimule_mj.envs`` registers them).

``trimule/STracking-v0``: :class:`~trimule_mj.envs.tracking.TrackingEnv`, the closed loop of
:func:`trimule_mj.simulate` with the law outside, one 1 kHz control tick per step (or
``ticks_per_step=k`` ticks, the action held)::

    import gymnasium as gym
    import trimule_mj.envs  # noqa: F401 - registers trimule/STracking-v0

    env = gym.make("trimule/STracking-v0", disturbance="dis1", residual_to="msmc")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0.0)
"""

from __future__ import annotations

import gymnasium as gym

from trimule_mj.envs.tracking import TrackingEnv, observation, tracking_reward

ENV_ID = "trimule/STracking-v0"
"""The registered id of :class:`TrackingEnv`."""

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="trimule_mj.envs.tracking:TrackingEnv")

__all__ = ["ENV_ID", "TrackingEnv", "observation", "tracking_reward"]
