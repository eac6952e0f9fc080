"""One collection step of the stage-1 policy, three ways, in milliseconds per call on one
batch of sub-envs: the agent's TensorDict chain (what collection ran before
``sda.models.collection``), the collection policy the trainer uses now, and (``--compile``)
its ``CollectionStep`` under ``torch.compile`` (Inductor's CPU backend), with the seconds
its first call spends compiling.

    python benchmarks/collection_step.py [--threads 2] [--compile] [overrides ...]
    python benchmarks/collection_step.py --stage1 RUN --exp traj20_robot --threads 1 +recipe=habitat_task

With ``--stage1 RUN`` it times one step of the stage-2 collection policy on that stage-1
run instead, and the adapter psi alone on the same step's histories, in bfloat16 and in
float32 (``stage2.adapter_precision``).

Builds the trainer for ``+exp=traj20`` as ``train.py`` does, collects one batch and times
the policies on its first step (each call on a fresh shallow copy, as the collector does).
Prints the CPU, its torch capability and each time with its ratio to the chain. Run it on
an idle machine; the last line is one JSON object of milliseconds per call.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch
from common import per_call_ms, trainer_config
from tensordict.nn import TensorDictSequential

from sda.config import apply_threads
from sda.models.adapter import Adapter
from sda.models.collection import CollectionStep
from sda.train.logs import RunLogger, machine_description
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: automatic)")
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--compile", action="store_true", help="also time CollectionStep under torch.compile")
    parser.add_argument("--exp", default="traj20", help="the conf/exp row (stage 2: the stage-1 run's)")
    parser.add_argument("--stage1", help="a stage-1 run: time the stage-2 collection policy on it instead")
    parser.add_argument("overrides", nargs="*", help="train.py overrides after +exp=EXP")
    args = parser.parse_args()
    cfg, stage2 = trainer_config(args.exp, args.stage1, args.overrides)
    threads = apply_threads(args.threads or cfg.threads)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = (Stage2Trainer if args.stage1 else Stage1Trainer)(
            cfg, Path(tmp), RunLogger(Path(tmp), "bench", ["csv"], progress=False))
        collector = trainer.make_collector()
        collector.set_seed(0)
        step = next(iter(collector))[:, 0].clone()
        collector.shutdown()
    header = (f"{machine_description(cfg.device)}; capability {torch.backends.cpu.get_cpu_capability()}; "
              f"{threads} threads; +exp={args.exp} {' '.join(stage2 + args.overrides)}: "
              f"{step.batch_size[0]} sub-envs per call")
    if args.stage1:
        report(header, stage2_ms(trainer, step, args.calls), "stage-2 collection policy (TensorDict chain)")
        return
    agent = trainer.agent
    chain = TensorDictSequential(agent.actor, agent.value_head)
    fused = CollectionStep(agent)
    tensors = [step[k] for k in fused.in_keys]
    ms = {}
    with torch.no_grad():
        ms["TensorDict chain (actor + value head)"] = per_call_ms(lambda: chain(step.clone(False)), args.calls)
        ms["collection policy (sda.models.collection)"] = per_call_ms(
            lambda: trainer.policy(step.clone(False)), args.calls)
        ms["CollectionStep alone, on tensors"] = per_call_ms(lambda: fused(*tensors), args.calls)
        if args.compile:
            compiled = torch.compile(fused, dynamic=False)
            started = time.perf_counter()
            compiled(*tensors)
            ms["compile: first call (s)"] = time.perf_counter() - started
            ms["CollectionStep under torch.compile"] = per_call_ms(lambda: compiled(*tensors), args.calls)
    report(header, ms, "TensorDict chain (actor + value head)")


def stage2_ms(trainer, step, calls: int) -> dict[str, float]:
    """The stage-2 collection policy on one step, and psi alone on that step's histories
    at each precision (a fresh adapter of the trainer's shape: the time does not depend on
    the weights)."""
    adapter = trainer.adapter
    histories = (step["feature_history"], step["action_history"].unflatten(-1, (adapter.history, -1)))
    ms = {}
    with torch.no_grad():
        ms["stage-2 collection policy (TensorDict chain)"] = per_call_ms(
            lambda: trainer.policy(step.clone(False)), calls)
        for precision in ("bfloat16", "float32"):
            psi = Adapter(adapter.history, adapter.feature_dim, adapter.action_dim, adapter.out.out_features,
                          adapter.embed.out_features, len(adapter.blocks), adapter.inputs, precision)
            ms[f"psi alone, {precision}"] = per_call_ms(lambda psi=psi: psi(*histories), calls)
    return ms


def report(header: str, ms: dict[str, float], reference: str) -> None:
    """Each time with its ratio to ``reference``'s rate; the last line one JSON object."""
    print(header)
    for name, value in ms.items():
        ratio = "" if name.startswith("compile") else f"  ({ms[reference] / value:.2f}x the chain's rate)"
        print(f"  {name:45s} {value:8.2f}{'' if name.startswith('compile') else ' ms'}{ratio}")
    print(json.dumps({k: round(v, 3) for k, v in ms.items()}))


if __name__ == "__main__":
    main()
