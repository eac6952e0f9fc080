import pickle

import torch
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from sda.envs import make_torchrl_env
from sda.sim.raycast import HIT_HUMANOID, HIT_STATIC
from sda.transforms import HumanoidDetector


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


def test_detector_in_a_transformed_env_and_pickles():
    env = TransformedEnv(make_torchrl_env(2, max_steps=20), HumanoidDetector(mask_key="human_mask"))
    check_env_specs(env)
    rollout = env.rollout(20, break_when_any_done=False)
    box, hit = rollout["next", "bbox"], rollout["next", "hit_id"]
    visible = (hit == HIT_HUMANOID).flatten(-2).any(-1)
    torch.testing.assert_close(box[..., 4], visible.float())
    assert pickle.loads(pickle.dumps(HumanoidDetector())).out_keys == ["bbox"]
