"""Scripted agents as TorchRL policies, so evaluation and videos run every agent, scripted
or trained, through the same loop (``sda.envs.evaluation.evaluate_policy``).

A scripted policy is bound to the env it acts in: it reads that env's simulator (through
``base_env``), which is privileged (the map, the humanoid's true position); a learned
policy never does. Like any TorchRL policy, it writes ``"action"`` into the tensordict
it is called on, whose state is the simulator's state at that moment.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from sda.agents.heuristic import HeuristicExpert
from sda.envs.torchrl_env import base_env


class ScriptedPolicy(TensorDictModuleBase):
    in_keys = ["robot_pose"]  # read only to follow TorchRL's module protocol; the state comes from the simulator
    out_keys = ["action"]

    def __init__(self, env, seed: int = 0):
        super().__init__()
        self.sim = base_env(env).sim

    def actions(self) -> np.ndarray:
        """(num_envs, 2) actions in [-1, 1] for the simulator's current state."""
        raise NotImplementedError

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = torch.as_tensor(self.actions(), dtype=torch.float32, device=tensordict.device)
        tensordict.set("action", action.reshape(tensordict.batch_size + (2,)))
        return tensordict


class HeuristicPolicy(ScriptedPolicy):
    """The heuristic expert (``sda.agents.heuristic``), privileged: map and humanoid position."""

    def __init__(self, env, seed: int = 0):
        super().__init__(env, seed)
        self.expert = HeuristicExpert(self.sim)

    def actions(self) -> np.ndarray:
        return self.expert.act()


class RandomPolicy(ScriptedPolicy):
    """Uniform actions in [-1, 1], from a numpy stream seeded by ``seed``."""

    def __init__(self, env, seed: int = 0):
        super().__init__(env, seed)
        self.rng = np.random.default_rng(seed)

    def actions(self) -> np.ndarray:
        return self.rng.uniform(-1, 1, (self.sim.num_envs, 2))


SCRIPTED_POLICIES = {"heuristic": HeuristicPolicy, "random": RandomPolicy}
