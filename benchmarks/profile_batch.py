"""Where one stage-1 batch goes: collection (simulator, policy inference, the env and
transform plumbing around them) and the PPO update (advantages, the trunk's forward,
the loss, backward, the optimiser), in milliseconds per batch of ``+exp=traj20``.

    python benchmarks/profile_batch.py [--batches 4] [--threads 2] [overrides ...]
    python benchmarks/profile_batch.py model.cnn_channels=4 algo.num_envs=64

Builds the trainer and its sync collector as ``train.py`` does, plays one batch to warm
up, then times ``--batches`` batches with wrappers around the parts (no profiler
overhead on the hot paths). Prints the CPU model, ``torch.backends.cpu.get_cpu_capability()``
and the precision ``model.cnn_precision`` chose. Run it on an idle machine. The last
line is one JSON object of milliseconds per batch.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from sda.config import apply_threads, register_configs, train_config
from sda.models.encoders import compute_dtype
from sda.sim.simulator import SocialNavSim
from sda.train import stage1
from sda.train.logs import RunLogger, machine_description
from sda.train.stage1 import Stage1Trainer

ROOT = Path(__file__).resolve().parents[1]
SPENT: dict[str, float] = defaultdict(float)


def timing(name: str, function):
    """``function``, adding its wall time to ``SPENT[name]`` on every call."""
    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            SPENT[name] += time.perf_counter() - start
    return timed


def instrument(trainer: Stage1Trainer) -> None:
    """Wrap the parts a batch is made of (this process only: a sync collector)."""
    SocialNavSim.step = timing("collect: simulator step", SocialNavSim.step)
    SocialNavSim.reset = timing("collect: simulator reset", SocialNavSim.reset)
    trainer.policy.forward = timing("collect: policy inference", trainer.policy.forward)
    stage1.next_values = timing("train: next values + GAE", stage1.next_values)
    trainer.gae.forward = timing("train: next values + GAE", trainer.gae.forward)
    trainer.minibatch_loss = timing("train: trunk forward + loss", trainer.minibatch_loss)
    backward = torch.Tensor.backward
    torch.Tensor.backward = timing("train: backward", backward)
    trainer.optim.step = timing("train: clip + optimiser step", trainer.optim.step)
    clip = torch.nn.utils.clip_grad_norm_
    stage1.torch.nn.utils.clip_grad_norm_ = timing("train: clip + optimiser step", clip)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--batches", type=int, default=4)
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: automatic)")
    parser.add_argument("overrides", nargs="*", help="train.py overrides after +exp=traj20")
    args = parser.parse_args()
    register_configs()
    with initialize_config_dir(str(ROOT / "conf"), version_base=None):
        node = compose("config", ["+exp=traj20", "logger=csv", "logger.progress=false", *args.overrides])
    cfg = train_config(node)
    threads = apply_threads(args.threads or cfg.threads)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Stage1Trainer(cfg, Path(tmp), RunLogger(Path(tmp), "profile", ["csv"], progress=False))
        collector = trainer.make_collector()
        batches = iter(collector)
        trainer.start_segment(collector)
        bar = type("NoBar", (), {"update": lambda *a: None, "set_postfix": lambda *a, **k: None})()
        trainer.train_batch(next(batches), bar, 0.0)  # warm-up: first-call costs
        instrument(trainer)
        total_collect = total_train = 0.0
        for _ in range(args.batches):
            start = time.perf_counter()
            data = next(batches)
            middle = time.perf_counter()
            trainer.train_batch(data, bar, middle - start)
            collector.update_policy_weights_()
            total_collect += middle - start
            total_train += time.perf_counter() - middle
        collector.shutdown()
    per = {name: 1000 * seconds / args.batches for name, seconds in SPENT.items()}
    per["collect: env, transforms, TensorDict"] = 1000 * total_collect / args.batches - sum(
        v for k, v in per.items() if k.startswith("collect:"))
    per["train: buffer, logging, rest"] = 1000 * total_train / args.batches - sum(
        v for k, v in per.items() if k.startswith("train:"))
    per["collect (total)"] = 1000 * total_collect / args.batches
    per["train (total)"] = 1000 * total_train / args.batches
    dtype = compute_dtype(cfg.model.cnn_precision, torch.device(cfg.device))
    print(f"{machine_description(cfg.device)}; capability {torch.backends.cpu.get_cpu_capability()}; "
          f"{threads} threads; model.cnn_precision={cfg.model.cnn_precision} -> {dtype or torch.float32}")
    print(f"+exp=traj20 {' '.join(args.overrides)}: {cfg.frames_per_batch} frames per batch, "
          f"{args.batches} batches timed")
    for name in sorted(per, key=lambda k: (k.split(":")[0].split(" ")[0], "(total)" in k, -per[k])):
        print(f"  {name:40s} {per[name]:8.1f} ms")
    frames_per_s = cfg.frames_per_batch / (total_collect + total_train) * args.batches
    print(f"in the loop: {frames_per_s:.0f} frames/s")
    print(json.dumps({k: round(v, 1) for k, v in per.items()} | {"frames_per_s": round(frames_per_s)}))


if __name__ == "__main__":
    main()
