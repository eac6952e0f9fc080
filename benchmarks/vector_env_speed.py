"""Steps per second of the gymnasium vector env (one batched simulator) beside gymnasium's
``SyncVectorEnv`` over N single envs, for the same task, N and random actions.

    python benchmarks/vector_env_speed.py [--envs 8,32] [--steps 300] [--id sda/SocialNav-v0]

Both use same-step autoreset, so they play the same episodes step for step; each row
times ``steps`` calls of ``step`` after a reset (sub-env steps per second = calls x N /
seconds). Run it on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
from gymnasium.vector import AutoresetMode

import sda
from sda.train.logs import machine_description


def steps_per_second(env_id: str, num_envs: int, mode: str, steps: int) -> float:
    extra = {} if mode == "vector_entry_point" else {"vector_kwargs": {"autoreset_mode": AutoresetMode.SAME_STEP}}
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=mode, **extra)
    envs.reset(seed=0)
    envs.action_space.seed(0)
    actions = [envs.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        envs.step(action)
    seconds = time.perf_counter() - start
    envs.close()
    return steps * num_envs / seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", default="8,32", help="numbers of sub-envs, comma-separated")
    parser.add_argument("--steps", type=int, default=300, help="step calls timed per row")
    parser.add_argument("--id", default=sda.ENV_ID, help="a registered id")
    args = parser.parse_args()
    print(f"{machine_description()}; {args.id}, {args.steps} step calls per row, random actions")
    results = {}
    for n in (int(v) for v in args.envs.split(",")):
        vector = steps_per_second(args.id, n, "vector_entry_point", args.steps)
        sync = steps_per_second(args.id, n, "sync", args.steps)
        results[n] = {"vector_entry_point": round(vector), "sync": round(sync)}
        print(f"N={n:3d}  vector_entry_point {vector:7.0f} steps/s   SyncVectorEnv {sync:7.0f} steps/s   "
              f"= {vector / sync:.2f} x", flush=True)
    print(json.dumps(results))


if __name__ == "__main__":
    main()
