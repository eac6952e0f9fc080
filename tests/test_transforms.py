import functools
import math
import pickle

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.envs import Compose, ParallelEnv, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from sda.envs import make_torchrl_env
from sda.models.latent import LatentHold
from sda.sim.config import make_config
from sda.sim.raycast import HIT_HUMANOID, HIT_STATIC
from sda.transforms import (
    ActuatorNoise,
    BoxNoise,
    HumanoidDetector,
    PreviousAction,
    RedwoodDepthNoise,
    TransformsConfig,
    action_history,
    build_transforms,
    make_env,
    trajectory_buffer,
)
from sda.transforms.history import to_robot_frame
from sda.transforms.noise import redwood_noise


def test_detector_boxes_on_a_hand_made_batch():
    hit = torch.full((3, 1, 4, 6), HIT_STATIC, dtype=torch.uint8)
    hit[0, 0, 1:3, 2:5] = HIT_HUMANOID  # target: rows 1-2, columns 2-4
    hit[1, 0, :, 0] = HIT_HUMANOID + 1  # another humanoid only: not the target
    hit[2, 0, 3, 5] = HIT_HUMANOID  # one pixel in the corner
    td = TensorDict({"hit_id": hit}, batch_size=[3])
    out = HumanoidDetector(mask_key="human_mask")(td)
    box = out["bbox"][:, 0]
    torch.testing.assert_close(box[0], torch.tensor([2 / 6, 1 / 4, 5 / 6, 3 / 4, 1.0]))
    torch.testing.assert_close(box[1], torch.zeros(5))
    torch.testing.assert_close(box[2], torch.tensor([5 / 6, 3 / 4, 1.0, 1.0, 1.0]))
    assert out["human_mask"][0].sum() == 6 and out["human_mask"][1].sum() == 0


def test_detector_cpu_loop_equals_the_torch_ops():
    from sda.transforms.detector import _bbox_torch, target_bbox
    gen = torch.Generator().manual_seed(0)
    hit = torch.randint(0, 5, (64, 2, 7, 9), generator=gen, dtype=torch.uint8)
    hit[:8] = HIT_STATIC  # no target anywhere
    hit[8:16, :, 2:5, 3] = HIT_HUMANOID  # one column
    torch.testing.assert_close(target_bbox(hit), _bbox_torch(hit, HIT_HUMANOID))


def test_detector_in_a_transformed_env_and_pickles():
    env = TransformedEnv(make_torchrl_env(2, max_steps=20), HumanoidDetector(mask_key="human_mask"))
    check_env_specs(env)
    rollout = env.rollout(20, break_when_any_done=False)
    box, hit = rollout["next", "bbox"], rollout["next", "hit_id"]
    visible = (hit == HIT_HUMANOID).flatten(-2).any(-1)
    torch.testing.assert_close(box[..., 4], visible.float())
    assert pickle.loads(pickle.dumps(HumanoidDetector())).out_keys == ["bbox"]


# ----------------------------------------------------------------- histories


def history_env(n=3, frame="world", envs=2, window="current"):
    base = make_torchrl_env(envs, max_steps=100, seed=4)
    return TransformedEnv(base, Compose(*trajectory_buffer(n, frame, window), PreviousAction(), action_history(n)))


def step(env, td, value):
    td = td.set("action", torch.full((td.shape[0], 2), value))
    return step_mdp(env.step(td))


def test_trajectory_padding_at_episode_start_and_per_env_reset():
    env = history_env(n=3)
    td = env.reset()
    start = td["human_pos"].clone()
    torch.testing.assert_close(td["human_traj"], start.repeat(1, 3))  # padded with the first position
    torch.testing.assert_close(td["prev_action"], torch.zeros(2, 2))
    seen = [start]
    for t in range(4):
        td = step(env, td, 0.1 * (t + 1))
        seen.append(td["human_pos"].clone())
    torch.testing.assert_close(td["human_traj"], torch.cat(seen[-3:], dim=-1))  # oldest first
    torch.testing.assert_close(td["action_history"], torch.tensor([0.2, 0.2, 0.3, 0.3, 0.4, 0.4]).repeat(2, 1))
    # Sub-env 0 ends here, sub-env 1 two steps later: each history restarts on its own.
    td = env.reset(td.set("_reset", torch.tensor([[True], [False]])))
    fresh0 = td["human_pos"][0].clone()
    torch.testing.assert_close(td["human_traj"][0], fresh0.repeat(3))
    torch.testing.assert_close(td["human_traj"][1], torch.cat(seen[-3:], dim=-1)[1])
    torch.testing.assert_close(td["action_history"][0], torch.zeros(6))
    torch.testing.assert_close(td["prev_action"][1], torch.tensor([0.4, 0.4]))
    for _ in range(2):
        td = step(env, td, 0.5)
    td = env.reset(td.set("_reset", torch.tensor([[False], [True]])))
    torch.testing.assert_close(td["human_traj"][1], td["human_pos"][1].repeat(3))
    assert not torch.allclose(td["human_traj"][0, :2], td["human_traj"][0, 4:])  # env 0 kept walking
    torch.testing.assert_close(td["action_history"][0], torch.tensor([0.0, 0.0, 0.5, 0.5, 0.5, 0.5]))


