"""Training entry point: ``python train.py +exp=traj20`` trains SDA stage 1, and
``python train.py +exp=traj20 stage=2 stage1_checkpoint=RUN_DIR`` its adapter.

    python train.py                               # stage 1, default model, small budget
    python train.py +exp=traj20 total_frames=2000000
    python train.py +exp=traj20 resume=true hydra.run.dir=outputs/<that run>
    python train.py -m +exp=traj1,traj5,traj20,traj50   # a sweep (Hydra multirun)
    python train.py +exp=traj20 stage=2 stage1_checkpoint=outputs/<stage-1 run> total_frames=5000000

Outputs (CSV curves, wandb offline run, checkpoints) go to Hydra's run directory.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from sda.config import register_configs, sim_config, to_dataclass
from sda.models.config import ModelConfig
from sda.train.config import PPOConfig, Stage2Config
from sda.train.logs import RunLogger
from sda.train.segments import run_training
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer
from sda.transforms.stack import TransformsConfig

register_configs()


@hydra.main(version_base=None, config_path="conf", config_name="config")
def main(cfg: DictConfig) -> None:
    if cfg.stage not in (1, 2):
        raise ValueError(f"stage={cfg.stage} is unknown; expected 1 (policy) or 2 (adapter)")
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    plain = OmegaConf.to_container(cfg, resolve=True)
    logger = RunLogger(out_dir, cfg.exp_name, list(cfg.logger.backends), cfg.logger.project, cfg.logger.wandb_mode,
                       cfg.logger.progress, config=plain)
    sim, transforms = sim_config(cfg.env), to_dataclass(cfg.transforms, TransformsConfig)
    model = to_dataclass(cfg.model, ModelConfig)
    try:
        if cfg.stage == 1:
            trainer = Stage1Trainer(plain, sim, transforms, model, to_dataclass(cfg.algo, PPOConfig), out_dir, logger)
        else:
            trainer = Stage2Trainer(plain, sim, transforms, model, to_dataclass(cfg.stage2, Stage2Config), out_dir,
                                    logger)
        run_training(trainer, cfg.resume)
    finally:
        logger.close()


if __name__ == "__main__":
    main()
