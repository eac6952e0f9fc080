"""Train the study of issue 11 in resumable lanes, one ``train.py`` process per lane.

    python scripts/run_study.py                     # 2 lanes, 1 thread each (a 2-core machine)
    python scripts/run_study.py --lanes 4 --threads 2
    python scripts/run_study.py --dry-run           # the queue and where each run stands

The jobs are exactly those of the sweep files (``sweeps/study.yaml``, ``study_stage2.yaml``,
then the diagnosis rows ``study_stage2_boxes.yaml``, ``study_stage2_dagger.yaml`` and
``study_paper_frame.yaml``): each is run as ``train.py +sweep=NAME +exp=.. seed=..`` in its
own directory under ``results/study/``. The queue goes seed by seed, so the first seed of
every row is done before the second starts; a stage-2 job waits for its stage-1 run and
goes first once that is finished (it completes its seed's rows). Every job of the main
comparison goes before any diagnosis row's. Every job resumes from
its newest checkpoint, so the script can be stopped at any time (a session's end) and
started again. A finished run is finalized (weights only,
``python -m sda.checkpoint finalize``). Two lanes of one thread each train about twice as
fast as one of two threads on 2 cores (README, ``benchmarks/concurrent_jobs.py``).

Why not ``train.py -m +sweep=study`` with the joblib launcher: a multirun starts every job
from scratch and cannot resume one, which a study of many hours on a machine that is
stopped every few hours needs. Do not ``git stash`` or check out while lanes run: it
replaces the CSV files the trainers hold open.
"""

from __future__ import annotations

import argparse
import dataclasses
import fcntl
import subprocess
import sys
import threading
import time
from pathlib import Path

from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from sda.checkpoint import LOCK_FILE, finalize, newest_frames  # noqa: E402

MAIN_SWEEPS = ("study", "study_stage2")  # interleaved seed by seed
# diagnosis rows, after all of the main ones; boxes first: the best stage 2 so far; the
# optional privileged Baseline (hGPS) last
LATER_SWEEPS = ("study_stage2_boxes", "study_stage2_dagger", "study_paper_frame", "study_hgps")


@dataclasses.dataclass(frozen=True)
class Job:
    sweep: str
    exp: str
    seed: int
    env: str
    run_dir: Path
    total_frames: int
    needs: Path | None  # a stage-1 run that must be finished first

    def done(self) -> bool:
        return newest_frames(self.run_dir) >= self.total_frames

    def command(self, python: str, threads: int) -> list[str]:
        resume = ["resume=true"] if newest_frames(self.run_dir) else []
        return [python, str(ROOT / "train.py"), f"+sweep={self.sweep}", f"+exp={self.exp}", f"env={self.env}",
                f"seed={self.seed}", f"threads={threads}", f"hydra.run.dir={self.run_dir}", *resume]


def sweep_jobs(name: str) -> list[Job]:
    """The jobs of one sweep file, from its sweeper params and its run-directory pattern."""
    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "sweeps" / f"{name}.yaml"))  # unresolved ${...}
    sweep, params = cfg["hydra"]["sweep"], cfg["hydra"]["sweeper"]["params"]
    pattern = f"{sweep['dir']}/{sweep['subdir']}"
    jobs = []
    for seed in str(params["seed"]).split(","):
        for exp in str(params["+exp"]).split(","):
            fill = {"${exp_name}": exp, "${seed}": seed}  # exp_name is the exp file's name in every row

            def filled(text: str, fill=fill) -> Path:
                for key, value in fill.items():
                    text = text.replace(key, value)
                return ROOT / text

            stage1 = cfg.get("stage1_checkpoint")
            jobs.append(Job(name, exp, int(seed), str(params["env"]), filled(pattern), int(cfg["total_frames"]),
                            filled(stage1) if stage1 else None))
    return jobs


