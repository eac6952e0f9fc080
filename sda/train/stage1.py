"""Stage 1: recurrent PPO with the privileged inputs, shaped after TorchRL's
``sota-implementations/ppo``: a collector, GAE, ``ClipPPOLoss``, a replay buffer of whole
sub-env sequences for the minibatches, the LSTM/GRU run in recurrent mode inside the loss.

Training is cut into segments of ``checkpoint_every`` frames. Each segment starts its
envs afresh from a seed derived from (seed, segment) and ends with an atomic checkpoint,
so a killed run resumed with ``resume=true`` replays exactly the curve of an
uninterrupted one (the price: episodes are truncated at segment ends, which GAE treats
as truncation, not termination).
"""

from __future__ import annotations

import functools
import logging
import math
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import RewardScaling
from torchrl.data import LazyTensorStorage, SamplerWithoutReplacement, TensorDictReplayBuffer
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm import tqdm

from sda.models.config import ModelConfig
from sda.models.policy import ObsShape, build_agent, proximity_loss
from sda.sim.config import SimConfig
from sda.train.checkpoint import Checkpoints, check_compatible, load_checkpoint
from sda.train.config import PPOConfig
from sda.train.logs import RunLogger
from sda.transforms.stack import TransformsConfig, make_env

log = logging.getLogger(__name__)

EPISODE_METRICS = ("S", "SPS", "F", "CR", "ES", "first_encounter_step", "FD")
LOSS_KEYS = ("loss_objective", "loss_critic", "loss_entropy", "kl_approx", "clip_fraction", "explained_variance")


def obs_shape(sim: SimConfig, transforms: TransformsConfig) -> ObsShape:
    return ObsShape(len(sim.cameras), sim.depth_height, sim.depth_width, transforms.traj_length)


def make_training_env(sim: SimConfig, transforms: TransformsConfig, primer, num_envs: int, seed: int, device: str,
                      reward_scale: float = 1.0):
    """One collector worker's env: the transform stack, the recurrent-state primer, and
    reward scaling after the stack's ``RewardSum`` (logged returns keep their units; the
    critic learns values of order one instead of order a hundred)."""
    env = make_env(num_envs, sim, transforms, seed=seed, device=device)
    env.append_transform(primer.clone())
    if reward_scale != 1.0:
        env.append_transform(RewardScaling(loc=0.0, scale=reward_scale))
    return env


