"""Every agent evaluation knows, by name: ``AGENTS[name](run, cfg)`` gives a builder
``(sim, num_envs) -> (env, policy)`` for one run (a training seed's checkpoint, or a
scripted agent's seed). Adding an agent is one entry here.

* ``heuristic``, ``random``: scripted policies (``sda.agents.policies``), one run per seed;
* ``stage1``, ``stage1_zero_z``, ``stage2``: trained agents (``sda.models.loading``), one
  run per checkpoint.
"""

from __future__ import annotations

from collections.abc import Callable

from sda.agents.policies import SCRIPTED_POLICIES
from sda.config import EvalConfig
from sda.envs.torchrl_env import SocialNavTorchEnv
from sda.models.loading import AGENT_KINDS, load_agent

Builder = Callable  # (sim: SimConfig, num_envs: int) -> (env, policy)


def scripted(name: str):
    def load(run, cfg: EvalConfig) -> Builder:
        seed = int(run)

        def build(sim, num_envs):
            env = SocialNavTorchEnv(sim, num_envs, seed=seed)
            return env, SCRIPTED_POLICIES[name](env, seed)
        return build
    return load


def trained(kind: str):
    def load(run, cfg: EvalConfig) -> Builder:
        loaded = load_agent(run, kind, cfg.env, cfg.hold_every or None, transform_overrides=cfg.transforms.given())
        return lambda sim, num_envs: (loaded.make_env(sim, num_envs), loaded.policy)
    return load


AGENTS = {**{name: scripted(name) for name in SCRIPTED_POLICIES}, **{kind: trained(kind) for kind in AGENT_KINDS}}
TRAINED_AGENTS = tuple(AGENT_KINDS)
