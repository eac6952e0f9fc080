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
from torchrl.modules import ActorValueOperator, IndependentNormal, ProbabilisticActor, TanhNormal, ValueOperator

from sda.models.config import ACTION_DISTS, ModelConfig, ObsShape
from sda.models.encoders import CORES, PERCEPTION, TRAJ_ENCODERS, MLPTrajectoryEncoder
from sda.resources import check_fits

SENSOR_KEYS = ("depth", "bbox", "prev_action")  # what every policy reads, deployed or not
POSITION_SCALE = 0.1  # metres -> tens of metres: apartments are ~10 m across
HGPS_FEATURES = 3  # distance, cos(bearing), sin(bearing)


def hgps_features(hgps: torch.Tensor) -> torch.Tensor:
    """(distance, bearing) -> (distance in tens of metres, cos, sin of the bearing)."""
    return torch.cat([hgps[..., :1] * POSITION_SCALE, torch.cos(hgps[..., 1:2]), torch.sin(hgps[..., 1:2])], dim=-1)


# Privileged input (its tensordict key) -> (its feature size, how it enters the policy).
PRIVILEGED_FEATURES = {"z": (None, lambda z: z), "hgps": (HGPS_FEATURES, hgps_features)}


class PolicyInputs(nn.Module):
    """Perception features, previous action and the privileged inputs, as one vector.

    The privileged inputs are named (``ModelConfig.privileged_inputs``: "z", "hgps") and
    come after the sensors, in that order, as the tensordict module's in_keys list them.
    """

    def __init__(self, cfg: ModelConfig, obs: ObsShape):
        super().__init__()
        self.privileged = cfg.privileged_inputs
        self.perception = PERCEPTION[cfg.perception](obs.cameras, obs.height, obs.width, cfg.cnn_channels,
                                                     cfg.perception_dim, obs.boxes, cfg.cnn_precision, cfg.detector)
        sizes = [PRIVILEGED_FEATURES[name][0] or cfg.latent_dim for name in self.privileged]
        extra = obs.action_dim + sum(sizes)
        self.fuse = nn.Sequential(nn.Linear(cfg.perception_dim + extra, cfg.hidden_size), nn.ReLU())

    def forward(self, depth, bbox, prev_action, *privileged):
        perception = self.perception(depth, bbox)
        parts = [perception, prev_action]
        for name, value in zip(self.privileged, privileged, strict=True):
            parts.append(PRIVILEGED_FEATURES[name][1](value))
        return self.fuse(torch.cat(parts, dim=-1)), perception


class ScaledEncoder(nn.Module):
    """Applies a trajectory encoder to positions rescaled to tens of metres."""

    def __init__(self, encoder: nn.Module):
        super().__init__()
        self.encoder = encoder

    def forward(self, traj):
        return self.encoder(traj * POSITION_SCALE)


class PrivilegedEncoder(nn.Module):
    """mu over hGPS, alone or with the trajectory: a 3-layer MLP over the trajectory in tens
    of metres and the hGPS features (the paper's hGPS_A rows)."""

    SIZES = {"human_traj": lambda length: 2 * length, "hgps": lambda length: HGPS_FEATURES}
    FEATURES = {"human_traj": lambda traj: traj * POSITION_SCALE, "hgps": hgps_features}

    def __init__(self, inputs: tuple[str, ...], traj_length: int, hidden: int, latent: int):
        super().__init__()
        self.inputs = inputs
        self.net = MLPTrajectoryEncoder.mlp(sum(self.SIZES[k](traj_length) for k in inputs), hidden, latent)

    def forward(self, *values):
        return self.net(torch.cat([self.FEATURES[k](v) for k, v in zip(self.inputs, values, strict=True)], dim=-1))


class ProximityHeads(nn.Module):
    """Risk (is the humanoid outside the 1-2 m band?) and compass (its bearing as cos, sin)."""

    def __init__(self, hidden: int):
        super().__init__()
        self.risk = nn.Linear(hidden, 1)
        self.compass = nn.Linear(hidden, 2)

    def forward(self, embed):
        return self.risk(embed), self.compass(embed)


def tanh_normal_head(hidden: int, action_dim: int) -> nn.Sequential:
    """Ours: "embed" -> the loc and a state-dependent scale (softplus) of a TanhNormal."""
    return nn.Sequential(nn.Linear(hidden, 2 * action_dim), NormalParamExtractor())


class HabitatGaussianHead(nn.Module):
    """habitat-baselines' ``GaussianNet`` as its social-nav config sets it (habitat-lab
    8785790b2, ``habitat_baselines/utils/common.py``, ``config/social_nav/social_nav.yaml``):
    mean tanh(linear(embed)) (orthogonal init, gain 0.01), a learned log-std that does not
    depend on the state (``use_std_param``, initialised at 0 + 0.01 noise, clamped to
    [-5, 2]). A Normal, not squashed: the simulator clips actions to [-1, 1]."""

    def __init__(self, hidden: int, action_dim: int):
        super().__init__()
        self.mean = nn.Linear(hidden, action_dim)
        nn.init.orthogonal_(self.mean.weight, gain=0.01)
        nn.init.constant_(self.mean.bias, 0.0)
        self.log_std = nn.Parameter(torch.randn(action_dim) * 0.01)

    def forward(self, embed):
        loc = torch.tanh(self.mean(embed))
        return loc, self.log_std.clamp(-5.0, 2.0).exp().expand_as(loc)