class Stage1Trainer:
    def __init__(self, cfg: dict, sim: SimConfig, transforms: TransformsConfig, model: ModelConfig,
                 algo: PPOConfig, out_dir: Path, logger: RunLogger):
        self.cfg, self.sim, self.transforms, self.model_cfg = cfg, sim, transforms.validate(), model.validate()
        self.algo = algo.validate()
        self.out_dir = Path(out_dir)
        self.device = torch.device(cfg["device"])
        self.logger = logger
        torch.manual_seed(cfg["seed"])
        self.agent = build_agent(model, obs_shape(sim, transforms))
        self.agent.modules.to(self.device)
        # The loss gets the value *head*: ClipPPOLoss runs the actor first, which writes a
        # fresh "embed" into the batch, so the trunk runs once per minibatch, not twice;
        # the critic loss still trains it (tests/test_train.py checks both facts).
        self.loss = ClipPPOLoss(self.agent.actor, self.agent.value_head, clip_epsilon=algo.clip_epsilon,
                                entropy_coeff=algo.entropy_coef, critic_coeff=algo.critic_coef,
                                loss_critic_type="l2", normalize_advantage=True)
        self.gae = GAE(gamma=algo.gamma, lmbda=algo.lmbda, value_network=self.agent.critic,
                       average_gae=False, deactivate_vmap=True)
        self.optim = torch.optim.Adam(self.agent.modules.parameters(), lr=algo.lr, eps=1e-5)
        sequences = algo.num_envs * algo.workers  # one row per sub-env: whole sequences for the LSTM
        self.buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(sequences, device=self.device),
                                             sampler=SamplerWithoutReplacement(),
                                             batch_size=sequences // algo.minibatches)
        self.checkpoints = Checkpoints(self.out_dir / "checkpoints")
        self.frames = 0
        self.segment = 0
        self.last_return = math.nan  # shown on the progress bar until an episode ends
        batch = algo.frames_per_batch
        self.segment_batches = max(cfg["checkpoint_every"] // batch, 1)
        self.total_batches = max(math.ceil(cfg["total_frames"] / batch), 1)

    # ----------------------------------------------------------------- state
    def state_dict(self) -> dict:
        return {"model": self.agent.modules.state_dict(), "optimizer": self.optim.state_dict(),
                "frames": self.frames, "segment": self.segment, "torch_rng": torch.get_rng_state(),
                "config": self.cfg}

    def resume(self) -> bool:
        """Continue from the newest checkpoint of this run directory, if there is one."""
        path = self.checkpoints.latest()
        if path is None:
            raise FileNotFoundError(f"resume=true but there is no checkpoint under {self.checkpoints.folder}; "
                                    "start without resume=true, or point hydra.run.dir at the run to resume")
        state = load_checkpoint(path)
        check_compatible(state["config"], self.cfg, path)
        self.agent.modules.load_state_dict(state["model"])
        self.optim.load_state_dict(state["optimizer"])
        torch.set_rng_state(state["torch_rng"])
        self.frames, self.segment = int(state["frames"]), int(state["segment"])
        self.logger.truncate(self.frames)
        log.info("resumed from %s at %d frames", path, self.frames)
        return True

    # ----------------------------------------------------------------- loop
    def make_collector(self, segment: int):
        algo = self.algo
        seed = self.cfg["seed"] * 100_003 + segment * 101
        primer = self.agent.make_primer()
        make = functools.partial(make_training_env, self.sim, self.transforms, primer, algo.num_envs,
                                 device=str(self.device), reward_scale=algo.reward_scale)
        frames = self.segment_batches * algo.frames_per_batch
        if algo.workers == 1:
            return Collector(make(seed=seed), self.agent.actor, frames_per_batch=algo.frames_per_batch,
                             total_frames=frames, device=self.device)
        return MultiSyncCollector([functools.partial(make, seed=seed + w) for w in range(algo.workers)],
                                  self.agent.actor, frames_per_batch=algo.frames_per_batch, total_frames=frames,
                                  device=self.device, cat_results=0)

    def train(self):
        total_frames = self.total_batches * self.algo.frames_per_batch
        bar = tqdm(total=total_frames, initial=self.frames, unit="frames", disable=not self.logger.progress,
                   dynamic_ncols=True)
        try:
            while self.frames < total_frames:
                batches = min(self.segment_batches, self.total_batches - self.frames // self.algo.frames_per_batch)
                collector = self.make_collector(self.segment)
                try:
                    started = time.perf_counter()
                    for i, data in enumerate(collector):
                        if i >= batches:
                            break
                        collected = time.perf_counter()
                        self.train_batch(data, bar, collected - started)
                        collector.update_policy_weights_()
                        started = time.perf_counter()
                finally:
                    collector.shutdown()
                self.segment += 1
                path = self.checkpoints.save(self.state_dict(), self.frames)
                log.info("checkpoint %s", path)
        finally:
            bar.close()

    def train_batch(self, data: TensorDict, bar, collect_seconds: float):
        start = time.perf_counter()
        algo = self.algo
        data = data.to(self.device)
        stats = self.episode_stats(data)
        sums: dict = {}
        # Advantages once per batch (as DD-PPO does): each pass runs the whole network.
        with torch.no_grad(), set_recurrent_mode(True):
            data = self.gae(data)
        self.buffer.empty()
        self.buffer.extend(data)
        for _ in range(algo.epochs):
            for batch in self.buffer:
                self.update(batch, sums)
        n = algo.epochs * algo.minibatches
        self.frames += data.numel()
        stats.update({f"train/{k}": v / n for k, v in sums.items()})
        stats["train/lr"] = self.optim.param_groups[0]["lr"]
        update_seconds = time.perf_counter() - start
        stats["time/frames_per_s"] = data.numel() / (collect_seconds + update_seconds)
        stats["time/collect_share"] = collect_seconds / (collect_seconds + update_seconds)
        self.logger.log(stats, self.frames)
        bar.update(data.numel())
        self.last_return = stats.get("episode/return", self.last_return)
        bar.set_postfix(fps=f"{stats['time/frames_per_s']:.0f}", ret=f"{self.last_return:.1f}")

    def update(self, batch: TensorDict, sums: dict):
        algo = self.algo
        if algo.anneal_lr:
            frac = 1.0 - self.frames / (self.total_batches * algo.frames_per_batch)
            for group in self.optim.param_groups:
                group["lr"] = algo.lr * max(frac, 0.0)
        with set_recurrent_mode(True):
            out = self.loss(batch)
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
            if self.agent.proximity is not None:
                aux = proximity_loss(self.agent, batch, self.sim.follow_min, self.sim.follow_max)
                total = total + self.model_cfg.proximity_coef * aux
                sums["loss_proximity"] = sums.get("loss_proximity", 0.0) + aux.item()
        if not torch.isfinite(total):
            last = self.checkpoints.latest()
            raise FloatingPointError(f"PPO loss became {total.item()} at {self.frames} frames; stopping. "
                                     f"The last good checkpoint is {last or 'none (no segment finished)'}")
        self.optim.zero_grad()
        total.backward()
        torch.nn.utils.clip_grad_norm_(self.agent.modules.parameters(), algo.max_grad_norm)
        self.optim.step()
        for key in LOSS_KEYS:
            if key in out.keys():
                sums[key] = sums.get(key, 0.0) + out[key].detach().mean().item()

    @staticmethod
    def episode_stats(data: TensorDict) -> dict:
        done = data["next", "done"].squeeze(-1)
        if not done.any():
            return {}
        stats = {"episode/return": data["next", "episode_reward"][done].mean().item(),
                 "episode/count": float(done.sum())}
        for key in EPISODE_METRICS:
            values = data["next", "episode_metrics", key][done]
            values = values[~torch.isnan(values)]
            if len(values):
                stats[f"episode/{key}"] = values.mean().item()
        return stats


def run_stage1(cfg: dict, sim: SimConfig, transforms: TransformsConfig, model: ModelConfig, algo: PPOConfig,
               out_dir: Path, logger: RunLogger) -> Stage1Trainer:
    trainer = Stage1Trainer(cfg, sim, transforms, model, algo, out_dir, logger)
    if cfg["resume"]:
        trainer.resume()
    trainer.train()
    return trainer

