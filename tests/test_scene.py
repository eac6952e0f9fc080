import numpy as np
import pytest

from sda.sim.navgrid import NavGrid
from sda.sim.scene import SPLITS, generate_scene, load_scene, scene_seed, split_size


def test_split_sizes_and_disjoint_seeds():
    assert split_size("train") >= 1000 and split_size("val") >= 100 and split_size("test") >= 100
    seeds = {name: {scene_seed(name, i) for i in range(split_size(name))} for name in SPLITS}
    assert not seeds["train"] & seeds["val"]
    assert not seeds["train"] & seeds["test"]
    assert not seeds["val"] & seeds["test"]


def test_split_layouts_differ():
    def key(split, i):
        return load_scene(split, i).boxes.round(6).tobytes()
    train = {key("train", i) for i in range(200)}
    test = {key("test", i) for i in range(100)}
    assert len(test) == 100 and not train & test


def test_scene_is_a_function_of_its_seed():
    a, b = generate_scene(42), generate_scene(42)
    np.testing.assert_array_equal(a.boxes, b.boxes)
    assert not np.array_equal(a.boxes, generate_scene(43).boxes)


@pytest.mark.parametrize("index", range(0, 1000, 97))
def test_scenes_are_apartments_with_one_connected_free_space(index):
    scene = load_scene("train", index)
    assert len(scene.rooms) >= 3 and len(scene.doors) >= len(scene.rooms) - 1
    grid = NavGrid.from_scene(scene)
    assert grid.n_components == 1
    # The navigable space reaches into every room.
    for x0, y0, x1, y1, _ in scene.rooms:
        inside = grid.nav[int(x0 / grid.res):int(x1 / grid.res), int(y0 / grid.res):int(y1 / grid.res)]
        assert inside.any()


def test_impossible_scene_requests_raise():
    with pytest.raises(ValueError, match="unknown split"):
        scene_seed("holdout", 0)
    with pytest.raises(ValueError, match="outside split 'test'"):
        load_scene("test", 100)


def test_geodesic_distance_goes_through_the_door():
    from tests.conftest import box_scene
    # A wall at x=5 with a 1 m door at y in [4, 5]: from (2, 1) to (8, 1) the path climbs to the door.
    scene = box_scene([(4.95, 0.0, 5.05, 4.0, 2.5), (4.95, 5.0, 5.05, 6.0, 2.5)])
    grid = NavGrid.from_scene(scene)
    field = grid.distance_field((2.05, 1.05))
    direct = 2 * np.hypot(3.0, 3.45)  # via the door centre (5, 4.5)
    geo = grid.geodesic(field, (8.05, 1.05))
    assert direct - 0.3 < geo < direct * 1.1
    path = grid.path(field, (8.05, 1.05))
    assert np.allclose(path[0], (8.05, 1.05), atol=0.1) and np.allclose(path[-1], (2.05, 1.05), atol=0.1)
    assert any(4.0 < y < 5.0 and abs(x - 5.0) < 0.6 for x, y in path)
