"""End-to-end training speed: the wall time of whole ``train.py`` runs, as a user gets it
(start-up, several checkpoint segments, checkpoints written), for each way to collect and
to scale, in one run, each with its ratio to one process.

    python benchmarks/train_speed.py [--frames 40960] [--only one,ddp]
    python benchmarks/train_speed.py --only one --exp proximity --threads 1
    python benchmarks/train_speed.py --only one algo.num_envs=32 algo.rollout_steps=64   # any overrides, every row
    python benchmarks/train_speed.py --only one --repeat 3 --before HEAD~3   # each row also from that commit

Rows (``+exp=traj20`` unless ``--exp`` names another row of conf/exp, 64 sub-envs x 32
steps per batch, a checkpoint every quarter):
  one          one process, every core (the default collector)
  multi_sync   algo.collector=multi_sync algo.workers=2: TorchRL's MultiSyncCollector
  pipelined    algo.collector=pipelined: a thread of this process collects the next batch
               while the learner trains (the policy lags by exactly one update); also
               stage2_pipelined and habitat_pipelined, those rows collecting so
  overlapped   algo.collector=overlapped: one worker collects while the learner trains
               (TorchRL's MultiAsyncCollector; the policy lags by one or two updates)
  overlapped2  the same with algo.workers=2
  one_fp32     one with model.cnn_precision=float32 (``one`` runs the default, auto)
  *_bf16       the row before the suffix with model.cnn_precision=bfloat16 (the perception
               CNN under bfloat16 autocast: pays on CPUs with AMX or AVX512-BF16), and for
               stage2_bf16 also stage2.adapter_precision=bfloat16
  distributed  algo.collector=distributed algo.workers=2: TorchRL's DistributedCollector
  ddp          torchrun --nproc_per_node=2: two DD-PPO ranks (gloo), half the cores each
  stage2       the adapter (stage 2) on a tiny stage-1 run made first (untimed)
  habitat      algo=habitat: Habitat's social-nav PPO settings (24 envs x 128 steps, 1 epoch)
  habitat_network  the same with model=habitat: Habitat's ResNet-18 and 2-layer LSTM of 512
Worker and rank rows keep the frames per batch of ``one`` (32 sub-envs per worker or
rank), so every row learns from the same batch size. Each row also prints the median
milliseconds per batch of collection and of training inside the loop (from the run's
``time/`` logs, first batch left out), which the machine's noise moves less than the
wall time. The header names the CPU, torch's CPU capability and the precision
``model.cnn_precision=auto`` picks on it; the closing advice names the fastest row that was
measured. ``--before REV`` also runs every row from that git revision (checked out in a
temporary worktree, interleaved with this checkout's runs, so both meet the same machine;
each checkout first makes one untimed 2,048-frame run, which compiles and caches numba's
kernels: a fresh worktree would otherwise pay that in its first timed run)
and prints this checkout's ratio to it: a change's speed-up measured in one run. Run it on
an idle machine; the last line is one JSON object of frames/s per row.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from sda.commands import train_command
from sda.eval.plots import read_curve
from sda.models.encoders import compute_dtype
from sda.train.logs import machine_description

ROOT = Path(__file__).resolve().parents[1]
CORES = os.cpu_count() or 1
TRAIN = train_command()
TORCHRUN = train_command(processes=2)
HALF = max(CORES // 2, 1)
# name -> (launcher, overrides): every row trains +exp=traj20 for the same frames
ROWS = {
    "one": (TRAIN, [f"threads={CORES}"]),
    "multi_sync": (TRAIN, [f"threads={CORES}", "algo.collector=multi_sync", "algo.workers=2", "algo.num_envs=32"]),
    "overlapped": (TRAIN, [f"threads={CORES}", "algo.collector=overlapped"]),
    "pipelined": (TRAIN, [f"threads={CORES}", "algo.collector=pipelined"]),
    "overlapped2": (TRAIN, [f"threads={CORES}", "algo.collector=overlapped", "algo.workers=2", "algo.num_envs=32"]),
    "distributed": (TRAIN, [f"threads={CORES}", "algo.collector=distributed", "algo.workers=2", "algo.num_envs=32"]),
    "ddp": (TORCHRUN, [f"threads={HALF}", "algo.num_envs=32"]),
    "stage2": (TRAIN, [f"threads={CORES}", "stage=2"]),
    "habitat": (TRAIN, [f"threads={CORES}", "algo=habitat"]),  # Habitat's PPO settings, our network
    "habitat_network": (TRAIN, [f"threads={CORES}", "algo=habitat", "model=habitat"]),  # and its network
}
BF16 = ["model.cnn_precision=bfloat16"]
ROWS["one_fp32"] = (TRAIN, [*ROWS["one"][1], "model.cnn_precision=float32"])  # auto (the default) against both
ROWS.update({f"{name}_bf16": (ROWS[name][0], [*ROWS[name][1], *BF16]) for name in ("one", "overlapped", "overlapped2")})
ROWS.update({f"{name}_pipelined": (ROWS[name][0], [*ROWS[name][1], "algo.collector=pipelined"])
             for name in ("stage2", "habitat")})
ROWS["stage2_bf16"] = (TRAIN, [*ROWS["stage2"][1], *BF16, "stage2.adapter_precision=bfloat16"])


def in_loop_ms(run_dir: Path) -> tuple[float, float]:
    """Median collection and training milliseconds per batch inside the loop (after the
    first batch), from the run's own ``time/`` logs: what start-up and checkpoints leave."""
    frames, fps = read_curve(run_dir, "time/frames_per_s")
    _, shares = read_curve(run_dir, "time/collect_share")
    seconds = np.diff(frames) / fps[1:]  # each batch's frames over its own rate
    return 1000 * float(np.median(seconds * shares[1:])), 1000 * float(np.median(seconds * (1 - shares[1:])))


