"""Training entry point: ``python train.py +exp=traj20`` trains SDA stage 1.

    python train.py                               # stage 1, default model, small budget
    python train.py +exp=traj20 total_frames=2000000
    python train.py +exp=traj20 resume=true hydra.run.dir=outputs/<that run>
    python train.py -m +exp=traj1,traj5,traj20,traj50   # a sweep (Hydra multirun)

Outputs (CSV curves, wandb offline run, checkpoints) go to Hydra's run directory.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from sda.config import register_configs, sim_config, to_dataclass
from sda.models.config import ModelConfig
from sda.train.config import PPOConfig
from sda.train.logs import RunLogger
from sda.train.stage1 import run_stage1
from sda.transforms.stack import TransformsConfig

register_configs()


@hydra.main(version_base=None, config_path="conf", config_name="config")
def main(cfg: DictConfig) -> None:
    if cfg.stage != 1:
        raise ValueError(f"stage={cfg.stage}: only stage 1 is implemented so far")
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    plain = OmegaConf.to_container(cfg, resolve=True)
    logger = RunLogger(out_dir, cfg.exp_name, list(cfg.logger.backends), cfg.logger.project, cfg.logger.wandb_mode,
                       cfg.logger.progress, config=plain)
    try:
        run_stage1(plain, sim_config(cfg.env), to_dataclass(cfg.transforms, TransformsConfig),
                   to_dataclass(cfg.model, ModelConfig), to_dataclass(cfg.algo, PPOConfig), out_dir, logger)
    finally:
        logger.close()


if __name__ == "__main__":
    main()
