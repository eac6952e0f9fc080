"""sb3-contrib's RecurrentPPO on SDA, unchanged: an LSTM policy over depth and the detector's boxes.

    pip install 'sda[sb3]'
    python examples/sb3_recurrent_ppo.py --total-timesteps 200000 --n-envs 8
    python examples/sb3_recurrent_ppo.py --env-id sda/SocialNavEasy-v0 --save ppo_easy

``sda.envs.sb3.sb3_vec_env`` is the SB3 ``VecEnv`` (one batched simulator for all
sub-envs); the policy is SB3's own ``MultiInputLstmPolicy`` with its defaults, seeing no
privileged input. The episode metrics (S, F, ES, ...) come in the infos of the step that
ends an episode; this script prints their means over the episodes it saw.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sb3_contrib import RecurrentPPO
from stable_baselines3.common.callbacks import BaseCallback

from sda.envs.sb3 import sb3_vec_env


class EpisodeMetrics(BaseCallback):
    """Collect ``episode_metrics`` from the infos of every step that ends an episode."""

    def __init__(self):
        super().__init__()
        self.episodes: list[dict] = []

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode_metrics" in info:
                self.episodes.append(info["episode_metrics"])
        return True


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default="sda/SocialNav-v0")
    p.add_argument("--total-timesteps", type=int, default=200_000)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--n-steps", type=int, default=128, help="steps per env per rollout")
    p.add_argument("--n-epochs", type=int, default=10, help="passes over each rollout (SB3's default)")
    p.add_argument("--batch-size", type=int, default=0, help="minibatch size (0: a quarter of a rollout)")
    p.add_argument("--max-steps", type=int, default=0, help="episode length (0: the task's own)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--save", default="", help="save the trained model to this path (SB3's zip)")
    return p.parse_args(argv)


def train(args) -> dict:
    env_kwargs = {"max_steps": args.max_steps} if args.max_steps else {}
    env = sb3_vec_env(args.env_id, n_envs=args.n_envs, seed=args.seed, **env_kwargs)
    batch_size = args.batch_size or args.n_steps * args.n_envs // 4
    model = RecurrentPPO("MultiInputLstmPolicy", env, n_steps=args.n_steps, batch_size=batch_size,
                         n_epochs=args.n_epochs, seed=args.seed, verbose=0, device="cpu")
    metrics = EpisodeMetrics()
    start = time.perf_counter()
    model.learn(args.total_timesteps, callback=metrics)
    seconds = time.perf_counter() - start
    if args.save:
        model.save(args.save)
    env.close()
    means = {k: float(np.nanmean([m[k] for m in metrics.episodes])) for k in ("S", "F", "ES")} \
        if metrics.episodes else {}
    return {"timesteps": model.num_timesteps, "episodes": len(metrics.episodes), "seconds": seconds,
            "frames_per_s": model.num_timesteps / seconds, **means}


if __name__ == "__main__":
    result = train(parse_args())
    print(" ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in result.items()))
