import numpy as np
import pytest

from sda.sim.scene import Scene
from tests.stage_runs import stage1_run  # noqa: F401  (a fixture)


def box_scene(boxes, size=(10.0, 6.0)) -> Scene:
    """A hand-made scene: the given (x0, y0, x1, y1, height) boxes, all counted as walls."""
    boxes = np.array(boxes, dtype=np.float64).reshape(-1, 5)
    return Scene(seed=-1 - len(boxes), size=size, boxes=boxes, n_walls=len(boxes),
                 rooms=np.array([[0, 0, size[0], size[1], 0]], dtype=np.float64), doors=np.zeros((0, 4)))


@pytest.fixture(autouse=True)
def torch_threads_restored():
    """Put torch's thread count back after each test: it is process-wide, and a test that
    evaluates or trains in-process (``apply_threads``) would otherwise change the float
    rounding of every later test's runs."""
    import torch
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