def test_the_previous_window_ends_at_the_previous_step():
    """The paper's mu(e_{t-N:t-1}): N positions up to the last step, not this one."""
    env = history_env(n=3, window="previous")
    td = env.reset()
    start = td["human_pos"].clone()
    torch.testing.assert_close(td["human_traj"], start.repeat(1, 3))  # as if it stood still before
    assert env.observation_spec["human_traj"].shape == (2, 6)
    seen = [start]
    for _t in range(4):
        td = step(env, td, 0.1)
        seen.append(td["human_pos"].clone())
    torch.testing.assert_close(td["human_traj"], torch.cat(seen[-4:-1], dim=-1))
    assert not torch.allclose(td["human_traj"][:, -2:], td["human_pos"])


def test_robot_frame_by_hand():
    pose = torch.tensor([1.0, 2.0, math.pi / 2])  # at (1, 2) facing +y
    pts = torch.tensor([1.0, 3.0, 0.0, 2.0])  # 1 m ahead of it; 1 m towards -x, which is its left
    torch.testing.assert_close(to_robot_frame(pts, pose), torch.tensor([1.0, 0.0, 0.0, 1.0]), atol=1e-6, rtol=0)
    env = history_env(n=2, frame="robot")
    td = env.reset()
    td = step(env, td, 0.3)
    world = torch.cat([td["human_pos"], td["human_pos"]], -1)
    assert td["human_traj"].shape == (2, 4)
    torch.testing.assert_close(td["human_traj"][:, 2:], to_robot_frame(world, td["robot_pose"])[:, 2:])


def test_bad_history_config_raises():
    with pytest.raises(ValueError, match="frame"):
        trajectory_buffer(5, "map")
    with pytest.raises(ValueError, match="at least 1"):
        trajectory_buffer(0)
    with pytest.raises(ValueError, match="bbox_noise"):
        TransformsConfig(bbox_noise=-1)


# ----------------------------------------------------------------- noise
def test_box_noise_is_zero_mean_with_its_scale_and_seeded():
    box = torch.tensor([0.3, 0.3, 0.6, 0.7, 1.0]).repeat(20000, 1, 1)
    td = TensorDict({"bbox": box.clone()}, batch_size=[20000])
    out = BoxNoise(0.02, seed=5)(td.clone())["bbox"]
    diff = out[..., :4] - box[..., :4]
    assert diff.mean().abs() < 1e-3 and abs(diff.std().item() - 0.02) < 1e-3
    torch.testing.assert_close(out, BoxNoise(0.02, seed=5)(td.clone())["bbox"])
    assert not torch.equal(out, BoxNoise(0.02, seed=6)(td.clone())["bbox"])
    hidden = TensorDict({"bbox": torch.zeros(10, 1, 5)}, batch_size=[10])
    assert BoxNoise(0.5)(hidden)["bbox"].abs().sum() == 0


