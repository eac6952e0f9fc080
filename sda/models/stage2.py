"""The stage-2 agent: the frozen stage-1 policy with the adapter in place of mu.

    z_hat_t = psi(x_{t-N:t-1}, a_{t-N:t-1});   a_t = pi(x_t, a_{t-1}, z_hat_t)

The action history comes from the env (``action_history``, TorchRL ``CatFrames`` of the
previous action). The perception-feature history is model-side state, kept in the
tensordict the TorchRL way (``"feature_history"`` read from the root, the next one written
under ``"next"``, created and reset per sub-env by a primer): zeros before the episode's
first step. ``LatentHold`` optionally refreshes z only every k steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import (
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictModuleBase,
    TensorDictSequential,
)
from torch import nn
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import TensorDictPrimer

from sda.models.adapter import Adapter
from sda.models.collection import recurrent_step
from sda.models.config import ACT_WITH, HISTORY_INPUTS, PRIVILEGED_KEYS, ModelConfig, ObsShape, Stage2Config
from sda.models.latent import LatentHold
from sda.models.policy import Agent

HISTORY_KEY = "feature_history"


# stage2.history_inputs name -> the size of its per-step features, from the stage-1 model
# and the observations; each is read from the tensordict key of its name
HISTORY_FEATURES = {
    "perception": lambda model, obs: model.perception_dim,  # the frozen stage-1 CNN's features (the paper's x)
    "bbox": lambda model, obs: obs.boxes * obs.cameras,  # the detector boxes, raw
}
assert tuple(HISTORY_FEATURES) == HISTORY_INPUTS


class FeatureHistory(TensorDictModuleBase):
    """Appends this step's features (``inputs``, flattened and concatenated) to the
    history for the next step."""

    def __init__(self, length: int, dim: int, inputs: tuple[str, ...] = ("perception",)):
        super().__init__()
        self.length, self.dim = length, dim
        self.in_keys = [*inputs, HISTORY_KEY]
        self.out_keys = [("next", HISTORY_KEY)]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        lead = tensordict.batch_size
        features = torch.cat([tensordict.get(key).reshape(*lead, -1) for key in self.in_keys[:-1]], dim=-1)
        history = tensordict.get(HISTORY_KEY, None)
        if history is None:
            history = features.new_zeros(features.shape[:-1] + (self.length, self.dim))
        tensordict.set(("next", HISTORY_KEY), torch.cat([history[..., 1:, :], features.unsqueeze(-2)], dim=-2))
        return tensordict

    def make_tensordict_primer(self) -> TensorDictPrimer:
        return TensorDictPrimer(Composite({HISTORY_KEY: Unbounded((self.length, self.dim))}), expand_specs=True)


class AdapterInput(nn.Module):
    """Runs psi on the (N, F) feature history and the flattened (2N) action history."""

    def __init__(self, adapter: Adapter):
        super().__init__()
        self.adapter = adapter

    def forward(self, features, actions):
        return self.adapter(features, actions.unflatten(-1, (self.adapter.history, self.adapter.action_dim)))


class ExpertRows(nn.Module):
    """z for the first ``rows`` sub-envs from the frozen mu (the expert), z_hat for the rest:
    DAgger's mixture (Ross et al. 2011) by sub-env, so psi also learns on the states the
    stage-1 policy reaches with the true z (following), which its own z_hat may never reach."""

    def __init__(self, mu: nn.Module, rows: int):
        super().__init__()
        self.mu, self.rows = mu, rows

    def forward(self, z_hat, *privileged):
        expert = torch.arange(z_hat.shape[0], device=z_hat.device) < self.rows
        return torch.where(expert.unsqueeze(-1), self.mu(*privileged), z_hat)


@dataclass
class Stage2Agent:
    policy: ProbabilisticTensorDictSequential  # acts with z_hat (or with the true z, to compare)
    adapter: Adapter
    true_latent: TensorDictModule  # frozen mu: its privileged inputs -> "z_true"
    primers: list
    collection_policy: ProbabilisticTensorDictSequential  # what collects stage-2 data: ``policy``, or with expert rows


def build_adapter(model: ModelConfig, stage2: Stage2Config, obs: ObsShape) -> Adapter:
    """psi, sized from the stage-1 model (its perception features and latent) and the env."""
    features = sum(HISTORY_FEATURES[name](model, obs) for name in stage2.history_inputs)
    return Adapter(stage2.history, features, obs.action_dim, model.latent_dim, stage2.width, stage2.depth,
                   stage2.history_inputs, stage2.adapter_precision)


def replay_sample_bytes(model: ModelConfig, stage2: Stage2Config, obs: ObsShape) -> int:
    """Bytes of one (feature history, action history, true z) sample of stage 2's replay
    buffer, all float32: what its ``buffer_size`` samples take on disk."""
    features = sum(HISTORY_FEATURES[name](model, obs) for name in stage2.history_inputs)
    return 4 * (stage2.history * (features + obs.action_dim) + model.latent_dim)


def privileged_reads(policy) -> list:
    """The privileged observation keys a tensordict module reads."""
    return sorted(k for k in policy.in_keys if k in PRIVILEGED_KEYS)


def build_stage2_agent(stage1: Agent, adapter: Adapter, act_with: str = "z_hat", hold_every: int = 1,
                       expert_rows: int = 0) -> Stage2Agent:
    """Wire the adapter into a (frozen) stage-1 agent.

    Deployed with z_hat, the policy provably reads no privileged key: the adapter takes
    the place of mu, and a stage-1 policy that reads a privileged input raw (``hgps``)
    cannot be deployed, so it is refused here rather than quietly fed the ground truth.
    ``expert_rows`` > 0 gives a separate collection policy (training only) whose first
    that many sub-envs act with the true z (``ExpertRows``).
    """
    if act_with not in ACT_WITH:
        raise ValueError(f"act_with={act_with!r} is unknown; expected one of {ACT_WITH}")
    if stage1.latent is None:
        raise ValueError("stage 2 needs a stage-1 agent with a trajectory latent (model.privileged=traj, "
                         "hgps_latent or hgps_traj_latent); this one has none for the adapter to regress")
    raw = privileged_reads(stage1.inputs)
    if raw:
        raise ValueError(f"stage 2 cannot deploy this stage-1 policy: it reads the privileged input(s) {raw} "
                         "directly, not through the latent z (model.privileged=hgps_traj); train stage 1 "
                         "with model.privileged=traj or hgps_traj_latent, which encode it into z")
    for p in stage1.modules.parameters():
        p.requires_grad_(False)
    true_latent = TensorDictModule(stage1.latent.module, in_keys=list(stage1.latent.in_keys), out_keys=["z_true"])
    history = FeatureHistory(adapter.history, adapter.feature_dim, adapter.inputs)
    psi = TensorDictModule(AdapterInput(adapter), in_keys=[HISTORY_KEY, "action_history"], out_keys=["z_hat"])
    hold = LatentHold(adapter.out.out_features, hold_every, in_key="z_hat", out_key="z")
    latent = [psi, hold] if act_with == "z_hat" else [psi, stage1.latent]
    core = recurrent_step(stage1.core)  # it acts step by step: the core's one-step form (sda.models.collection)
    policy = ProbabilisticTensorDictSequential(TensorDictSequential(*latent, stage1.inputs, history, core),
                                               stage1.policy_head)
    collection_policy = policy
    if expert_rows and act_with == "z_hat":
        expert = TensorDictModule(ExpertRows(stage1.latent.module, expert_rows),
                                  in_keys=["z", *stage1.latent.in_keys], out_keys=["z"])
        collection_policy = ProbabilisticTensorDictSequential(
            TensorDictSequential(*latent, expert, stage1.inputs, history, core), stage1.policy_head)
    primers = [stage1.core.make_tensordict_primer(), history.make_tensordict_primer()]
    if act_with == "z_hat":
        primers.append(hold.make_tensordict_primer())
        leaked = privileged_reads(policy)
        if leaked:  # a guard for future wiring changes: tests/test_models.py checks every conf/exp row
            raise AssertionError(f"the stage-2 policy reads privileged keys {leaked}")
    return Stage2Agent(policy, adapter, true_latent, primers, collection_policy)
