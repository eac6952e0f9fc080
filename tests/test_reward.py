import numpy as np
import pytest

from sda.sim.config import make_config
from sda.sim.reward import social_nav_reward


def reward(distance, prev, cos=0.0, speed=0.0, collided=False, **reward_cfg):
    cfg = make_config(reward=reward_cfg) if reward_cfg else make_config()
    return float(social_nav_reward(cfg, np.array([distance]), np.array([prev]), np.array([cos]),
                                   np.array([speed]), np.array([collided]))[0])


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
