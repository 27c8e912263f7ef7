"""Learn a residual torque on top of MSMC with Stable-Baselines3, then test it against MSMC.

The environment is ``trimule/STracking-v0`` (``trimule_mj.envs``) with ``residual_to="msmc"``:
the agent's action (N m, within +/- ``--limit``) is added to MSMC's own torque, and the reward
is the package's default, -sum(e_i^2) over the three motors (rad^2). PPO (PyTorch, on the CPU)
learns on ``--envs`` processes over episodes of ``--duration`` s along the S path under dis1,
with the observation and the reward normalised (VecNormalize). The learned residual is then run
on seeds the training never saw, each beside MSMC alone (a zero residual, which is
``tm.simulate("msmc")`` bit for bit) on the same disturbance draw, and the motor RMSEs are
compared with a paired t-test and Wilcoxon's signed-rank test (one-sided: does the residual
lower the RMSE?).

Needs the ``rl`` extra (``pip install -e ".[rl]"``: stable-baselines3 and PyTorch); without it
the script says so and exits 2. ``--quick`` learns for a few thousand steps on short episodes:
it proves the pipeline, not a result.

Units: torques N m, errors rad of motor angle, times s.

    python scripts/learn_residual.py --quick
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def _evaluate(model, normaliser, seeds, duration, limit):
    """Motor RMSE (rad) per seed of MSMC alone and of MSMC + the learned residual: over the
    whole episode and over its steady part (t >= 0.5 s, past the start transient), each (n, 2)."""
    import gymnasium as gym

    import trimule_mj.envs  # noqa: F401 - registers the environment

    alone, learned = [], []
    for seed in seeds:
        for policy, into in ((None, alone), (model, learned)):
            env = gym.make(
                "trimule/STracking-v0", residual_to="msmc", duration=duration, action_limit=limit
            )
            obs, _ = env.reset(seed=int(seed))
            done = False
            while not done:
                if policy is None:
                    action = np.zeros(3)
                else:
                    action, _ = policy.predict(normaliser.normalize_obs(obs), deterministic=True)
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            if terminated:
                raise SystemExit(f"evaluation run (seed {seed}) failed: {info['failure']}")
            m = info["metrics"]
            into.append((m["rmse_rad_all"], m.get("rmse_rad_all_steady", np.nan)))
            env.close()
    return np.array(alone), np.array(learned)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few thousand steps: the pipeline")
    parser.add_argument("--steps", type=int, default=None, help="training steps (default 200000)")
    parser.add_argument("--duration", type=float, default=None, help="episode length, s (2.0)")
    parser.add_argument("--envs", type=int, default=2, help="training environments (processes)")
    parser.add_argument("--limit", type=float, default=0.5, help="residual bound, N m (0.5)")
    parser.add_argument("--seeds", type=int, default=None, help="evaluation seeds (8)")
    parser.add_argument(
        "--eval-duration", type=float, default=None, help="evaluation episodes, s (--duration)"
    )
    args = parser.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize
    except ImportError as exc:
        print(
            f"learn_residual: error: stable-baselines3 is not installed ({exc}); "
            'install the extra with: pip install -e ".[rl]"',
            file=sys.stderr,
        )
        return 2
    from scipy import stats

    import trimule_mj.envs  # noqa: F401 - registers the environment

    steps = args.steps or (3000 if args.quick else 200_000)
    duration = args.duration or (0.5 if args.quick else 2.0)
    n_seeds = args.seeds or (2 if args.quick else 8)
    if steps < 1 or duration <= 0 or args.envs < 1 or n_seeds < 2 or args.limit <= 0:
        print(
            "learn_residual: error: steps, duration, envs, limit > 0 and seeds >= 2",
            file=sys.stderr,
        )
        return 2
    kwargs = {"residual_to": "msmc", "duration": duration, "action_limit": args.limit}
    from trimule_mj.envs import TrackingEnv

    venv = make_vec_env(
        TrackingEnv,  # the class, not the id: the worker processes import it themselves
        n_envs=args.envs,
        seed=1000,  # training seeds 1000, 1001, ...: the evaluation's 0..n-1 are unseen
        env_kwargs=kwargs,
        vec_env_cls=SubprocVecEnv if args.envs > 1 else None,
    )
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=256, seed=0, device="cpu", verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    learn_s = time.perf_counter() - t0
    venv.training = False
    evaluation = args.eval_duration or duration
    both_alone, both_learned = _evaluate(model, venv, range(n_seeds), evaluation, args.limit)
    venv.close()
    print(f"PPO, {steps} steps on {args.envs} environments in {learn_s:.1f} s")
    print(f"evaluation: {n_seeds} unseen seeds, {evaluation:g} s episodes, dis1, from rest")
    for column, what in ((0, "whole episode"), (1, "steady, t >= 0.5 s")):
        alone, learned = both_alone[:, column], both_learned[:, column]
        if np.isnan(alone).any():
            print(f"{what}: undefined (episodes of 0.5 s or less)")
            continue
        ratio = learned / alone
        print(f"motor RMSE over the {what}:")
        print(f"{'seed':>4} {'MSMC (rad)':>12} {'+ residual (rad)':>17} {'ratio':>7}")
        for seed, a, b, r in zip(range(n_seeds), alone, learned, ratio, strict=True):
            print(f"{seed:>4} {a:12.6e} {b:17.6e} {r:7.4f}")
        t_test = stats.ttest_rel(learned, alone, alternative="less")
        line = (
            f"mean ratio {ratio.mean():.4f}; paired t-test (the residual lowers the RMSE): "
            f"p = {t_test.pvalue:.3g}"
        )
        if n_seeds >= 6:
            line += (
                f"; Wilcoxon: p = {stats.wilcoxon(learned, alone, alternative='less').pvalue:.3g}"
            )
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
