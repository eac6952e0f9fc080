"""Does ``torch.compile`` pay for the PPO update? The perception encoder's forward and
backward on one minibatch (most of the update's arithmetic), eager against compiled
(Inductor's CPU backend), with the seconds its first compiled call takes.

    python benchmarks/compile_encoder.py [--threads 1] [--minibatch 1024] [overrides ...]
    python benchmarks/compile_encoder.py --threads 1 +exp=baseline +recipe=habitat_task

Builds the agent of the given train.py overrides (default ``+exp=traj20``) for its env's
observations, fills a minibatch with depth images and boxes of the first reset, and times
``encoder(depth, bbox).sum().backward()`` eager and compiled, interleaved. Also prints
the compiled graph's break count (0: the whole forward is one graph). Run it on an idle
machine; the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from common import ROOT, per_call_ms
from hydra import compose, initialize_config_dir

from sda.config import apply_threads, register_configs, train_config
from sda.models.config import ObsShape
from sda.models.policy import build_agent
from sda.train.logs import machine_description
from sda.transforms import make_env


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: automatic)")
    parser.add_argument("--minibatch", type=int, default=1024, help="frames per forward and backward")
    parser.add_argument("--calls", type=int, default=10)
    parser.add_argument("overrides", nargs="*", default=["+exp=traj20"], help="train.py overrides")
    args = parser.parse_args()
    register_configs()
    with initialize_config_dir(str(ROOT / "conf"), version_base=None):
        cfg = train_config(compose("config", args.overrides))
    threads = apply_threads(args.threads or cfg.threads)
    env = make_env(1, cfg.env, cfg.transforms)
    try:
        obs, first = ObsShape.from_specs(env.observation_spec, env.action_spec), env.reset()
    finally:
        env.close()
    encoder = build_agent(cfg.model, obs).inputs.module.perception
    generator = torch.Generator().manual_seed(0)
    depth = first["depth"][:1].expand(args.minibatch, *first["depth"].shape[1:]) * (
        1 + 0.1 * torch.rand(args.minibatch, *first["depth"].shape[1:], generator=generator))
    bbox = first["bbox"][:1].expand(args.minibatch, *first["bbox"].shape[1:]).clone()

    def step(module):
        module(depth, bbox).sum().backward()

    breaks = torch._dynamo.explain(encoder)(depth, bbox).graph_break_count
    torch._dynamo.reset()
    compiled = torch.compile(encoder)
    started = time.perf_counter()
    step(compiled)
    ms = {"compile: first call (s)": time.perf_counter() - started}
    for _ in range(2):  # interleaved, so a drift of the machine touches both alike
        ms.setdefault("eager", []).append(per_call_ms(lambda: step(encoder), args.calls, warmup=1))
        ms.setdefault("compiled", []).append(per_call_ms(lambda: step(compiled), args.calls, warmup=1))
    eager, fast = min(ms["eager"]), min(ms["compiled"])
    print(f"{machine_description(cfg.device)}; capability {torch.backends.cpu.get_cpu_capability()}; {threads} "
          f"threads; {' '.join(args.overrides)}: perception encoder, {args.minibatch} frames of "
          f"{tuple(depth.shape[1:])} depth per forward and backward; graph breaks when compiled: {breaks}")
    print(f"  eager      {eager:8.1f} ms (best of 2 x {args.calls} calls)")
    print(f"  compiled   {fast:8.1f} ms ({eager / fast:.2f}x eager's rate); first call "
          f"{ms['compile: first call (s)']:.1f} s")
    print(json.dumps({"eager_ms": round(eager, 2), "compiled_ms": round(fast, 2), "graph_breaks": breaks,
                      "first_call_s": round(ms["compile: first call (s)"], 2)}))


if __name__ == "__main__":
    main()
