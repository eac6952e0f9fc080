"""Two jobs at once on a shared machine: each should keep a fair share of the cores, not
lose many times that (thread pools spinning against each other).

    python benchmarks/concurrent_jobs.py [--frames 40960]          # two trainings
    python benchmarks/concurrent_jobs.py --evaluations [--episodes 10]

Trainings (default): one ``train.py +exp=traj20`` alone, then two started ``--gap``
seconds apart with default settings (``threads=0``: each picks its threads from the cores
other processes leave idle; ``--threads 1``: one-thread lanes, alone too). Printed per
job, the one started first and the one started second: its frames/s over its own wall
time, start-up included, and its ratio to the job alone (a fair
share of 2 cores is 0.5). Evaluations: one
``evaluate.py agent=stage1`` job alone, then two together with ``threads`` for two jobs
and two that each take every core. Run it on an idle machine. The last line is one JSON
object.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

from sda.commands import eval_command, train_command

ROOT = Path(__file__).resolve().parents[1]


def training(out: Path, frames: int, threads: int = 0) -> subprocess.Popen:
    return subprocess.Popen(train_command("+exp=traj20", "logger=csv", "logger.progress=false",
                                           f"total_frames={frames}", f"checkpoint_every={frames}",
                                           f"threads={threads}", f"hydra.run.dir={out}"),
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def evaluation(out: Path, episodes: int, threads: int) -> subprocess.Popen:
    return subprocess.Popen(eval_command("agent=stage1", f"checkpoints=[{ROOT / 'results' / 'traj20_long'}]",
                                          f"episodes={episodes}", f"num_envs={episodes}", "progress=false",
                                          f"threads={threads}", f"hydra.run.dir={out}"),
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def wall_fps(frames: int, *procs) -> list[float]:
    """Each process's frames/s over its own wall time (they run at once)."""
    ends = {}
    while len(ends) < len(procs):
        for p in procs:
            if p not in ends and p.poll() is not None:
                if p.returncode != 0:
                    raise RuntimeError(f"a job failed: {' '.join(p.args)}")
                ends[p] = time.perf_counter()
        time.sleep(0.05)
    return [frames / (ends[p] - p.started) for p in procs]


def started(proc: subprocess.Popen) -> subprocess.Popen:
    proc.started = time.perf_counter()
    return proc


def timed(procs) -> float:
    start = time.perf_counter()
    for p in procs:
        if p.wait() != 0:
            raise RuntimeError(f"a job failed: {' '.join(p.args)}")
    return time.perf_counter() - start


def trainings(frames: int, gap: float, threads: int = 0) -> dict:
    shared = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (alone,) = wall_fps(frames, started(training(tmp / "alone", frames, threads)))
        first = started(training(tmp / "first", frames, threads))
        time.sleep(gap)
        second = started(training(tmp / "second", frames, threads))
        shared["first"], shared["second"] = wall_fps(frames, first, second)
    print(f"one training alone: {alone:.0f} frames/s (wall, start-up included)")
    for name, fps in shared.items():
        print(f"two at once, the one started {name}: {fps:.0f} frames/s = {fps / alone:.2f} x alone")
    return {"alone_fps": round(alone), **{f"{k}_fps": round(v) for k, v in shared.items()},
            **{f"{k}_ratio": round(v / alone, 2) for k, v in shared.items()}}


def evaluations(episodes: int) -> dict:
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        alone = timed([evaluation(tmp / "alone", episodes, cores)])
        shared = timed([evaluation(tmp / f"shared{i}", episodes, max(cores // 2, 1)) for i in range(2)])
        greedy = timed([evaluation(tmp / f"greedy{i}", episodes, cores) for i in range(2)])
    print(f"one job alone ({cores} threads): {alone:.1f} s")
    print(f"two jobs, {max(cores // 2, 1)} thread(s) each: {shared:.1f} s = {shared / alone:.2f} x one job")
    print(f"two jobs, {cores} threads each: {greedy:.1f} s = {greedy / alone:.2f} x one job")
    return {"alone_s": round(alone, 2), "two_shared_s": round(shared, 2), "two_greedy_s": round(greedy, 2),
            "shared_ratio": round(shared / alone, 2), "greedy_ratio": round(greedy / alone, 2)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluations", action="store_true", help="two evaluations instead of two trainings")
    parser.add_argument("--frames", type=int, default=81920, help="frames per training")
    parser.add_argument("--gap", type=float, default=2.0, help="seconds between the two trainings' starts")
    parser.add_argument("--threads", type=int, default=0,
                        help="threads of every training (0: each picks from the idle cores; 1: one-thread lanes)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per evaluation")
    args = parser.parse_args()
    result = evaluations(args.episodes) if args.evaluations else trainings(args.frames, args.gap, args.threads)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
