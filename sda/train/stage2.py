"""Stage 2: supervised training of the adapter psi to regress the frozen mu's latent.

Data are collected by deploying the frozen stage-1 policy with the adapter's own z_hat
(so psi learns on the states it causes, DAgger style; ``act_with=z`` deploys with the
true z instead). Every step gives one sample (feature history, action history, z = mu(e)),
stored in a TorchRL replay buffer on disk (``LazyMemmapStorage``, so it can outgrow
memory) and drawn in minibatches for an MSE loss. Only psi trains; every stage-1 weight is
frozen. At each checkpoint the latent is also scored on val-split episodes (MSE, cosine).

Every checkpoint keeps the replay buffer beside it (TorchRL's ``dumps``, a ``.replay``
sidecar of up to ``buffer_size`` samples: about 0.5 GB at the defaults), so a resumed
stage 2 continues with the same buffer, psi, optimiser and RNG, as if never stopped. A
checkpoint written before buffers were kept resumes with an empty buffer, and says so.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import shutil
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torch import nn
from torchrl.data import LazyMemmapStorage, TensorDictReplayBuffer

from sda.checkpoint import STAGE2_STRUCTURAL, STRUCTURAL, free_mib, read_sidecar
from sda.config import TrainConfig
from sda.models.config import LATENT_LOSSES
from sda.models.loading import load_agent
from sda.models.stage2 import AdapterInput, build_adapter, build_stage2_agent, replay_sample_bytes
from sda.train.distributed import Ranks, average_gradients
from sda.train.logs import RunLogger, episode_stats
from sda.train.segments import SegmentedTrainer
from sda.transforms.stack import make_env

log = logging.getLogger(__name__)
REPLAY = ".replay"  # the checkpoint sidecar holding the replay buffer

def relative_mse(z_hat: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
    """Each sample's squared error over its |z|^2, averaged: the paper's MSE is ruled by
    the large latents of a far humanoid (|z| ~ 20 while finding, ~ 2 while following, on
    env=search), whose position the robot's history cannot tell; this weighs every step alike."""
    return (((z_hat - z) ** 2).sum(-1) / (z ** 2).sum(-1).clamp_min(1e-6)).mean()


# stage2.loss -> the regression loss of psi's z_hat on mu's z
LOSSES = {"mse": nn.functional.mse_loss, "relative": relative_mse}
assert set(LOSSES) == set(LATENT_LOSSES)


def latent_scores(z_hat: torch.Tensor, z: torch.Tensor) -> dict:
    return {"mse": nn.functional.mse_loss(z_hat, z).item(), "relative": relative_mse(z_hat, z).item(),
            "cosine": nn.functional.cosine_similarity(z_hat, z, dim=-1).mean().item()}


