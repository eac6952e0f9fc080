"""What a stage-1 policy does with what it sees: its deterministic action on test episodes.

    python -m sda.eval.actions RUN [RUN ...] --episodes 8 --steps 600

For each run: the mean and the spread (standard deviation over every step of every
episode) of the deterministic (linear, angular) command, and the share of steps with a
saturated command (|a| > 0.95). A policy that uses its observations varies its command as
they change; one whose spread is near 0 drives one fixed arc whatever it sees. That is how
the Baseline without privileged input fails on ``env=search`` (docs/results.md): a
constant turn at 5.12M frames, then, as the TanhNormal's entropy bonus pulls the command's
location towards 0, a robot that barely moves at 10.24M.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sda.envs.torchrl_env import base_env
from sda.models.loading import SENSOR_SETTINGS, load_agent
from sda.resources import env_preset
from sda.sim.config import make_config

SATURATED = 0.95  # |command| above this counts as saturated (tanh's flat end)


def action_statistics(run, episodes: int = 8, steps: int = 600, preset: str = "search", split: str = "test") -> dict:
    """The deterministic command of ``run``'s stage-1 policy over the first ``steps`` steps
    of test episodes 0..episodes-1 (one sub-env each) of the ``preset`` task."""
    agent = load_agent(run, "stage1")
    sensors = {key: agent.config["env"][key] for key in SENSOR_SETTINGS["env"]}  # the ones it was trained with
    sim = dataclasses.replace(make_config(**env_preset(preset), **sensors), split=split)
    env = agent.make_env(sim, episodes)
    try:
        base_env(env).queue_episodes(range(episodes))
        actions = []
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            td = env.reset()
            for _ in range(steps):
                step, td = env.step_and_maybe_reset(agent.policy(td))
                actions.append(step["action"].float().numpy())
    finally:
        env.close()
    a = np.stack(actions).reshape(-1, 2)  # (steps x episodes, linear/angular)
    return {"mean": a.mean(0), "spread": a.std(0), "saturated": (np.abs(a) > SATURATED).mean(0)}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sda.eval.actions", description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="stage-1 run directories or checkpoint files")
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--env", default="search", help="the task preset (conf/env/NAME.yaml)")
    args = parser.parse_args(argv)
    print("| run | mean linear | mean angular | spread linear | spread angular | saturated linear "
          "| saturated angular |\n|---|---|---|---|---|---|---|")
    for run in args.runs:
        s = action_statistics(run, args.episodes, args.steps, args.env)
        print(f"| {run} | " + " | ".join(f"{v:.3f}" for v in (*s["mean"], *s["spread"], *s["saturated"])) + " |")


if __name__ == "__main__":
    main()
