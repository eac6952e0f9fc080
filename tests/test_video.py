import imageio.v2 as imageio
import numpy as np
import torch
from tensordict.nn import TensorDictModule

from sda.agents.policies import HeuristicPolicy
from sda.envs import make_torchrl_env
from sda.envs.recording import record_policy_episode, write_strip, write_video
from sda.sim.config import make_config
from sda.sim.simulator import SocialNavSim


def test_top_down_video_of_an_expert_episode(tmp_path):
    env = make_torchrl_env(1, split="test", max_steps=60, n_humans=2)
    scene, frames = record_policy_episode(env, HeuristicPolicy(env), episode_id=0, every=10)
    assert [f.step for f in frames][:2] == [0, 10] and frames[-1].step == 60
    assert frames[0].humans.shape == (2, 2)  # every humanoid is drawn, not only the target
    path = write_video(scene, frames, tmp_path / "ep.gif")
    video = np.stack(imageio.mimread(path))
    assert video.shape[0] == len(frames) and video.shape[-1] in (3, 4)
    assert frames[0].depth.shape == (24, 32) and video.shape[2] == 600  # top-down + depth, 10 in at 60 dpi
    assert video.std(axis=0).max() > 0  # frames differ: things move


def test_video_of_a_torchrl_policy_episode(tmp_path):
    env = make_torchrl_env(2, split="test", max_steps=30)
    policy = TensorDictModule(lambda p: torch.full((p.shape[0], 2), 0.5), in_keys=["robot_pose"], out_keys=["action"])
    scene, frames = record_policy_episode(env, policy, episode_id=4, every=10)
    assert [f.step for f in frames] == [0, 10, 20, 30]
    reference = SocialNavSim(make_config(split="test", max_steps=30), num_envs=1)
    reference.reset(episode_ids=[4])
    assert scene.seed == reference.worlds[0].scene.seed
    np.testing.assert_allclose(frames[0].robot_pose, reference.robot_pose[0], atol=1e-6)
    for _ in range(30):
        reference.step(np.full((1, 2), 0.5, dtype=np.float32))
    np.testing.assert_allclose(frames[-1].robot_pose, reference.robot_pose[0], atol=1e-9)  # the last step's pose
    assert write_video(scene, frames, tmp_path / "policy.gif").is_file()


def test_a_frame_strip_shows_the_chosen_moments_side_by_side(tmp_path):
    env = make_torchrl_env(1, split="test", max_steps=60)
    scene, frames = record_policy_episode(env, HeuristicPolicy(env), episode_id=0, every=10)
    path = write_strip(scene, frames, tmp_path / "strip.png", steps=[0, 29, 60])
    picture = imageio.imread(path)
    assert picture.shape[1] == 3 * 3 * 80  # three panels of 3 in at 80 dpi
    thirds = np.split(picture[..., :3].astype(float), 3, axis=1)
    assert np.abs(thirds[0] - thirds[2]).max() > 0  # the first and last moments differ


def test_tensorboard_gets_the_held_out_video_with_the_pinned_packages(tmp_path):
    """The held-out video reaches TensorBoard (an animated GIF in an image summary, as
    torch's add_video writes one) although moviepy 2 has no ``moviepy.editor``."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from sda.train.logs import RunLogger
    logger = RunLogger(tmp_path, "t", ["csv", "tensorboard"], progress=False)
    frames = [np.full((40, 60, 3), 20 * i, np.uint8) for i in range(6)]
    logger.log_video("heldout/episode0", frames, step=128)
    logger.close()
    (events,) = tmp_path.rglob("events.out.tfevents*")
    accumulator = EventAccumulator(str(events.parent))
    accumulator.Reload()
    (image,) = accumulator.Images("heldout/episode0")
    assert (image.step, image.width, image.height) == (128, 60, 40)
    assert image.encoded_image_string.startswith(b"GIF89a")
    assert (tmp_path / "videos" / "heldout_episode0_000000000128.gif").is_file()
