"""A short stage-1 run on an easy setting must beat a random policy (the PPO stack learns)."""

import numpy as np
import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sda.config import PPOConfig, TrainConfig
from sda.models.config import ModelConfig
from sda.sim.config import make_config
from sda.sim.metrics import METRIC_NAMES
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer
from sda.transforms.stack import TransformsConfig, make_env

pytestmark = pytest.mark.slow  # trains, learns or starts processes: not in the quick loop


@torch.no_grad()
def finished_episodes(env, policy=None, steps: int = 1000, deterministic: bool = True) -> dict:
    """Run ``steps`` batched steps (random actions when ``policy`` is None); return, for
    every episode that finished, its return and metrics as lists."""
    mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with set_exploration_type(mode):
        data = env.rollout(steps, policy, break_when_any_done=False)
    done = data["next", "done"].squeeze(-1)
    out = {"return": data["next", "episode_reward"][done].squeeze(-1).tolist()}
    for key in METRIC_NAMES:
        out[key] = data["next", "episode_metrics", key][done].tolist()
    return out


# The humanoid stands 2.2-3.5 m away, in view; the policy gets hGPS (baseline + hGPS).
EASY = dict(num_scenes=1, human_speed=0.01, pause_prob=1.0, pause_min_steps=500, pause_max_steps=500,
            min_start_distance=2.2, max_start_distance=3.5, start_hidden=False, max_steps=64)


@pytest.mark.parametrize("collector, cnn_precision", [("sync", "float32"), ("overlapped", "float32"),
                                                     ("sync", "bfloat16")])
def test_short_training_beats_a_random_policy(tmp_path, collector, cnn_precision):
    """Also with ``overlapped`` collection, whose batches come from a policy one update
    old, and with the perception CNN computing in bfloat16."""
    torch.set_num_threads(2)
    sim = make_config(**EASY)
    transforms = TransformsConfig(traj_length=0)
    model = ModelConfig(privileged="hgps", core="gru", hidden_size=64, cnn_channels=4, perception_dim=32,
                        cnn_precision=cnn_precision)
    algo = PPOConfig(num_envs=16, rollout_steps=32, epochs=4, minibatches=4, lr=1e-3, collector=collector)
    cfg = TrainConfig(total_frames=12_288, checkpoint_every=12_288, env=sim, transforms=transforms, model=model,
                      algo=algo)
    logger = RunLogger(tmp_path, "learn", ["csv"], progress=False)
    trainer = Stage1Trainer(cfg, tmp_path, logger)
    trainer.train()

    def evaluate(policy):
        env = make_env(16, sim, transforms, seed=12345, primers=[trainer.agent.make_primer()])
        eps = finished_episodes(env, policy, steps=3 * 64)
        in_band = np.array(eps["follow_steps"]) / np.array(eps["episode_steps"])
        return np.array(eps["return"]), in_band

    trained_return, trained_band = evaluate(trainer.agent.actor)
    random_return, random_band = evaluate(None)
    assert len(trained_return) == len(random_return) == 48
    # The margin: the trained mean must clear the random policy's mean by four of its
    # standard errors, and be positive where random drifts around zero.
    sem = random_return.std() / np.sqrt(len(random_return))
    print(f"return trained {trained_return.mean():.1f}, random {random_return.mean():.1f} (sem {sem:.1f}); "
          f"time in band trained {trained_band.mean():.2f}, random {random_band.mean():.2f}")
    assert trained_return.mean() > random_return.mean() + 4 * sem
    assert trained_band.mean() > random_band.mean()
