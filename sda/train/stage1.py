"""Stage 1: recurrent PPO with the privileged inputs, shaped after TorchRL's
``sota-implementations/ppo``: a collector, GAE, ``ClipPPOLoss``, a replay buffer of whole
sub-env sequences for the minibatches, the LSTM/GRU run in recurrent mode inside the loss.
Segments, checkpoints and resume come from ``segments.SegmentedTrainer``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, SamplerWithoutReplacement, TensorDictReplayBuffer
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from sda.checkpoint import STRUCTURAL
from sda.config import TrainConfig
from sda.models.collection import collection_policy
from sda.models.loading import env_shapes, load_agent, load_weights
from sda.models.policy import build_agent, proximity_loss
from sda.train.distributed import Ranks, average_gradients
from sda.train.logs import RunLogger, episode_stats
from sda.train.segments import SegmentedTrainer
from sda.transforms.stack import make_env

LOSS_KEYS = ("loss_objective", "loss_critic", "loss_entropy", "loss_proximity", "kl_approx", "clip_fraction",
             "explained_variance")


def next_values(data: TensorDict, critic) -> torch.Tensor:
    """V(s_{t+1}) for a [envs, steps] batch whose "state_value" the collector wrote.

    Inside an episode the next observation is the next step's observation, and the LSTM
    state carried to it is the one collection used, so V(s_{t+1}) is the next step's
    value. Only the last step of each row and truncated steps (whose next observation
    is the episode's final one, never acted on) need the critic: one recurrent step from
    their ("next", recurrent state). Terminated steps get 0, which GAE masks anyway.
    """
    value = data["state_value"]
    following = torch.cat([value[:, 1:], torch.zeros_like(value[:, :1])], dim=1)
    done = data["next", "done"].squeeze(-1)
    unseen = done & ~data["next", "terminated"].squeeze(-1)
    unseen[:, -1] |= ~data["next", "terminated"][:, -1].squeeze(-1)
    following = torch.where(done.unsqueeze(-1), torch.zeros_like(following), following)
    if unseen.any():
        with set_recurrent_mode(False):
            following[unseen] = critic(data["next"][unseen])["state_value"]
    return following


def policy_stats(data: TensorDict) -> dict:
    """What the loss terms do not show of a collected batch: the policy's action scale
    (the distribution's scale parameter; pre-squash for the TanhNormal) and mean |action|;
    how much its deterministic action varies with what it sees (``action_loc_std``: the
    spread of the location parameter over the batch's steps, mean over action dims; near 0,
    the policy acts alike whatever it observes, which is how the Baseline without privileged
    input fails: it drives one fixed arc); and the spread of the advantages before any
    normalisation and of the value targets (how much learning signal the batch carries)."""
    loc = data["loc"].reshape(-1, data["loc"].shape[-1])
    return {"train/action_scale": data["scale"].mean().item(), "train/action_abs": data["action"].abs().mean().item(),
            "train/action_loc_std": loc.std(0).mean().item(),
            "train/advantage_std": data["advantage"].std().item(),
            "train/value_target_std": data["value_target"].std().item()}


class Stage1Trainer(SegmentedTrainer):
    def __init__(self, cfg: TrainConfig, out_dir: Path, logger: RunLogger, ranks: Ranks = Ranks()):
        super().__init__(cfg, out_dir, logger, ranks)
        algo = cfg.algo
        self.sim, self.transforms, self.model_cfg, self.algo = cfg.env, cfg.transforms, cfg.model, algo
        torch.manual_seed(cfg.seed)
        self.agent = build_agent(cfg.model, env_shapes(cfg.env, cfg.transforms))
        if cfg.init_from:  # fine-tuning: another run's weights, a fresh optimiser and frame count
            start = load_agent(cfg.init_from, "stage1", option="init_from", fits=(cfg.to_dict(), STRUCTURAL))
            self.agent.modules.load_state_dict(start.stage1.modules.state_dict())
        self.agent.modules.to(self.device)
        # The collector's policy also runs the critic's head on the "embed" the actor just
        # computed, so GAE reads the values of collection instead of re-running the trunk
        # over the batch twice (see next_values): the same weights, the same values. It is
        # the actor and that head as one module over tensors (sda.models.collection).
        self.policy = collection_policy(self.agent)
        self.eval_policy = self.agent.actor
        # The loss gets the two *heads*: ``update`` runs the trunk (latent, CNN, LSTM) once
        # per minibatch and every loss term (policy, value, proximity) trains it through
        # that one "embed" (tests/test_train.py checks it).
        self.loss = ClipPPOLoss(self.agent.policy_head, self.agent.value_head, clip_epsilon=algo.clip_epsilon,
                                entropy_coeff=algo.entropy_coef, critic_coeff=algo.critic_coef,
                                loss_critic_type="l2", normalize_advantage=algo.normalize_advantage,
                                clip_value=algo.clip_value or None)
        self.gae = GAE(gamma=algo.gamma, lmbda=algo.lmbda, value_network=None, average_gae=False)
        self.optim = torch.optim.Adam(self.agent.modules.parameters(), lr=algo.lr, eps=1e-5)
        sequences = algo.num_envs * algo.workers  # one row per sub-env: whole sequences for the LSTM
        self.buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(sequences, device=self.device),
                                             sampler=SamplerWithoutReplacement(),
                                             batch_size=sequences // algo.minibatches)

    def synced_module(self):
        return self.agent.modules

    def trainable_state(self) -> dict:
        return {"model": self.agent.modules.state_dict(), "optimizer": self.optim.state_dict()}

    def load_trainable_state(self, state: dict):
        load_weights(self.agent.modules, state["model"], self.checkpoints.latest())
        self.optim.load_state_dict(state["optimizer"])

    def make_env_factory(self, split: str | None = None, num_envs: int | None = None):
        sim = self.sim if split is None else dataclasses.replace(self.sim, split=split, num_scenes=0)
        return functools.partial(make_env, num_envs or self.algo.num_envs, sim, self.transforms,
                                 device=str(self.device), primers=[self.agent.make_primer()],
                                 reward_scale=self.algo.reward_scale)

    def train_batch(self, data: TensorDict, bar, collect_seconds: float):
        start = time.perf_counter()
        algo = self.algo
        stats = episode_stats(data)
        sums: dict = {}
        # Advantages once per batch (as DD-PPO does), from the values of collection.
        with torch.no_grad(), self.timed("advantages"):
            data["next", "state_value"] = next_values(data, self.agent.critic)
            data = self.gae(data)
        stats.update(policy_stats(data))
        self.buffer.empty()
        self.buffer.extend(data)
        for _ in range(algo.epochs):
            for batch in self.buffer:
                self.update(batch, sums)
        n = algo.epochs * algo.minibatches
        stats.update({f"train/{k}": v / n for k, v in sums.items()})
        stats["train/lr"] = self.optim.param_groups[0]["lr"]
        self.log_batch(stats, data.numel(), bar, collect_seconds + time.perf_counter() - start, collect_seconds)

    def update(self, batch: TensorDict, sums: dict):
        algo = self.algo
        if algo.anneal_lr:
            frac = 1.0 - self.frames / self.total_frames
            for group in self.optim.param_groups:
                group["lr"] = algo.lr * max(frac, 0.0)
        with self.timed("loss"):
            total, out = self.minibatch_loss(batch)
        if not torch.isfinite(total):
            last = self.checkpoints.latest()
            raise FloatingPointError(f"PPO loss became {total.item()} at {self.frames} frames; stopping. "
                                     f"The last good checkpoint is {last or 'none (no segment finished)'}")
        self.optim.zero_grad()
        with self.timed("backward"):
            total.backward()
        with self.timed("optimiser"):
            average_gradients(self.agent.modules.parameters(), self.ranks)  # DD-PPO
            torch.nn.utils.clip_grad_norm_(self.agent.modules.parameters(), algo.max_grad_norm)
            self.optim.step()
        for key in LOSS_KEYS:
            if key in out.keys():
                sums[key] = sums.get(key, 0.0) + out[key].detach().mean().item()

    def minibatch_loss(self, batch: TensorDict) -> tuple[torch.Tensor, TensorDict]:
        """The loss to minimise on one minibatch of whole sequences, and its terms. The
        trunk runs once (recurrent mode); PPO's heads and the proximity heads read its "embed"."""
        with set_recurrent_mode(True):
            batch = self.agent.common(batch.clone(False))
        out = self.loss(batch)
        total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
        if self.agent.proximity is not None:
            aux = proximity_loss(self.agent, batch, self.sim.follow_min, self.sim.follow_max)
            out["loss_proximity"] = aux.detach()
            total = total + self.model_cfg.proximity_coef * aux
        return total, out