# model.action_dist -> (the head, its TorchRL distribution, the distribution's kwargs)
ACTION_HEADS = {"tanh_normal": (tanh_normal_head, TanhNormal, {"low": -1.0, "high": 1.0}),
                "habitat": (HabitatGaussianHead, IndependentNormal, {})}
assert tuple(ACTION_HEADS) == ACTION_DISTS


@dataclass
class Agent:
    actor: ProbabilisticActor  # observations -> action (through the common trunk)
    critic: ValueOperator  # observations -> state value (through the common trunk)
    value_head: ValueOperator  # "embed" -> state value, for a loss that already ran the actor
    policy_head: ProbabilisticActor  # "embed" -> action distribution
    common: TensorDictSequential  # [latent], inputs, core
    latent: TensorDictModule | None  # mu: "human_traj" -> "z" (None without a trajectory latent)
    inputs: TensorDictModule  # sensors, previous action and privileged inputs -> "features", "perception"
    core: nn.Module
    proximity: TensorDictModule | None
    modules: nn.ModuleDict  # everything trainable, for optimisers and checkpoints
    obs: ObsShape  # the observation shapes it was sized for

    def make_primer(self):
        """The env transform that creates and resets the recurrent state per sub-env."""
        return self.core.make_tensordict_primer()


def core_parameters(cfg: ModelConfig) -> int:
    """The recurrent core's parameters (an LSTM's four gates; a GRU has three), the part of
    the network that grows with ``hidden_size`` squared."""
    h = cfg.hidden_size
    return cfg.core_layers * 4 * h * (2 * h + 2)


def build_agent(cfg: ModelConfig, obs: ObsShape) -> Agent:
    """The stage-1 agent for observations of shape ``obs`` (``ObsShape.from_specs(env...)``)."""
    if "human_traj" in cfg.latent_inputs and obs.traj_length < 1:
        raise ValueError(f"model.privileged={cfg.privileged!r} needs a trajectory: set transforms.traj_length >= 1")
    core = core_parameters(cfg)
    check_fits("model.hidden_size", core * 4 * 4 / 2**20,
               f"a recurrent core of {core:,} parameters (float32 weights, gradients and Adam's two moments)")
    modules = nn.ModuleDict()
    latent = None
    if cfg.latent_inputs == ("human_traj",):
        modules["mu"] = ScaledEncoder(TRAJ_ENCODERS[cfg.traj_encoder](obs.traj_length, cfg.traj_hidden, cfg.latent_dim))
    elif cfg.latent_inputs:
        modules["mu"] = PrivilegedEncoder(cfg.latent_inputs, obs.traj_length, cfg.traj_hidden, cfg.latent_dim)
    if cfg.latent_inputs:
        latent = TensorDictModule(modules["mu"], in_keys=list(cfg.latent_inputs), out_keys=["z"])
    modules["inputs"] = PolicyInputs(cfg, obs)
    inputs = TensorDictModule(modules["inputs"], in_keys=[*SENSOR_KEYS, *cfg.privileged_inputs],
                              out_keys=["features", "perception"])
    core = CORES[cfg.core](input_size=cfg.hidden_size, hidden_size=cfg.hidden_size, num_layers=cfg.core_layers,
                           in_key="features", out_key="embed")
    modules["core"] = core
    common = TensorDictSequential(*[m for m in (latent, inputs, core) if m is not None])

    head, distribution, kwargs = ACTION_HEADS[cfg.action_dist]
    modules["actor_head"] = head(cfg.hidden_size, obs.action_dim)
    policy_head = ProbabilisticActor(
        TensorDictModule(modules["actor_head"], in_keys=["embed"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"], distribution_class=distribution, distribution_kwargs=kwargs, return_log_prob=True)
    modules["critic_head"] = nn.Linear(cfg.hidden_size, 1)
    value_head = ValueOperator(modules["critic_head"], in_keys=["embed"])
    joint = ActorValueOperator(common, policy_head, value_head)
    proximity = None
    if cfg.proximity:
        modules["proximity"] = ProximityHeads(cfg.hidden_size)
        proximity = TensorDictModule(modules["proximity"], in_keys=["embed"], out_keys=["risk_logit", "compass"])
    return Agent(joint.get_policy_operator(), joint.get_value_operator(), value_head, policy_head, common, latent,
                 inputs, core, proximity, modules, obs)


def proximity_loss(agent: Agent, batch, follow_min: float, follow_max: float) -> torch.Tensor:
    """BCE on risk (1 outside the follow band) + MSE on the compass (cos, sin of bearing),
    from the "embed" the trunk wrote into ``batch``."""
    td = agent.proximity(batch.clone(False))
    dist, bearing = batch["hgps"][..., 0:1], batch["hgps"][..., 1:2]
    risk = ((dist < follow_min) | (dist > follow_max)).float()
    compass = torch.cat([torch.cos(bearing), torch.sin(bearing)], dim=-1)
    return (nn.functional.binary_cross_entropy_with_logits(td["risk_logit"], risk)
            + nn.functional.mse_loss(td["compass"], compass))
