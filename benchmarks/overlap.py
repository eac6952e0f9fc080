"""How far collection and the PPO update can overlap in one process: one stage-1 batch's
collection and its update (``algo.epochs`` x ``algo.minibatches`` minibatch steps), each
alone at one thread and at two, one after the other at two threads (the ``sync``
collector), and side by side in two threads of one each (what ``algo.collector=pipelined``
does).

    python benchmarks/overlap.py [--rounds 5] [overrides ...]

Builds the trainer and its in-process collector as ``train.py`` does, collects one batch
for the update to train on, then times ``--rounds`` interleaved rounds of each way (median
milliseconds per batch). The side-by-side time against the larger of the two one-thread
times says how much the GIL and the shared cores cost; against the two-thread turns, what
overlap gains. Run it on an idle machine. The last line is one JSON object of milliseconds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import torch
from common import trainer_config

from sda.train.logs import RunLogger, machine_description
from sda.train.stage1 import Stage1Trainer, next_values


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--exp", default="traj20", help="the conf/exp row")
    parser.add_argument("overrides", nargs="*", help="train.py overrides after +exp=EXP")
    args = parser.parse_args()
    cfg, _ = trainer_config(args.exp, None, args.overrides)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Stage1Trainer(cfg, Path(tmp), RunLogger(Path(tmp), "overlap", ["csv"], progress=False))
        collector = trainer.make_collector()
        trainer.start_segment(collector)
        batches = iter(collector)
        data = next(batches)
        with torch.no_grad():
            data["next", "state_value"] = next_values(data, trainer.agent.critic)
            data = trainer.gae(data)
        trainer.buffer.extend(data)
        minibatches = list(trainer.buffer)

        def update():
            for _ in range(cfg.algo.epochs):
                for batch in minibatches:
                    trainer.update(batch, {})

        side = ThreadPoolExecutor(1)
        side.submit(torch.set_num_threads, 1).result()  # the collection thread: one torch thread

        def timed(call, threads: int) -> float:
            torch.set_num_threads(threads)
            started = time.perf_counter()
            call()
            return (time.perf_counter() - started) * 1000

        def side_by_side():
            pending = side.submit(next, batches)
            update()
            pending.result()

        ways = {"collect alone, 1 thread": (lambda: side.submit(next, batches).result(), 1),
                "collect alone, 2 threads": (lambda: next(batches), 2),
                "update alone, 1 thread": (update, 1),
                "update alone, 2 threads": (update, 2),
                "in turn, 2 threads (sync)": (lambda: (next(batches), update()), 2),
                "side by side, 1 thread each (pipelined)": (side_by_side, 1)}
        for call, threads in ways.values():  # warm-up: oneDNN primitives, the allocator
            timed(call, threads)
        ms: dict[str, list[float]] = {name: [] for name in ways}
        for _ in range(args.rounds):
            for name, (call, threads) in ways.items():
                ms[name].append(timed(call, threads))
        side.shutdown()
        collector.shutdown()
    median = {name: statistics.median(values) for name, values in ms.items()}
    print(f"{machine_description(cfg.device)}; capability {torch.backends.cpu.get_cpu_capability()}; "
          f"+exp={args.exp} {' '.join(args.overrides)}: {cfg.frames_per_batch} frames per batch, "
          f"{args.rounds} rounds")
    for name, values in ms.items():
        print(f"  {name:42s} {median[name]:7.0f} ms  (min {min(values):.0f}, max {max(values):.0f})")
    bound = max(median["collect alone, 1 thread"], median["update alone, 1 thread"])
    overlapped = median["side by side, 1 thread each (pipelined)"]
    print(f"side by side / the slower side alone: {overlapped / bound:.2f}; "
          f"in turn / side by side: {median['in turn, 2 threads (sync)'] / overlapped:.2f}")
    print(json.dumps({name: round(value, 1) for name, value in median.items()}))


if __name__ == "__main__":
    main()