def machine_seconds() -> tuple[float, float] | None:
    """CPU seconds the whole machine has spent busy, and stolen by the hypervisor (a
    virtual machine's host running other guests), since boot: Linux's /proc/stat; None
    where there is none."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None
    tick = os.sysconf("SC_CLK_TCK")
    user, nice, system, _idle, _iowait, irq, softirq, steal = fields[:8]
    return (user + nice + system + irq + softirq) / tick, steal / tick


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(cmd: list[str], checkout: Path = ROOT) -> tuple[float, str]:
    """The command's wall seconds, and what else took the machine meanwhile: the CPU
    seconds of other processes (the machine's busy time less the run's own) and of the
    hypervisor's steal, the two causes of a slow run that the run itself cannot see."""
    start, before, own = time.perf_counter(), machine_seconds(), children_cpu()
    env = {**os.environ, "PYTHONPATH": str(checkout)}  # that checkout's sda, whatever is installed
    proc = subprocess.run(cmd, cwd=checkout, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    wall, after, own = time.perf_counter() - start, machine_seconds(), children_cpu() - own
    if before is None or after is None:
        return wall, "machine load unknown"
    others, steal = after[0] - before[0] - own, after[1] - before[1]
    return wall, f"other processes {max(others, 0):.1f} CPU-s, steal {steal:.1f} s"


def row_overrides(name: str, args, tmp: str) -> list[str]:
    """The train.py overrides of one row; a stage-2 row first trains its tiny stage-1 run
    (untimed, once per row), sharing the row's model settings."""
    launcher, overrides = ROWS[name]
    if args.threads and launcher is TRAIN:
        overrides = [f"threads={args.threads}" if o.startswith("threads=") else o for o in overrides]
    if name.startswith("stage2"):
        stage1 = Path(tmp) / f"{name}_stage1"
        if not stage1.is_dir():
            timed([*TRAIN, f"+exp={args.exp}", "env=train", "logger=csv", "total_frames=2048", "checkpoint_every=2048",
                   *args.overrides, *[o for o in overrides if o != "stage=2"], f"hydra.run.dir={stage1}"])
        overrides = [*overrides, f"stage1_checkpoint={stage1}"]
    return overrides


@contextlib.contextmanager
def checkouts(before: str | None, tmp: Path, parser):
    """Row-name suffix -> the checkout its runs start from: this one (""), and with
    ``before`` that revision in a temporary git worktree ("@REV"), removed afterwards."""
    if before is None:
        yield {"": ROOT}
        return
    git = ["git", "-C", str(ROOT)]
    if subprocess.run([*git, "rev-parse", "--verify", "--quiet", f"{before}^{{commit}}"],
                      capture_output=True).returncode != 0:
        parser.error(f"--before {before}: not a commit of {ROOT}")
    tree = tmp / "before"
    subprocess.run([*git, "worktree", "add", "--detach", "--quiet", str(tree), before], check=True)
    try:
        yield {"": ROOT, f"@{before}": tree}
    finally:
        subprocess.run([*git, "worktree", "remove", "--force", str(tree)], check=False)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=40960, help="frames per row (a multiple of 8,192)")
    parser.add_argument("--only", default=",".join(ROWS), help=f"rows, comma-separated, of {list(ROWS)}")
    parser.add_argument("--exp", default="traj20", help="the conf/exp row every run trains (stage2 needs a latent)")
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads of the one-process rows (default: every core; the study's lanes use 1)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs of each row, interleaved; the table gives min / median / max")
    parser.add_argument("--before", default=None, metavar="REV",
                        help="also run every row from this git revision, interleaved; print the ratios to it")
    parser.add_argument("overrides", nargs="*", help="train.py overrides given to every row")
    args = parser.parse_args()
    rows = args.only.split(",")
    unknown = sorted(set(rows) - set(ROWS))
    if unknown:
        parser.error(f"unknown rows {unknown}; choose from {list(ROWS)}")
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: give at least 1")
    if not (ROOT / "conf" / "exp" / f"{args.exp}.yaml").is_file():
        parser.error(f"--exp {args.exp}: no conf/exp/{args.exp}.yaml")
    common = [f"+exp={args.exp}", "env=train", "logger=csv", "logger.progress=false", f"total_frames={args.frames}",
              f"checkpoint_every={args.frames // 4}", *args.overrides]
    auto = compute_dtype("auto", torch.device("cpu")) or torch.float32
    print(f"{machine_description()}; torch CPU capability {torch.backends.cpu.get_cpu_capability()}; "
          f"model.cnn_precision=auto computes in {auto}; "
          f"ATEN_CPU_CAPABILITY={os.environ.get('ATEN_CPU_CAPABILITY', '')} "
          f"ONEDNN_MAX_CPU_ISA={os.environ.get('ONEDNN_MAX_CPU_ISA', '')}", flush=True)
    runs, used = {}, {}
    with tempfile.TemporaryDirectory() as tmp, checkouts(args.before, Path(tmp), parser) as trees:
        for i, checkout in enumerate(trees.values()):  # untimed: a new worktree compiles numba's kernels first
            timed([*TRAIN, *common, "total_frames=2048", "checkpoint_every=2048", f"hydra.run.dir={tmp}/warm{i}"],
                  checkout)
        for repeat in range(args.repeat):  # rows interleaved, so a drift of the machine touches each alike
            for name in rows:
                overrides = row_overrides(name, args, tmp)
                for suffix, checkout in trees.items():
                    label = name + suffix
                    used[label] = overrides
                    run_dir = Path(tmp) / f"{label}_{repeat}"
                    seconds, load = timed([*ROWS[name][0], *common, *overrides, f"hydra.run.dir={run_dir}"], checkout)
                    runs.setdefault(label, []).append(args.frames / seconds)
                    collect, train = in_loop_ms(run_dir)
                    print(f"{label:12s} run {repeat + 1}/{args.repeat}: {runs[label][-1]:7.0f} frames/s "
                          f"({seconds:.1f} s wall; {load}); per batch in the loop: collect {collect:.0f} ms, "
                          f"train {train:.0f} ms  [{' '.join(overrides)}]", flush=True)
    fps = {name: float(np.median(values)) for name, values in runs.items()}
    for name, values in runs.items():
        ratio = f" = {fps[name] / fps['one']:.2f} x one" if "one" in fps and name in rows and name != "one" else ""
        print(f"{name:12s} median {fps[name]:7.0f} frames/s (min {min(values):.0f}, max {max(values):.0f}, "
              f"{len(values)} runs){ratio}")
    for suffix in list(trees)[1:]:
        for name in rows:
            print(f"{name:12s} this checkout / {args.before}: {fps[name] / fps[name + suffix]:.2f}")
    print(f"{args.frames} frames per row of +exp={args.exp} {' '.join(args.overrides)}, {CORES} cores")
    stage1_rows = {name: value for name, value in fps.items() if not name.startswith("stage2")}
    if len(stage1_rows) > 1:
        best = max(stage1_rows, key=stage1_rows.get)
        print(f"fastest stage-1 setting measured on this CPU: {best} ({' '.join(used[best])}), "
              f"{stage1_rows[best]:.0f} frames/s")
    print(json.dumps({name: round(value, 1) for name, value in fps.items()}))


if __name__ == "__main__":
    main()
