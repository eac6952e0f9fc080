"""Where one stage-1 batch goes: collection (simulator, policy inference, the env and
transform plumbing around them) and the PPO update (advantages, the trunk's forward and
the loss, backward, the optimiser), in milliseconds per batch of ``+exp=traj20``; with
``--stage1 RUN`` one stage-2 batch on that stage-1 run (the update: the true latent, the
replay buffer, the adapter's updates).

    python benchmarks/profile_batch.py [--batches 4] [--threads 2] [overrides ...]
    python benchmarks/profile_batch.py model.cnn_channels=4 algo.num_envs=64
    python benchmarks/profile_batch.py --stage1 results/habitat_main/traj20_robot_seed0 --exp traj20_robot \
        --threads 1 +recipe=habitat_task

Builds the trainer and its sync collector as ``train.py`` does, plays one batch to warm
up, then trains ``--batches`` batches (one checkpoint segment, the trainer's own loop) and
reads the phase times the trainer itself logs
with every batch (``time/*_ms``: ``sda.train.timing``), as every training run does.
Prints the CPU model, ``torch.backends.cpu.get_cpu_capability()`` and the precision
``model.cnn_precision`` chose. Run it on an idle machine. The last line is one JSON
object of milliseconds per batch.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import statistics
import tempfile
from pathlib import Path

import torch
from common import trainer_config

from sda.config import apply_threads
from sda.models.encoders import compute_dtype
from sda.train.logs import RunLogger, machine_description
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer

# the trainer's logged phase (time/NAME_ms) -> how this table names it
PHASES = {"simulate": "collect: simulator (step and reset)", "infer": "collect: policy inference",
          "plumbing": "collect: env, transforms, TensorDict", "collect": "collect (total)",
          "update_advantages": "train: next values + GAE", "update_loss": "train: trunk forward + loss",
          "update_backward": "train: backward", "update_optimiser": "train: clip + optimiser step",
          "update_true_latent": "train: true z of the batch (mu)", "update_buffer": "train: replay buffer in and out",
          "update_adapter": "train: adapter forward, loss, backward, Adam", "update": "train (total)"}


def logged_means(scalars: Path, skip: int) -> dict[str, float]:
    """The mean of each ``time/NAME_ms`` the trainer logged (those of its stage), after its
    first ``skip`` batches."""
    means = {}
    for name in PHASES:
        if not (scalars / "time" / f"{name}_ms.csv").is_file():
            continue
        with open(scalars / "time" / f"{name}_ms.csv") as f:
            values = [float(row[1]) for row in csv.reader(f)][skip:]
        means[PHASES[name]] = statistics.fmean(values)
    return means


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--batches", type=int, default=4)
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: automatic)")
    parser.add_argument("--exp", default="traj20", help="the conf/exp row (stage 2: the stage-1 run's)")
    parser.add_argument("--stage1", help="a stage-1 run: profile a stage-2 batch on it instead")
    parser.add_argument("overrides", nargs="*", help="train.py overrides after +exp=EXP")
    args = parser.parse_args()
    cfg, stage2 = trainer_config(args.exp, args.stage1, args.overrides)
    frames = (1 + args.batches) * cfg.frames_per_batch  # the first batch: warm-up, first-call costs
    cfg = dataclasses.replace(cfg, total_frames=frames, checkpoint_every=frames)
    threads = apply_threads(args.threads or cfg.threads)
    with tempfile.TemporaryDirectory() as tmp:
        logger = RunLogger(Path(tmp), "profile", ["csv"], progress=False)
        (Stage2Trainer if args.stage1 else Stage1Trainer)(cfg, Path(tmp), logger).train()  # one segment
        per = logged_means(logger.scalars_dir, skip=1)
    per["train: buffer, logging, rest"] = per["train (total)"] - sum(
        v for k, v in per.items() if k.startswith("train:"))
    dtype = compute_dtype(cfg.model.cnn_precision, torch.device(cfg.device))
    print(f"{machine_description(cfg.device)}; capability {torch.backends.cpu.get_cpu_capability()}; "
          f"{threads} threads; model.cnn_precision={cfg.model.cnn_precision} -> {dtype or torch.float32}")
    print(f"+exp={args.exp} {' '.join(stage2 + args.overrides)}: {cfg.frames_per_batch} frames per batch, "
          f"{args.batches} batches timed")
    for name in sorted(per, key=lambda k: (k.split(":")[0].split(" ")[0], "(total)" in k, -per[k])):
        print(f"  {name:40s} {per[name]:8.1f} ms")
    frames_per_s = cfg.frames_per_batch / (per["collect (total)"] + per["train (total)"]) * 1000
    print(f"in the loop: {frames_per_s:.0f} frames/s")
    print(json.dumps({k: round(v, 1) for k, v in per.items()} | {"frames_per_s": round(frames_per_s)}))


if __name__ == "__main__":
    main()
