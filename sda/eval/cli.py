"""``sda-eval`` / ``python -m sda.eval`` / ``python evaluate.py``: any agent on the same fixed
episodes, with the paper's metrics.

    python evaluate.py                                       # heuristic expert, 8 test episodes
    python evaluate.py agent=random episodes=100 num_envs=10 seeds=[0,1,2]
    python evaluate.py agent=stage1 checkpoints=[outputs/A,outputs/B] episodes=100
    python evaluate.py agent=stage1_zero_z checkpoints=[outputs/A]   # the no-adaptation control
    python evaluate.py agent=stage2 checkpoints=[outputs/S2] hold_every=100
    python evaluate.py agent=heuristic episodes=10 videos=[3,7]      # also top-down GIFs

Writes ``episodes.csv`` (one row per episode and run), ``summary.json`` (per-run means,
their mean and standard deviation over runs) and any requested GIFs to Hydra's run
directory.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from sda.checkpoint import claim_run_dir, log_files_checked, refuse_full_disk
from sda.config import apply_threads, eval_config, launcher_jobs, register_configs
from sda.eval.runner import EVALUATION_FILES, evaluate, record_videos, write_evaluation
from sda.eval.tables import metrics_table
from sda.resources import config_dirs

log = logging.getLogger(__name__)
register_configs()


def main() -> None:
    """The command: refuse a full disk before Hydra writes there, then run."""
    refuse_full_disk(sys.argv[1:], "evaluation")
    run()


@hydra.main(version_base=None, config_path=str(config_dirs()[0]), config_name="evaluate")
def run(node: DictConfig) -> None:
    cfg = eval_config(node)
    apply_threads(cfg.threads, launcher_jobs())
    out = Path(HydraConfig.get().runtime.output_dir)
    with claim_run_dir(out, resume=False, what="evaluation"):
        try:
            with log_files_checked():
                write_outputs(cfg, out)
        except OSError:
            for name in EVALUATION_FILES:  # all of an evaluation or none: the directory stays usable
                (out / name).unlink(missing_ok=True)
            raise


def write_outputs(cfg, out: Path):
    rows, summary = evaluate(cfg)
    write_evaluation(out, rows, summary)
    for path in record_videos(cfg, out) if cfg.videos else []:
        log.info("video %s", path)
    print(metrics_table({f"{cfg.agent} ({cfg.env.split}, {cfg.episodes} episodes)": rows}))
    log.info("per-episode metrics in %s, summary in %s", out / "episodes.csv", out / "summary.json")

