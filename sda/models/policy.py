"""The stage-1 agent: z_t = mu(e_{t-N:t-1}),  a_t = pi(x_t, a_{t-1}, z_t).

Built from TorchRL/tensordict modules so collectors, GAE and ``ClipPPOLoss`` use it as
they use their own examples' agents:

    [traj: "human_traj" -> "z"]  ->  inputs: depth, bbox, prev_action, (z), (hgps) -> "features"
    -> recurrent core (LSTMModule / GRUModule): "features" -> "embed"
    -> actor head: "embed" -> TanhNormal over the two velocities;  critic head: "embed" -> "state_value"

The trajectory encoder is its own module writing "z", so stage 2 can put the adapter in
its place. Baseline + Proximity adds auxiliary risk and compass heads on "embed", used
only by the loss.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import (ActorValueOperator, GRUModule, LSTMModule, ProbabilisticActor, TanhNormal,
                             ValueOperator)

from sda.models.config import ModelConfig
from sda.models.encoders import MLPTrajectoryEncoder, PerceptionEncoder, TransformerTrajectoryEncoder

POSITION_SCALE = 0.1  # metres -> tens of metres: apartments are ~10 m across
HGPS_FEATURES = 3  # distance, cos(bearing), sin(bearing)


@dataclass(frozen=True)
class ObsShape:
    """What the encoders must know about the observations."""

    cameras: int
    height: int
    width: int
    traj_length: int
    action_dim: int = 2


class PolicyInputs(nn.Module):
    """Perception features, previous action and the privileged inputs, as one vector."""

    def __init__(self, cfg: ModelConfig, obs: ObsShape):
        super().__init__()
        self.cfg = cfg
        self.perception = PerceptionEncoder(obs.cameras, obs.height, obs.width, cfg.cnn_channels, cfg.perception_dim)
        extra = obs.action_dim + (cfg.latent_dim if cfg.uses_traj else 0) + (HGPS_FEATURES if cfg.uses_hgps else 0)
        self.fuse = nn.Sequential(nn.Linear(cfg.perception_dim + extra, cfg.hidden_size), nn.ReLU())

    def forward(self, depth, bbox, prev_action, *privileged):
        perception = self.perception(depth, bbox)
        parts = [perception, prev_action]
        rest = list(privileged)
        if self.cfg.uses_traj:
            parts.append(rest.pop(0))
        if self.cfg.uses_hgps:
            hgps = rest.pop(0)
            parts += [hgps[..., :1] * POSITION_SCALE, torch.cos(hgps[..., 1:2]), torch.sin(hgps[..., 1:2])]
        return self.fuse(torch.cat(parts, dim=-1)), perception


class ScaledEncoder(nn.Module):
    """Applies a trajectory encoder to positions rescaled to tens of metres."""

    def __init__(self, encoder: nn.Module):
        super().__init__()
        self.encoder = encoder

    def forward(self, traj):
        return self.encoder(traj * POSITION_SCALE)


class ProximityHeads(nn.Module):
    """Risk (is the humanoid outside the 1-2 m band?) and compass (its bearing as cos, sin)."""

    def __init__(self, hidden: int):
        super().__init__()
        self.risk = nn.Linear(hidden, 1)
        self.compass = nn.Linear(hidden, 2)

    def forward(self, embed):
        return self.risk(embed), self.compass(embed)


@dataclass
class Agent:
    actor: ProbabilisticActor  # observations -> action (through the common trunk)
    critic: ValueOperator  # observations -> state value (through the common trunk)
    value_head: ValueOperator  # "embed" -> state value, for a loss that already ran the actor
    policy_head: ProbabilisticActor  # "embed" -> action distribution
    common: TensorDictSequential  # [mu], inputs, core
    core: nn.Module
    proximity: TensorDictModule | None
    modules: nn.ModuleDict  # everything trainable, for optimisers and checkpoints

    def make_primer(self):
        """The env transform that creates and resets the recurrent state per sub-env."""
        return self.core.make_tensordict_primer()


def trajectory_encoder(cfg: ModelConfig, length: int) -> nn.Module:
    if cfg.traj_encoder == "mlp":
        return ScaledEncoder(MLPTrajectoryEncoder(length, cfg.traj_hidden, cfg.latent_dim))
    return ScaledEncoder(TransformerTrajectoryEncoder(length, cfg.traj_hidden, cfg.latent_dim))


def build_agent(cfg: ModelConfig, obs: ObsShape) -> Agent:
    cfg.validate()
    if cfg.uses_traj and obs.traj_length < 1:
        raise ValueError(f"model.privileged={cfg.privileged!r} needs a trajectory: set transforms.traj_length >= 1")
    parts = []
    modules = nn.ModuleDict()
    input_keys = ["depth", "bbox", "prev_action"]
    if cfg.uses_traj:
        modules["mu"] = trajectory_encoder(cfg, obs.traj_length)
        parts.append(TensorDictModule(modules["mu"], in_keys=["human_traj"], out_keys=["z"]))
        input_keys.append("z")
    if cfg.uses_hgps:
        input_keys.append("hgps")
    modules["inputs"] = PolicyInputs(cfg, obs)
    parts.append(TensorDictModule(modules["inputs"], in_keys=input_keys, out_keys=["features", "perception"]))
    core_cls = LSTMModule if cfg.core == "lstm" else GRUModule
    core = core_cls(input_size=cfg.hidden_size, hidden_size=cfg.hidden_size, in_key="features", out_key="embed")
    modules["core"] = core
    parts.append(core)
    common = TensorDictSequential(*parts)

    modules["actor_head"] = nn.Sequential(nn.Linear(cfg.hidden_size, 2 * obs.action_dim), NormalParamExtractor())
    policy_head = ProbabilisticActor(
        TensorDictModule(modules["actor_head"], in_keys=["embed"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"], distribution_class=TanhNormal,
        distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)
    modules["critic_head"] = nn.Linear(cfg.hidden_size, 1)
    value_head = ValueOperator(modules["critic_head"], in_keys=["embed"])
    joint = ActorValueOperator(common, policy_head, value_head)
    proximity = None
    if cfg.proximity:
        modules["proximity"] = ProximityHeads(cfg.hidden_size)
        proximity = TensorDictModule(modules["proximity"], in_keys=["embed"], out_keys=["risk_logit", "compass"])
    return Agent(joint.get_policy_operator(), joint.get_value_operator(), value_head, policy_head, common, core,
                 proximity, modules)


def proximity_loss(agent: Agent, batch, follow_min: float, follow_max: float) -> torch.Tensor:
    """BCE on risk (1 outside the follow band) + MSE on the compass (cos, sin of bearing)."""
    td = agent.proximity(agent.common(batch.clone(False)))
    dist, bearing = batch["hgps"][..., 0:1], batch["hgps"][..., 1:2]
    risk = ((dist < follow_min) | (dist > follow_max)).float()
    compass = torch.cat([torch.cos(bearing), torch.sin(bearing)], dim=-1)
    return (nn.functional.binary_cross_entropy_with_logits(td["risk_logit"], risk)
            + nn.functional.mse_loss(td["compass"], compass))
