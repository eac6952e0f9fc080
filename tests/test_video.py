import imageio.v2 as imageio
import numpy as np

from sda.agents.heuristic import HeuristicExpert
from sda.sim.config import make_config
from sda.sim.simulator import SocialNavSim
from sda.eval.video import record_episode, write_video


def test_top_down_video_of_an_expert_episode(tmp_path):
    sim = SocialNavSim(make_config(split="test", max_steps=60), num_envs=1)
    expert = HeuristicExpert(sim)
    frames = record_episode(sim, lambda s, o: expert.act(), episode_id=0, every=10)
    assert [f.step for f in frames][:2] == [0, 10] and frames[-1].step == 60
    path = write_video(sim.worlds[0].scene, frames, tmp_path / "ep.gif")
    video = np.stack(imageio.mimread(path))
    assert video.shape[0] == len(frames) and video.shape[-1] in (3, 4)
    assert video.std(axis=0).max() > 0  # frames differ: things move
