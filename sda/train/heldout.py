"""The held-out evaluation a training run logs as it trains: the policy, deterministic,
on the first ``eval_episodes`` val-split episodes, through the evaluation's own loop
(``sda.envs.evaluation.evaluate_policy``), with a top-down video of val episode 0."""

from __future__ import annotations

import logging
import time

import numpy as np

from sda.config import TrainConfig
from sda.envs.evaluation import evaluate_policy
from sda.sim.metrics import PAPER_METRICS
from sda.train.logs import RunLogger

log = logging.getLogger(__name__)

HELDOUT_METRICS = (*PAPER_METRICS, "first_encounter_step")  # logged as heldout/NAME


class HeldoutEvaluation:
    """A segment-end hook: after each segment that crosses a multiple of ``eval_every``
    frames, the means of S, SPS, F, CR, ES and the first-encounter step as ``heldout/*``,
    its cost as ``time/eval_s``, and (``eval_video_steps`` > 0) the video."""

    def __init__(self, cfg: TrainConfig, make_env_factory, policy, logger: RunLogger):
        self.cfg, self.make_env_factory, self.policy, self.logger = cfg, make_env_factory, policy, logger

    def __call__(self, segment_start: int, frames: int):
        every = self.cfg.eval_every
        if frames // every > segment_start // every:
            self.evaluate(frames)

    def evaluate(self, frames: int):
        started = time.perf_counter()
        episodes = self.cfg.eval_episodes
        env = self.make_env_factory(split="val", num_envs=episodes)(seed=0)
        try:
            rows = evaluate_policy(env, self.policy, range(episodes))
        finally:
            env.close()
        stats = {f"heldout/{k}": float(np.nanmean([r[k] for r in rows])) for k in HELDOUT_METRICS}
        if self.cfg.eval_video_steps:
            self.log_video(frames)
        stats["time/eval_s"] = time.perf_counter() - started
        self.logger.log(stats, frames)
        log.info("held-out evaluation at %d frames: %s", frames,
                 ", ".join(f"{k.split('/')[1]} {v:.3f}" for k, v in stats.items()))

    def log_video(self, frames: int):
        """The first ``eval_video_steps`` steps of val episode 0, every 5th step drawn top-down.
        Drawing needs matplotlib, imported here: 0.6 s of every run's start-up otherwise."""
        from sda.envs.recording import paint_frames, record_policy_episode
        env = self.make_env_factory(split="val", num_envs=1)(seed=0)
        try:
            scene, steps = record_policy_episode(env, self.policy, 0, every=5, max_steps=self.cfg.eval_video_steps)
        finally:
            env.close()
        sim = self.cfg.env
        self.logger.log_video("heldout/episode0", paint_frames(scene, steps, sim.hfov_deg, sim.max_depth), frames)
