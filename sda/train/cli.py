"""``sda-train`` / ``python -m sda.train`` / ``python train.py``: stage 1 or stage 2.

    sda-train +exp=traj20                               # stage 1 on the study's task and budget
    sda-train +exp=traj20 +preset=quick                 # a 20,000-frame try on the small apartments
    sda-train +exp=traj20 resume=true hydra.run.dir=outputs/<that run>
    sda-train -m +sweep=main_table resume=auto            # start or continue every job of a sweep
    sda-train -m +exp=traj1,traj5,traj20,traj50         # a sweep (Hydra multirun)
    sda-train -m +sweep=study                           # a paper table's sweep file
    sda-train +exp=traj20 stage=2 stage1_checkpoint=outputs/<stage-1 run> total_frames=5000000

Outputs (CSV curves, wandb offline run, checkpoints) go to Hydra's run directory.
SIGTERM, SIGINT or SIGUSR1 stops a run at the next batch boundary with a checkpoint and
exit code 75 (``EXIT_INTERRUPTED``); ``resume=auto`` then continues it.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from sda.checkpoint import claim_run_dir, refuse_full_disk, resume_wanted
from sda.config import apply_threads, launcher_jobs, register_configs, train_config
from sda.resources import config_dirs
from sda.train.distributed import close, init_ranks, same_on_all_ranks
from sda.train.interruption import EXIT_INTERRUPTED, TrainingInterrupted
from sda.train.logs import RunLogger, write_run_info
from sda.train.segments import run_training
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer

log = logging.getLogger(__name__)
register_configs()
TRAINERS = {1: Stage1Trainer, 2: Stage2Trainer}  # cfg.stage -> trainer


def run_group(exp_name: str) -> str:
    """The wandb group of this run: the sweep's name (its directory) in a multirun, else
    the experiment's name, so the seeds of one row or table are seen together."""
    hydra_cfg = HydraConfig.get()
    return Path(hydra_cfg.sweep.dir).name if hydra_cfg.mode == RunMode.MULTIRUN else exp_name


def main() -> None:
    """The command: refuse a full disk before Hydra writes there, then run."""
    refuse_full_disk(sys.argv[1:], "training run")
    run()


@hydra.main(version_base=None, config_path=str(config_dirs()[0]), config_name="config")
def run(node: DictConfig) -> None:
    cfg = train_config(node)
    threads = apply_threads(cfg.threads, launcher_jobs())
    ranks = init_ranks(cfg.device)  # torchrun: DD-PPO over ranks
    interrupted = None
    try:
        out_dir = Path(same_on_all_ranks(HydraConfig.get().runtime.output_dir, "run directory", ranks))
        same_on_all_ranks(cfg.to_dict(), "config", ranks)
        # rank 0 owns the run directory; the others log beside it, for debugging
        own_dir = out_dir if ranks.main else out_dir / f"rank{ranks.rank}"
        logging_cfg = cfg.logger
        resume = resume_wanted(cfg.resume, out_dir)
        with claim_run_dir(own_dir, resume, "training run"):
            write_run_info(own_dir, cfg.device, threads)
            logger = RunLogger(own_dir, cfg.exp_name, logging_cfg.backends if ranks.main else ["csv"],
                               logging_cfg.project, logging_cfg.wandb_mode, logging_cfg.progress and ranks.main,
                               config=cfg.to_dict(),
                               group=run_group(cfg.exp_name),
                               tags=[cfg.exp_name, f"stage{cfg.stage}", f"seed{cfg.seed}"])
            try:
                run_training(TRAINERS[cfg.stage](cfg, out_dir, logger, ranks), resume)
            except TrainingInterrupted as stopped:
                interrupted = stopped
            finally:
                logger.close()
    finally:
        close(ranks)
    if interrupted is not None:  # after the lock and the process group are released
        log.warning("%s", interrupted)
        sys.exit(EXIT_INTERRUPTED)
