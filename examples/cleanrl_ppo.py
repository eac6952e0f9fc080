"""PPO on SDA's gymnasium vector env, written the way CleanRL's single-file ``ppo.py`` is:
one script, no framework, ``gym.make_vec`` in, a policy out.

    python examples/cleanrl_ppo.py --total-timesteps 200000 --num-envs 16
    python examples/cleanrl_ppo.py --vectorization sync       # the same loop on SyncVectorEnv

The loop is CleanRL's (rollout of ``num_steps`` per env, GAE, clipped PPO over shuffled
minibatches); only the network is ours: two small MLPs over the depth image and the
share of humanoid pixels per camera. The agent sees no privileged input. ``next_done`` comes
from ``terminations | truncations``: with the vector env's same-step autoreset, the
observation after a done is already the next episode's first.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from torch import nn

import sda  # noqa: F401  (registers the ids)

HUMANOID_ID = 3  # sda.sim.raycast.HIT_HUMANOID: a pixel that hit the target humanoid (humanoid 0)


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default="sda/SocialNav-v0")
    p.add_argument("--vectorization", default="vector_entry_point", choices=["vector_entry_point", "sync"])
    p.add_argument("--total-timesteps", type=int, default=200_000)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--num-steps", type=int, default=64, help="steps per env per rollout")
    p.add_argument("--max-steps", type=int, default=0, help="episode length (0: the task's own)")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--update-epochs", type=int, default=4)
    p.add_argument("--num-minibatches", type=int, default=4)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--seed", type=int, default=1)
    return p.parse_args(argv)


def make_envs(args):
    kwargs = {"max_steps": args.max_steps} if args.max_steps else {}
    if args.vectorization == "sync":
        kwargs["vector_kwargs"] = {"autoreset_mode": AutoresetMode.SAME_STEP}
    return gym.make_vec(args.env_id, num_envs=args.num_envs, vectorization_mode=args.vectorization, **kwargs)


def to_tensor(obs) -> torch.Tensor:
    """Depth (N, cameras, H, W) in metres and the share of humanoid pixels, flattened."""
    depth = torch.as_tensor(obs["depth"]) / 10.0
    seen = torch.as_tensor(obs["hit_id"] == HUMANOID_ID, dtype=torch.float32).mean(dim=(-1, -2))
    return torch.cat([depth.flatten(1), seen], dim=1)


class Agent(nn.Module):
    def __init__(self, obs_dim: int, action_dim: int):
        super().__init__()
        self.critic = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 1))
        self.actor_mean = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, action_dim))
        self.actor_logstd = nn.Parameter(torch.zeros(1, action_dim))

    def get_value(self, x):
        return self.critic(x)

    def get_action_and_value(self, x, action=None):
        mean = self.actor_mean(x)
        dist = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


def train(args) -> dict:
    """Run PPO; returns the mean episode return of the first and the last quarter of training."""
    torch.manual_seed(args.seed)
    envs = make_envs(args)
    next_obs, _ = envs.reset(seed=args.seed)
    envs.action_space.seed(args.seed)
    next_x = to_tensor(next_obs)
    agent = Agent(next_x.shape[1], envs.single_action_space.shape[0])
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    n, steps = args.num_envs, args.num_steps
    batch_size = n * steps
    minibatch_size = batch_size // args.num_minibatches
    obs = torch.zeros((steps, n, next_x.shape[1]))
    actions = torch.zeros((steps, n) + envs.single_action_space.shape)
    logprobs, rewards, dones, values = (torch.zeros((steps, n)) for _ in range(4))
    next_done = torch.zeros(n)
    returns_seen, episode_return = [], np.zeros(n)
    iterations = max(args.total_timesteps // batch_size, 1)
    start = time.perf_counter()
    for iteration in range(iterations):
        for step in range(steps):
            obs[step], dones[step] = next_x, next_done
            with torch.no_grad():
                action, logprob, _, value = agent.get_action_and_value(next_x)
            values[step], actions[step], logprobs[step] = value.flatten(), action, logprob
            next_obs, reward, terminations, truncations, _ = envs.step(action.clamp(-1, 1).numpy())
            done = np.logical_or(terminations, truncations)
            episode_return += reward
            returns_seen += [(iteration, r) for r in episode_return[done]]
            episode_return[done] = 0.0
            rewards[step] = torch.as_tensor(reward, dtype=torch.float32)
            next_x, next_done = to_tensor(next_obs), torch.as_tensor(done, dtype=torch.float32)
        with torch.no_grad():  # GAE, as CleanRL
            next_value = agent.get_value(next_x).reshape(1, -1)
            advantages = torch.zeros_like(rewards)
            lastgaelam = 0
            for t in reversed(range(steps)):
                nextnonterminal = 1.0 - (next_done if t == steps - 1 else dones[t + 1])
                nextvalues = next_value if t == steps - 1 else values[t + 1]
                delta = rewards[t] + args.gamma * nextvalues * nextnonterminal - values[t]
                advantages[t] = lastgaelam = delta + args.gamma * args.gae_lambda * nextnonterminal * lastgaelam
            returns = advantages + values
        b_obs, b_actions = obs.reshape(batch_size, -1), actions.reshape(batch_size, -1)
        b_logprobs, b_advantages = logprobs.reshape(-1), advantages.reshape(-1)
        b_returns = returns.reshape(-1)
        for _ in range(args.update_epochs):
            order = torch.randperm(batch_size)
            for lo in range(0, batch_size, minibatch_size):
                mb = order[lo:lo + minibatch_size]
                _, newlogprob, entropy, newvalue = agent.get_action_and_value(b_obs[mb], b_actions[mb])
                ratio = (newlogprob - b_logprobs[mb]).exp()
                mb_adv = (b_advantages[mb] - b_advantages[mb].mean()) / (b_advantages[mb].std() + 1e-8)
                pg_loss = torch.max(-mb_adv * ratio,
                                    -mb_adv * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()
                v_loss = 0.5 * ((newvalue.flatten() - b_returns[mb]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
    envs.close()
    seconds = time.perf_counter() - start
    quarter = max(iterations // 4, 1)
    first = [r for it, r in returns_seen if it < quarter]
    last = [r for it, r in returns_seen if it >= iterations - quarter]
    return {"steps_per_s": iterations * batch_size / seconds, "episodes": len(returns_seen),
            "first_quarter_return": float(np.mean(first)) if first else float("nan"),
            "last_quarter_return": float(np.mean(last)) if last else float("nan")}


if __name__ == "__main__":
    result = train(parse_args())
    print(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))
