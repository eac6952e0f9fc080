import numpy as np
import pytest

from sda.resources import env_preset
from sda.sim.config import make_config
from sda.sim.reward import social_nav_reward
from sda.sim.task import SocialNavTask

HABITAT = env_preset("habitat")["reward"]


def reward(d, prev, cos=0.0, speed=0.0, collided=False, succeeded=False, **reward_cfg):
    """One step's reward at distance ``d`` (metres) after ``prev``."""
    cfg = make_config(reward=reward_cfg) if reward_cfg else make_config()
    return float(social_nav_reward(cfg, np.array([d]), np.array([prev]), np.array([cos]),
                                   np.array([speed]), np.array([collided]), np.array([succeeded]))[0])


def test_each_term_by_hand():
    # Defaults: follow 1.0, approach 1.0, facing 0.1 within 3 m, collision 10, needless backup 0.1.
    assert reward(1.5, 1.6) == pytest.approx(1.0)  # in the band, not facing
    assert reward(1.5, 1.6, cos=1.0) == pytest.approx(1.1)  # ... and facing
    assert reward(5.0, 5.2) == pytest.approx(0.2)  # too far, closing 0.2 m
    assert reward(5.2, 5.0) == pytest.approx(-0.2)  # too far, losing 0.2 m
    assert reward(0.8, 0.7, cos=-1.0) == pytest.approx(0.1 - 0.1)  # too close, opening 0.1 m, facing away
    assert reward(5.0, 5.0, speed=-1.0) == pytest.approx(-0.1)  # backing away for nothing
    assert reward(0.8, 0.8, speed=-1.0) == pytest.approx(0.0)  # backing up when too close is fine
    assert reward(0.5, 0.6, collided=True) == pytest.approx(-0.1 - 10.0)


def test_weights_come_from_config():
    assert reward(1.5, 1.5, follow=3.0, facing=0.0) == pytest.approx(3.0)
    assert reward(0.5, 0.6, collided=True, collision=2.0, approach=0.0) == pytest.approx(-2.0)
    with pytest.raises(TypeError, match="unknown reward option"):
        make_config(reward={"colision": 1.0})


def test_habitat_terms_by_hand():
    """env/reward=habitat: safe_dis_reward 2 x toward_human_reward 1 in the band, progress
    outside it, facing_human_reward 3 x cos within 3 m, slack -0.1 on every step,
    collide_penalty 1, success_reward 10, no backup term (Habitat's training command)."""
    assert reward(1.5, 1.6, cos=1.0, **HABITAT) == pytest.approx(2.0 + 3.0 - 0.1)
    assert reward(1.5, 1.5, cos=0.5, **HABITAT) == pytest.approx(2.0 + 1.5 - 0.1)
    assert reward(5.0, 5.2, cos=1.0, **HABITAT) == pytest.approx(0.2 - 0.1)  # too far: no facing beyond 3 m
    assert reward(2.5, 2.7, cos=-1.0, **HABITAT) == pytest.approx(0.2 - 3.0 - 0.1)  # within 3 m, facing away
    assert reward(0.8, 0.7, **HABITAT) == pytest.approx(0.1 - 0.1)  # too close, opening 0.1 m
    assert reward(5.0, 5.0, speed=-1.0, **HABITAT) == pytest.approx(-0.1)  # backing up costs nothing
    assert reward(0.5, 0.6, collided=True, **HABITAT) == pytest.approx(-0.1 - 1.0 - 0.1)
    assert reward(1.5, 1.5, cos=1.0, succeeded=True, **HABITAT) == pytest.approx(2.0 + 3.0 - 0.1 + 10.0)
    assert make_config(reward=HABITAT).reward.distance == "geodesic"


def test_a_success_without_a_success_weight_cannot_end_an_episode():
    with pytest.raises(ValueError, match="env.reward.end_on_success"):
        make_config(reward={"end_on_success": True})
    with pytest.raises(ValueError, match="env.reward.slack"):
        make_config(reward={"slack": -0.1})


def follow_steps(task, steps, found=True):
    """``steps`` steps of one env in the band and facing (or out of it), from step 1."""
    out = []
    for t in range(1, steps + 1):
        d = np.array([1.5 if found else 5.0])
        task.update(np.array([True]), np.array([t]), d, d, d, np.zeros(1), np.ones(1, bool), np.zeros(1, bool),
                    np.zeros(1), np.zeros((1, 2)), np.ones(1))
        out.append((float(task.reward[0]), bool(task.terminated[0]), bool(task.truncated[0])))
    return out


def test_training_ends_on_the_success_step_and_evaluation_plays_on():
    """Habitat's nav_seek_success: success once the found steps reach
    success_follow_steps; +10 on that step and every later one; with end_on_success the
    episode terminates there (training), without it it plays on (evaluation)."""
    cfg = make_config(reward=HABITAT, success_follow_steps=3, max_steps=6)
    task = SocialNavTask(cfg, 1)
    task.start(0)
    steps = follow_steps(task, 3)
    assert [r for r, _, _ in steps] == pytest.approx([4.9, 4.9, 14.9])
    assert [t for _, t, _ in steps] == [False, False, True]
    metrics = task.finish(0, 3, _OpenNav(), np.zeros(2))
    assert metrics["CR"] == 0.0 and metrics["ES"] == 1.0  # a success is no collision

    task = SocialNavTask(cfg, 1)
    task.end_on_success = False
    task.start(0)
    steps = follow_steps(task, 2) + follow_steps(task, 2, found=False)
    assert [r for r, _, _ in steps][2:] == pytest.approx([-3.5 - 0.1, -0.1])  # found steps count, 2 < 3: no success
    task = SocialNavTask(cfg, 1)
    task.end_on_success = False
    task.start(0)
    steps = follow_steps(task, 6)
    assert [t for _, t, _ in steps] == [False] * 6 and steps[-1][2]  # ran to the limit
    assert [r for r, _, _ in steps][2:] == pytest.approx([14.9] * 4)


class _OpenNav:
    """A 10 x 10 m open grid for ``SocialNavTask.finish``'s oracle."""
    res = 0.1
    nav = np.ones((100, 100), dtype=bool)

    def distance_field(self, xy):
        i, j = np.meshgrid(np.arange(100), np.arange(100), indexing="ij")
        return np.hypot((i + 0.5) * self.res - xy[0], (j + 0.5) * self.res - xy[1])