class Stage2Trainer(SegmentedTrainer):
    structural = STAGE2_STRUCTURAL
    newest_only_sidecars = (REPLAY,)  # the buffer is hundreds of MB: one copy beside the newest checkpoint

    def __init__(self, cfg: TrainConfig, out_dir: Path, logger: RunLogger, ranks: Ranks = Ranks()):
        stage2 = cfg.stage2
        # What this run builds, stored in its checkpoints: the env gains the adapter's action history.
        cfg = dataclasses.replace(cfg, transforms=stage2.env_transforms(cfg.transforms))
        super().__init__(cfg, out_dir, logger, ranks)
        self.sim, self.model_cfg, self.stage2, self.transforms = cfg.env, cfg.model, stage2, cfg.transforms
        torch.manual_seed(cfg.seed)
        if cfg.init_from:  # fine-tuning a stage-2 run: its frozen policy and its adapter
            loaded = load_agent(cfg.init_from, "stage2", option="init_from", fits=(cfg.to_dict(), STAGE2_STRUCTURAL))
        else:
            loaded = load_agent(cfg.stage1_checkpoint, "stage1", option="stage1_checkpoint",
                                fits=(cfg.to_dict(), STRUCTURAL))
        self.stage1 = loaded.stage1
        self.stage1.modules.to(self.device)
        self.adapter = build_adapter(cfg.model, stage2, self.stage1.obs).to(self.device)
        if loaded.adapter is not None:
            self.adapter.load_state_dict(loaded.adapter.state_dict())
        expert_rows = round(stage2.expert_share * stage2.num_envs)
        self.agent = build_stage2_agent(self.stage1, self.adapter, stage2.act_with, stage2.hold_every, expert_rows)
        self.policy = self.agent.collection_policy
        self.eval_policy = self.agent.policy  # deployed with z_hat, as evaluate.py agent=stage2
        self.latent_loss = LOSSES[stage2.loss]
        self.psi = AdapterInput(self.adapter)
        self.optim = torch.optim.Adam(self.adapter.parameters(), lr=stage2.lr)
        scratch = self.out_dir / "replay" / f"rank{ranks.rank}"
        shutil.rmtree(scratch, ignore_errors=True)  # a killed run's working copy; checkpoints keep their own
        self.buffer = TensorDictReplayBuffer(
            storage=LazyMemmapStorage(stage2.buffer_size, scratch_dir=scratch, device="cpu"),
            batch_size=stage2.batch_size)
        self.report_replay_disk(scratch, replay_sample_bytes(cfg.model, stage2, self.stage1.obs))

    def report_replay_disk(self, scratch: Path, sample_bytes: int):
        """Say, before the first batch, the disk the replay buffer will take when full: its
        working copy under ``RUN/replay`` and the copy beside the newest checkpoint, three
        copies for a moment while a checkpoint replaces the previous one; warn when the
        disk has less free."""
        full = self.stage2.buffer_size * sample_bytes / 2**20
        free = free_mib(self.out_dir)
        log.info("stage 2's replay buffer takes up to %.0f MiB on disk when full (stage2.buffer_size=%d samples of "
                 "%d bytes): its working copy in %s and one beside the newest checkpoint, %.0f MiB while a "
                 "checkpoint is written; %.0f MiB are free", 2 * full, self.stage2.buffer_size, sample_bytes,
                 scratch, 3 * full, free)
        if free < 3 * full:
            log.warning("the disk of %s has %.0f MiB free, less than the %.0f MiB the replay buffer and its "
                        "checkpoint copies need when full: lower stage2.buffer_size, or write elsewhere "
                        "(hydra.run.dir=...)", self.out_dir, free, 3 * full)

    def synced_module(self):
        return self.adapter

    def trainable_state(self) -> dict:
        return {"model": self.stage1.modules.state_dict(), "adapter": self.adapter.state_dict(),
                "optimizer": self.optim.state_dict()}

    def load_trainable_state(self, state: dict):
        if "adapter" not in state:
            raise ValueError("resume=true found a checkpoint without an adapter: is this a stage-1 run directory?")
        self.adapter.load_state_dict(state["adapter"])
        self.optim.load_state_dict(state["optimizer"])

    def checkpoint_sidecars(self) -> dict:
        return {REPLAY: self.buffer.dumps} if len(self.buffer) else {}

    def load_sidecars(self, checkpoint, state: dict):
        try:
            replay = read_sidecar(checkpoint, state, REPLAY)
        except FileNotFoundError as err:  # an older checkpoint, resumed because the newest was unreadable
            log.warning("%s: only the newest checkpoint keeps its replay buffer; the resumed run starts with an "
                        "empty buffer, so its curve differs from an uninterrupted run's", err)
            return
        if replay is not None:
            self.buffer.loads(replay)
        elif int(state["frames"]) > 0 and "sidecars" not in state:
            log.warning("%s keeps no replay buffer (written before checkpoints kept one): the resumed run starts "
                        "with an empty buffer, so its curve differs from an uninterrupted run's", checkpoint)

    def make_env_factory(self, split: str | None = None, num_envs: int | None = None):
        sim = self.sim if split is None else dataclasses.replace(self.sim, split=split, num_scenes=0)
        return functools.partial(make_env, num_envs or self.stage2.num_envs, sim, self.transforms,
                                 device=str(self.device), primers=self.agent.primers)

    def samples(self, data: TensorDict) -> TensorDict:
        """One (feature history, action history, true z) sample per collected step."""
        with torch.no_grad():
            z = self.agent.true_latent(data.select(*self.agent.true_latent.in_keys))["z_true"]
        return TensorDict({"features": data["feature_history"], "actions": data["action_history"], "z": z},
                          batch_size=data.shape).reshape(-1)

    def train_batch(self, data: TensorDict, bar, collect_seconds: float):
        start = time.perf_counter()
        stats = episode_stats(data)
        with self.timed("true_latent"):
            samples = self.samples(data).cpu()
        with self.timed("buffer"):
            self.buffer.extend(samples)
        sums = dict.fromkeys(("mse", "relative", "cosine"), 0.0)
        for _ in range(self.stage2.updates_per_batch):
            with self.timed("buffer"):
                batch = self.buffer.sample().to(self.device)
            with self.timed("adapter"):  # psi's forward, loss, backward, gradient averaging, Adam
                z_hat = self.psi(batch["features"], batch["actions"])
                loss = self.latent_loss(z_hat, batch["z"])
                if not torch.isfinite(loss):
                    raise FloatingPointError(f"adapter loss became {loss.item()} at {self.frames} frames; stopping. "
                                             f"The last good checkpoint is {self.checkpoints.latest() or 'none'}")
                self.optim.zero_grad()
                loss.backward()
                average_gradients(self.adapter.parameters(), self.ranks)
                self.optim.step()
            for k, v in latent_scores(z_hat.detach(), batch["z"]).items():
                sums[k] += v
        stats.update({f"train/{k}": v / self.stage2.updates_per_batch for k, v in sums.items()})
        stats["train/buffer"] = float(len(self.buffer))
        self.log_batch(stats, data.numel(), bar, collect_seconds + time.perf_counter() - start, collect_seconds)

    @torch.no_grad()
    def heldout_scores(self) -> dict:
        """MSE and cosine of z_hat against z on val-split episodes, deploying psi."""
        env = self.make_env_factory(split="val", num_envs=self.stage2.heldout_envs)(seed=999_983)
        try:
            data = env.rollout(self.stage2.heldout_steps, self.agent.policy, break_when_any_done=False)
        finally:
            env.close()
        z = self.agent.true_latent(data.select(*self.agent.true_latent.in_keys))["z_true"]
        return latent_scores(data["z_hat"], z)

    def on_segment_end(self):
        self.logger.log({f"heldout/{k}": v for k, v in self.heldout_scores().items()}, self.frames)
