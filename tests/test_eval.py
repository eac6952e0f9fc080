"""The evaluation runner: fixed episodes, scripted and trained agents, clear errors."""

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule

from sda.envs import make_torchrl_env
from sda.eval.agents import load_trained_agent
from sda.eval.policy_eval import evaluate_policy
from sda.eval.rollout import run_episodes
from sda.eval.runner import evaluate
from sda.sim.config import make_config
from sda.sim.metrics import METRIC_NAMES
from sda.sim.simulator import SocialNavSim
from tests.stage_runs import stage2


def test_torchrl_evaluation_of_a_scripted_policy_equals_the_simulators_bookkeeping():
    cfg = dict(split="val", max_steps=120)
    action = torch.tensor([0.6, 0.3])
    policy = TensorDictModule(lambda pose: action.expand(pose.shape[0], 2), in_keys=["robot_pose"],
                              out_keys=["action"])
    rows = evaluate_policy(make_torchrl_env(3, **cfg), policy, [5, 1, 7, 2, 9])
    sim = SocialNavSim(make_config(**cfg), num_envs=2)
    reference = run_episodes(sim, lambda s, o: np.tile(action.numpy(), (s.num_envs, 1)), [5, 1, 7, 2, 9])
    assert [r["episode_id"] for r in rows] == [5.0, 1.0, 7.0, 2.0, 9.0]
    for got, want in zip(rows, reference):
        for key in METRIC_NAMES:
            assert got[key] == pytest.approx(want[key], rel=1e-5, nan_ok=True), key


def test_scripted_agents_over_seeds():
    rows, summary = evaluate("random", make_config(split="test", max_steps=50), episodes=3, num_envs=3,
                             seeds=[0, 1], progress=False)
    assert len(rows) == 6 and {r["run"] for r in rows} == {"0", "1"}
    assert set(summary["per_run"]) == {"0", "1"} and summary["std"]["TD"] > 0
    with pytest.raises(ValueError, match="unknown"):
        evaluate("oracle", make_config(), 1, 1)
    with pytest.raises(ValueError, match="needs checkpoints"):
        evaluate("stage2", make_config(), 1, 1)


def test_trained_agents_and_the_zero_latent_control(tmp_path, stage1_run):
    sim = make_config(split="test", max_steps=40)
    s1 = load_trained_agent("stage1", stage1_run, sim)
    zero = load_trained_agent("stage1_zero_z", stage1_run, sim)
    env = zero.make_env(sim, 2)
    td = zero.policy(env.reset())
    assert torch.equal(td["z"], torch.zeros_like(td["z"]))
    td = s1.policy(s1.make_env(sim, 2).reset())
    assert not torch.equal(td["z"], torch.zeros_like(td["z"]))
    trainer = stage2(tmp_path, stage1_run, frames=128)
    trainer.train()
    rows, summary = evaluate("stage2", sim, episodes=2, num_envs=2, checkpoints=[str(trainer.out_dir)],
                             progress=False)
    assert [r["episode_id"] for r in rows] == [0.0, 1.0] and summary["mean"]["episode_steps"] <= 40
    with pytest.raises(ValueError, match="needs a stage-2 checkpoint"):
        load_trained_agent("stage2", stage1_run, sim)
    with pytest.raises(ValueError, match="is a stage-2 one"):
        load_trained_agent("stage1", trainer.out_dir, sim)
    with pytest.raises(ValueError, match="other sensors"):
        load_trained_agent("stage1", stage1_run, make_config(depth_width=64))
    with pytest.raises(FileNotFoundError, match="no checkpoint under"):
        load_trained_agent("stage1", tmp_path, sim)
