import functools

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from torchrl.envs import ParallelEnv
from torchrl.envs.utils import check_env_specs

import sda
from sda.envs import make_torchrl_env
from sda.sim.metrics import METRIC_NAMES


def test_gym_env_is_registered_and_passes_the_checker():
    env = gym.make(sda.ENV_ID, split="val", cameras=["stereo_left", "stereo_right"], n_humans=2)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=0)
    assert obs["depth"].shape == (2, 24, 32) and obs["hit_id"].dtype == np.uint8
    assert set(obs) == {"depth", "hit_id", "hgps", "human_pos", "robot_pose"}


def test_gym_reset_seed_is_deterministic_and_metrics_arrive_at_the_end():
    env = gym.make(sda.ENV_ID, max_steps=20)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    for _t in range(20):
        _, _, term, trunc, info = env.step(np.array([0.3, 0.2], np.float32))
        if term or trunc:
            break
    assert set(METRIC_NAMES) <= set(info["episode_metrics"])


def test_gym_rejects_bad_input():
    with pytest.raises(TypeError, match="unknown sim option"):
        gym.make(sda.ENV_ID, num_humans=2)
    env = gym.make(sda.ENV_ID)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"episode": 3})


def test_torchrl_env_specs():
    env = make_torchrl_env(3, split="val", cameras=["arm", "stereo_left"])
    check_env_specs(env)
    td = env.reset()
    assert td.batch_size == torch.Size([3]) and td["depth"].shape == (3, 2, 24, 32)


def test_torchrl_partial_reset_restarts_only_masked_envs():
    env = make_torchrl_env(3, seed=2)
    td = env.reset()
    for _ in range(5):
        td = env.step(td.set("action", torch.full((3, 2), 0.5)))["next"]
    poses = td["robot_pose"].clone()
    reset = env.reset(td.clone().set("_reset", torch.tensor([[False], [True], [False]])))
    assert env.sim.steps.tolist() == [5, 0, 5]
    torch.testing.assert_close(reset["robot_pose"][[0, 2]], poses[[0, 2]])
    assert not torch.equal(reset["robot_pose"][1], poses[1])


def test_torchrl_metrics_appear_on_the_last_step_only():
    env = make_torchrl_env(2, max_steps=10)
    rollout = env.rollout(10, break_when_any_done=False)
    metrics = rollout["next", "episode_metrics"]
    done = rollout["next", "done"].squeeze(-1)
    assert done[:, -1].all() and not done[:, :-1].any()
    assert torch.isnan(metrics["S"][:, :-1]).all()
    assert (metrics["episode_steps"][:, -1] == 10).all()
    assert rollout["behaviour"].dtype == torch.int64


def test_torchrl_env_in_parallel_env():
    env = ParallelEnv(2, functools.partial(make_torchrl_env, 2, max_steps=50), mp_start_method="spawn")
    try:
        td = env.rollout(5)
        assert td.batch_size == torch.Size([2, 2, 5])
        assert td["next", "depth"].shape == (2, 2, 5, 1, 24, 32)
    finally:
        env.close()


def test_torchrl_set_seed_makes_rollouts_repeatable():
    def run(seed):
        env = make_torchrl_env(2, max_steps=30)
        env.set_seed(seed)
        torch.manual_seed(0)
        return env.rollout(30, break_when_any_done=False)

    a, b, c = run(3), run(3), run(4)
    torch.testing.assert_close(a["next", "depth"], b["next", "depth"])
    torch.testing.assert_close(a["next", "reward"], b["next", "reward"])
    assert not torch.equal(a["robot_pose"][:, 0], c["robot_pose"][:, 0])