def test_actuator_noise_changes_only_what_enters_the_env():
    noise = ActuatorNoise(0.1, seed=3)
    td = TensorDict({"action": torch.full((20000, 2), 0.5)}, batch_size=[20000])
    noisy = noise.inv(td.clone())["action"] - 0.5
    assert noisy.mean().abs() < 2e-3 and abs(noisy.std().item() - 0.1) < 2e-3
    torch.testing.assert_close(noisy, ActuatorNoise(0.1, seed=3).inv(td.clone())["action"] - 0.5)
    clean = make_env(1, make_config(), TransformsConfig(traj_length=0), seed=1)
    shaky = make_env(1, make_config(), TransformsConfig(traj_length=0, action_noise=0.3), seed=1)
    a, b = clean.reset(), shaky.reset()
    for _ in range(5):
        a, b = step(clean, a, 0.5), step(shaky, b, 0.5)
    assert torch.equal(b["prev_action"], torch.full((1, 2), 0.5))  # the policy's action is stored
    assert not torch.allclose(a["robot_pose"], b["robot_pose"])  # but the robot did something else


def test_redwood_noise_model():
    depth = torch.tensor([1.0, 2.0, 4.0, 8.0]).repeat_interleave(6)[None, :].repeat(24, 1)  # columns of 4 depths
    # No noise: what is left is the 1/8 disparity quantisation, and 10 m reads 0.
    exact = redwood_noise(depth, 0.0, torch.zeros(depth.shape + (3,)))
    assert ((exact - depth).abs() <= depth**2 / 35.13 / 16 + 1e-5).all()
    assert redwood_noise(torch.full((4, 4), 10.0), 0.0, torch.zeros(4, 4, 3)).abs().sum() == 0
    td = TensorDict({"depth": depth.repeat(200, 1, 1, 1)}, batch_size=[200])
    noisy = RedwoodDepthNoise(1.0, seed=1)(td.clone())["depth"]
    torch.testing.assert_close(noisy, RedwoodDepthNoise(1.0, seed=1)(td.clone())["depth"])
    err = [(noisy[..., 6 * k + 1:6 * k + 5] - d) for k, d in enumerate([1.0, 2.0, 4.0, 8.0])]  # away from edges
    stds = [e.std().item() for e in err]
    assert stds == sorted(stds) and stds[-1] > 10 * stds[0]  # grows roughly with depth squared
    assert all(abs(e.mean().item()) < 0.02 * d for e, d in zip(err, [1.0, 2.0, 4.0, 8.0]))


# ----------------------------------------------------------------- latent hold
def test_latent_hold_refreshes_every_k_steps_and_at_episode_start():
    hold = LatentHold(dim=1, every=3)
    base = make_torchrl_env(2, max_steps=100, seed=0)
    env = TransformedEnv(base, Compose(StepCounter(), hold.make_tensordict_primer()))
    counter = TensorDictModule(lambda t: t.float(), in_keys=["step_count"], out_keys=["z_hat"])
    td = env.reset()
    held = []
    for t in range(7):
        td = hold(counter(td))
        held.append(td["z"][:, 0].tolist())
        td = step(env, td, 0.0)
        if t == 3:  # sub-env 1 starts a new episode after its 4th step
            td = env.reset(td.set("_reset", torch.tensor([[False], [True]])))
    assert [h[0] for h in held] == [0, 0, 0, 3, 3, 3, 6]
    assert [h[1] for h in held] == [0, 0, 0, 3, 0, 0, 0]


def test_latent_hold_rejects_a_zero_period():
    with pytest.raises(ValueError, match="at least 1"):
        LatentHold(dim=4, every=0)


# ----------------------------------------------------------------- the whole stack
def test_full_stack_passes_specs_and_pickles():
    cfg = TransformsConfig(action_history=5, depth_noise=1.0, bbox_noise=0.05, action_noise=0.1,
                           traj_frame="robot", detector_mask=True)
    env = make_env(2, make_config(max_steps=30), cfg)
    check_env_specs(env)
    td = env.reset()
    assert td["depth"].max() <= 1.0 + 1e-6  # normalised (Redwood can exceed 10 m a little: not here)
    restored = pickle.loads(pickle.dumps(build_transforms(cfg, make_config())))
    assert [type(t).__name__ for t in restored] == [type(t).__name__ for t in build_transforms(cfg, make_config())]


def test_full_stack_in_parallel_env():
    make = functools.partial(make_env, 2, make_config(max_steps=40), TransformsConfig(traj_length=5))
    env = ParallelEnv(2, make, mp_start_method="spawn")
    try:
        td = env.rollout(6)
        assert td["next", "human_traj"].shape == (2, 2, 6, 10)
        assert td["next", "step_count"][..., -1, 0].tolist() == [[6, 6], [6, 6]]
    finally:
        env.close()
