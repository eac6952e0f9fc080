import numpy as np
import pytest

from sda.sim.scene import Scene
from tests.stage_runs import stage1_run  # noqa: F401  (a fixture)


def box_scene(boxes, size=(10.0, 6.0)) -> Scene:
    """A hand-made scene: the given (x0, y0, x1, y1, height) boxes, all counted as walls."""
    boxes = np.array(boxes, dtype=np.float64).reshape(-1, 5)
    return Scene(seed=-1 - len(boxes), size=size, boxes=boxes, n_walls=len(boxes),
                 rooms=np.array([[0, 0, size[0], size[1], 0]], dtype=np.float64), doors=np.zeros((0, 4)))


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
