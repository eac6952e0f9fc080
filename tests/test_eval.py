"""The evaluation runner: fixed episodes, scripted and trained agents, clear errors."""

import dataclasses

import pytest
import torch
from tensordict.nn import TensorDictModule

from sda.agents.policies import HeuristicPolicy
from sda.config import EvalConfig
from sda.envs import make_torchrl_env
from sda.envs.evaluation import evaluate_policy
from sda.eval.runner import evaluate, summarize
from sda.models.loading import load_agent
from sda.sim.config import make_config
from sda.sim.metrics import METRIC_NAMES
from sda.sim.simulator import SocialNavSim
from tests.stage_runs import stage2


def test_batched_queued_evaluation_equals_each_episode_played_alone():
    """Which sub-env plays an episode, and in what order, changes nothing."""
    cfg = dict(split="val", max_steps=120)
    action = torch.tensor([0.6, 0.3])
    policy = TensorDictModule(lambda pose: action.expand(pose.shape[0], 2), in_keys=["robot_pose"],
                              out_keys=["action"])
    rows = evaluate_policy(make_torchrl_env(3, **cfg), policy, [5, 1, 7, 2, 9])
    assert [r["episode_id"] for r in rows] == [5.0, 1.0, 7.0, 2.0, 9.0]
    for row in rows:
        sim = SocialNavSim(make_config(**cfg), num_envs=1)
        sim.reset(episode_ids=[int(row["episode_id"])])
        done = False
        while not done:
            _, _, term, trunc = sim.step(action.numpy()[None])
            done = bool(term[0] or trunc[0])
        for key in METRIC_NAMES:
            assert row[key] == pytest.approx(sim.episode_metrics[0][key], nan_ok=True), key
        assert row["scene_index"] == sim.episode_metrics[0]["scene_index"]


def test_heuristic_expert_finds_the_humanoid_on_test_scenes():
    env = make_torchrl_env(4, split="test", max_steps=600)
    rows = evaluate_policy(env, HeuristicPolicy(env), range(4))
    assert [r["S"] for r in rows] == [1.0, 1.0, 1.0, 1.0]
    assert summarize(rows)["SPS"] > 0.7
    assert summarize(rows)["F"] > 0.3


def test_scripted_agents_over_seeds():
    cfg = EvalConfig(agent="random", env=make_config(split="test", max_steps=50), episodes=3, num_envs=3,
                     seeds=[0, 1], progress=False)
    rows, summary = evaluate(cfg)
    assert len(rows) == 6 and {r["run"] for r in rows} == {"0", "1"}
    assert set(summary["per_run"]) == {"0", "1"} and summary["std"]["TD"] > 0
    again, _ = evaluate(cfg)
    assert repr(again) == repr(rows)  # a seed fixes the random policy's actions (repr: NaN FD compares equal)
    with pytest.raises(ValueError, match="unknown"):
        evaluate(dataclasses.replace(cfg, agent="oracle"))
    with pytest.raises(ValueError, match="needs checkpoints"):
        evaluate(dataclasses.replace(cfg, agent="stage2"))
    with pytest.raises(ValueError, match="hold_every=2 applies to agent=stage2 only"):
        evaluate(dataclasses.replace(cfg, hold_every=2))


def test_trained_agents_and_the_zero_latent_control(tmp_path, stage1_run):
    sim = make_config(split="test", max_steps=40)
    s1 = load_agent(stage1_run, "stage1", sim)
    zero = load_agent(stage1_run, "stage1_zero_z", sim)
    assert "human_traj" in s1.policy.in_keys and "human_traj" not in zero.policy.in_keys
    env = zero.make_env(sim, 2)
    td = zero.policy(env.reset())
    assert torch.equal(td["z"], torch.zeros_like(td["z"]))
    td = s1.policy(s1.make_env(sim, 2).reset())
    assert not torch.equal(td["z"], torch.zeros_like(td["z"]))
    trainer = stage2(tmp_path, stage1_run, frames=128)
    trainer.train()
    cfg = EvalConfig(agent="stage2", env=sim, episodes=2, num_envs=2, checkpoints=[str(trainer.out_dir)],
                     progress=False)
    rows, summary = evaluate(cfg)
    assert [r["episode_id"] for r in rows] == [0.0, 1.0] and summary["mean"]["episode_steps"] <= 40
    with pytest.raises(ValueError, match="needs a stage-2 checkpoint"):
        load_agent(stage1_run, "stage2", sim)
    with pytest.raises(ValueError, match="is a stage-2 one"):
        load_agent(trainer.out_dir, "stage1", sim)
    with pytest.raises(ValueError, match="other sensors"):
        load_agent(stage1_run, "stage1", make_config(depth_width=64))
    with pytest.raises(FileNotFoundError, match="no checkpoint under"):
        load_agent(tmp_path, "stage1", sim)


def test_the_action_statistics_show_a_policy_that_ignores_what_it_sees(tmp_path):
    """A policy whose actor head ignores its input (zero weights, a bias) has one
    deterministic command, with no spread; the tiny trained one varies it."""
    from pathlib import Path

    import numpy as np

    from sda.checkpoint import load_checkpoint
    from sda.eval.actions import action_statistics
    tiny = Path(__file__).parent / "data" / "tiny_stage1" / "checkpoint.pt"
    varied = action_statistics(tiny, episodes=2, steps=20, preset="easy")
    assert (varied["spread"] > 0).all()
    state = load_checkpoint(tiny)
    for name in [k for k in state["model"] if k.startswith("actor_head.")]:
        weights = state["model"][name]
        state["model"][name] = torch.full_like(weights, 0.5) if name.endswith("bias") else torch.zeros_like(weights)
    fixed = tmp_path / "fixed" / "checkpoints"
    fixed.mkdir(parents=True)
    torch.save(state, fixed / "ckpt_000000000064.pt")
    stats = action_statistics(fixed.parent, episodes=2, steps=20, preset="easy")
    np.testing.assert_allclose(stats["spread"], 0.0, atol=1e-6)
    assert stats["mean"][0] == pytest.approx(stats["mean"][1], abs=1e-6)  # both dims: the same parameters
    assert (stats["saturated"] == 0).all()


def test_relative_checkpoints_are_found_under_runs_from_and_named_as_given(tmp_path, monkeypatch):
    """The study evaluates runs named from the checkout without changing directory: a
    relative checkpoint is loaded from ``runs_from``, and its rows name it as given."""
    from sda.eval import runner

    class Env:
        def close(self):
            pass
    loaded = []
    monkeypatch.setitem(runner.AGENTS, "stage1", lambda run, cfg: loaded.append(run) or (lambda sim, n: (Env(), None)))
    monkeypatch.setattr(runner, "evaluate_policy", lambda env, policy, ids, progress: [{"S": 1.0}])
    monkeypatch.setattr(runner, "summary_of", lambda rows, *args: {})
    cfg = EvalConfig(agent="stage1", checkpoints=["results/x_seed0"], episodes=1, num_envs=1, progress=False)
    rows, _ = runner.evaluate(cfg, runs_from=tmp_path)
    assert loaded == [tmp_path / "results/x_seed0"] and rows == [{"run": "results/x_seed0", "S": 1.0}]
    rows, _ = runner.evaluate(cfg)  # the current directory, as the command line takes it
    assert loaded[-1] == "results/x_seed0"