def study_queue(main=MAIN_SWEEPS, later=LATER_SWEEPS) -> list[Job]:
    jobs = [job for name in main for job in sweep_jobs(name)]
    jobs.sort(key=lambda job: (job.seed, main.index(job.sweep)))  # stable: rows keep their sweep order
    return jobs + [job for name in later for job in sweep_jobs(name)]


def in_use(run_dir: Path) -> bool:
    """Whether another process (another lane script, a hand-started run) trains there now:
    it holds the run directory's lock (``sda.checkpoint.claim_run_dir``)."""
    lock_path = run_dir / LOCK_FILE
    if not lock_path.exists():
        return False
    with open(lock_path, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(lock, fcntl.LOCK_UN)
        return False


class Lanes:
    def __init__(self, jobs: list[Job], python: str, threads: int, log_dir: Path):
        self.jobs, self.python, self.threads, self.log_dir = jobs, python, threads, log_dir
        self.taken: set[Path] = set()  # run directories a lane of this process is training
        self.failed: set[Path] = set()
        self.pick_lock = threading.Lock()

    def ready(self, job: Job) -> bool:
        needs_done = job.needs is None or newest_frames(job.needs) >= self.stage1_frames(job.needs)
        free = job.run_dir not in self.taken | self.failed and not in_use(job.run_dir)
        return needs_done and free and not job.done()

    def stage1_frames(self, run_dir: Path) -> int:
        return next(j.total_frames for j in self.jobs if j.run_dir == run_dir)

    def pick(self) -> Job | None | bool:
        """The next job to train; None: wait for one; False: nothing is left to do."""
        with self.pick_lock:
            left = [j for j in self.jobs if not j.done() and j.run_dir not in self.failed]
            if not left:
                return False
            # the main comparison's jobs before the diagnosis rows', and among each a ready
            # stage-2 job first: it completes its seed's rows, and it is short
            for job in sorted(left, key=lambda j: (j.sweep in LATER_SWEEPS, j.needs is None)):
                if self.ready(job):
                    self.taken.add(job.run_dir)
                    return job
            return None

    def lane(self, number: int):
        while (job := self.pick()) is not False:
            if job is None:
                time.sleep(60)
                continue
            log_path = self.log_dir / f"lane{number}.log"
            print(f"lane {number}: {job.run_dir.name} from {newest_frames(job.run_dir)} frames (log {log_path})",
                  flush=True)
            with open(log_path, "a") as out:
                rc = subprocess.call(job.command(self.python, self.threads), stdout=out, stderr=subprocess.STDOUT,
                                     cwd=ROOT)
            if rc == 0 and job.done():
                print(f"lane {number}: {job.run_dir.name} finished; finalized {finalize(job.run_dir)}", flush=True)
            elif rc != 0:
                print(f"lane {number}: {job.run_dir.name} stopped with exit code {rc}; see {log_path}", flush=True)
                self.failed.add(job.run_dir)
            with self.pick_lock:
                self.taken.discard(job.run_dir)

    def run(self, lanes: int):
        threads = [threading.Thread(target=self.lane, args=(n,)) for n in range(lanes)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--lanes", type=int, default=2, help="train.py processes at once")
    parser.add_argument("--threads", type=int, default=1, help="torch/numba threads of each")
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--dry-run", action="store_true", help="print the queue and stop")
    args = parser.parse_args(argv)
    if args.lanes < 1 or args.threads < 1:
        parser.error(f"--lanes and --threads must be at least 1, got {args.lanes} and {args.threads}")
    jobs = study_queue()
    for job in jobs:
        state = "done" if job.done() else f"{newest_frames(job.run_dir):,} of {job.total_frames:,} frames"
        print(f"{job.run_dir.relative_to(ROOT)}: {state}")
    if not args.dry_run:
        log_dir = ROOT / "results" / "study" / "lanes"
        log_dir.mkdir(parents=True, exist_ok=True)
        Lanes(jobs, args.python, args.threads, log_dir).run(args.lanes)


if __name__ == "__main__":
    main()
