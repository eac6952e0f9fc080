"""Trained agents for evaluation, rebuilt from their checkpoints.

* ``stage1``: the stage-1 policy with its privileged input (z = mu(trajectory), or hGPS);
* ``stage1_zero_z``: the same network with z set to zeros: the "no adaptation" control;
* ``stage2``: the stage-1 policy driven by the adapter's z_hat: no privileged input.

Each comes with the env it was trained on (transform stack and recurrent-state primers),
pointed at the evaluation's scenes, and is checked against the evaluation config.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import torch
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule, TensorDictSequential

from sda.models.adapter import Adapter
from sda.models.config import ModelConfig
from sda.models.policy import build_agent
from sda.models.stage2 import build_stage2_agent
from sda.sim.config import SimConfig
from sda.train.checkpoint import config_differences, load_checkpoint, resolve_checkpoint
from sda.train.config import Stage2Config
from sda.train.stage1 import obs_shape
from sda.transforms.stack import TransformsConfig, make_env

TRAINED_AGENTS = ("stage1", "stage1_zero_z", "stage2")
ENV_KEYS = {"env": ("cameras", "depth_width", "depth_height", "hfov_deg", "max_depth")}


@dataclass
class TrainedAgent:
    policy: ProbabilisticTensorDictSequential
    transforms: TransformsConfig
    primers: list
    checkpoint: Path

    def make_env(self, sim: SimConfig, num_envs: int, seed: int = 0, device: str = "cpu"):
        return make_env(num_envs, sim, self.transforms, seed, device, primers=self.primers)


def load_trained_agent(kind: str, path, sim: SimConfig, hold_every: int | None = None) -> TrainedAgent:
    if kind not in TRAINED_AGENTS:
        raise ValueError(f"agent={kind!r} is not a trained agent; expected one of {TRAINED_AGENTS}")
    file = resolve_checkpoint(path, "checkpoints")
    state = load_checkpoint(file)
    saved = state["config"]
    diffs = config_differences(saved, {"env": sim.to_dict()}, ENV_KEYS)
    if diffs:
        raise ValueError(f"checkpoint {file} was trained with other sensors: " + "; ".join(diffs))
    model = ModelConfig(**saved["model"])
    transforms = TransformsConfig(**saved["transforms"])
    has_adapter = "adapter" in state
    if kind == "stage2" and not has_adapter:
        raise ValueError(f"agent=stage2 needs a stage-2 checkpoint; {file} holds no adapter (a stage-1 run?)")
    if kind != "stage2" and has_adapter:
        raise ValueError(f"agent={kind} needs a stage-1 checkpoint; {file} is a stage-2 one (use agent=stage2)")
    if kind == "stage2":
        stage2 = Stage2Config(**saved["stage2"])
        transforms = dataclasses.replace(transforms, action_history=stage2.history)
    agent = build_agent(model, obs_shape(sim, transforms))
    agent.modules.load_state_dict(state["model"])
    if kind == "stage1":
        return TrainedAgent(agent.actor, transforms, [agent.make_primer()], file)
    if kind == "stage1_zero_z":
        if not model.uses_traj:
            raise ValueError(f"agent=stage1_zero_z needs a model with a trajectory latent; {file} has "
                             f"privileged={model.privileged!r}")
        mu, inputs, core = list(agent.common.module)
        zero = TensorDictModule(torch.zeros_like, in_keys=["z"], out_keys=["z"])
        policy = ProbabilisticTensorDictSequential(TensorDictSequential(mu, zero, inputs, core), agent.policy_head)
        return TrainedAgent(policy, transforms, [agent.make_primer()], file)
    adapter = Adapter(stage2.history, model.perception_dim, 2, model.latent_dim, stage2.width, stage2.depth)
    adapter.load_state_dict(state["adapter"])
    s2 = build_stage2_agent(agent, adapter, "z_hat", hold_every or stage2.hold_every)
    return TrainedAgent(s2.policy, transforms, s2.primers, file)
