import math

import mujoco
import numpy as np
import pytest

from sda.sim.config import CAMERA_PRESETS
from sda.sim.navgrid import NavGrid
from sda.sim.raycast import (
    HIT_FLOOR,
    HIT_HUMANOID,
    HIT_NONE,
    HIT_STATIC,
    MujocoDepth,
    camera_poses,
    cast_depth_columns,
    pixel_slopes,
)
from sda.sim.scene import load_scene
from sda.sim.world import HUMAN_HALF, HUMAN_RADIUS, HUMAN_ZC, WorldModel
from tests.conftest import box_scene

W, H, HFOV, MAX = 32, 24, 90.0, 10.0
ARM = CAMERA_PRESETS["arm"]


def render(scene, robot_pose, humans=np.zeros((0, 2)), cams=(ARM,)):
    cols, rows = pixel_slopes(W, H, HFOV)
    poses = camera_poses(np.array([robot_pose], dtype=np.float64), list(cams))
    depth = np.zeros((1, len(cams), H, W), np.float32)
    hit = np.zeros((1, len(cams), H, W), np.uint8)
    humans = np.asarray(humans, dtype=np.float64).reshape(1, -1, 2)
    cast_depth_columns(np.array([0]), scene.boxes, np.array([0, len(scene.boxes)]), humans, HUMAN_RADIUS, HUMAN_ZC,
                       HUMAN_HALF, poses, cols, rows, MAX, depth, hit)
    return depth[0], hit[0], cols, rows, poses[0]


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, -20.0])
def test_depth_of_a_wall_matches_hand_geometry(yaw_deg):
    # Wall face at x = 5, 2.5 m high; robot at (1, 3) looking along +x turned by yaw.
    scene = box_scene([(5.0, -20.0, 5.1, 20.0, 2.5)], size=(10, 6))
    yaw = math.radians(yaw_deg)
    depth, hit, cols, rows, pose = render(scene, (1.0, 3.0, yaw))
    cam_x, cam_z = pose[0, 0], pose[0, 2]
    assert cam_x == pytest.approx(1.0 + ARM.forward * math.cos(yaw))
    for r, up in enumerate(rows):
        for c, lat in enumerate(cols):
            dx = math.cos(yaw) - math.sin(yaw) * lat  # forward component is 1 along the axis
            t_wall = (5.0 - cam_x) / dx
            t_floor = cam_z / -up if up < 0 else math.inf
            if t_floor < t_wall:
                want, what = t_floor, HIT_FLOOR
            elif cam_z + up * t_wall <= 2.5:
                want, what = t_wall, HIT_STATIC
            else:  # passes over the wall, nothing behind it
                want, what = MAX, HIT_NONE
            want = min(want, MAX) if what != HIT_NONE else MAX
            what = what if want < MAX else HIT_NONE
            assert depth[0, r, c] == pytest.approx(want, rel=1e-5), (r, c)
            assert hit[0, r, c] == what, (r, c)


def test_humanoid_is_seen_in_the_open_and_occluded_behind_a_wall():
    open_scene = box_scene([(9.0, -20.0, 9.1, 20.0, 2.5)])
    depth, hit, cols, rows, pose = render(open_scene, (1.0, 3.0, 0.0), humans=[(4.0, 3.0)])
    mask = hit[0] == HIT_HUMANOID
    assert mask.sum() > 10
    # Centre column: the capsule's front surface is 4 - 0.25 - camera x away.
    centre = W // 2
    assert depth[0][mask[:, centre], centre].min() == pytest.approx(4.0 - HUMAN_RADIUS - pose[0, 0], abs=0.02)
    walled = box_scene([(9.0, -20.0, 9.1, 20.0, 2.5), (2.5, 0.0, 2.6, 6.0, 2.5)])
    depth, hit, *_ = render(walled, (1.0, 3.0, 0.0), humans=[(4.0, 3.0)])
    assert not (hit == HIT_HUMANOID).any()
    assert np.all(depth[hit == HIT_STATIC] <= 2.5 - pose[0, 0] + 1e-4)


def test_second_humanoid_has_its_own_id():
    scene = box_scene([(9.0, -20.0, 9.1, 20.0, 2.5)])
    _, hit, *_ = render(scene, (1.0, 3.0, 0.0), humans=[(4.0, 2.0), (4.0, 4.0)])
    assert (hit == HIT_HUMANOID).any() and (hit == HIT_HUMANOID + 1).any()


def test_column_caster_equals_mj_multiray_pixel_for_pixel(rng):
    cams = [CAMERA_PRESETS[n] for n in ("arm", "stereo_left", "stereo_right")]
    compared = 0
    for index in range(0, 40, 5):
        scene = load_scene("train", index)
        grid = NavGrid.from_scene(scene)
        world = WorldModel(scene, 2)
        data = mujoco.MjData(world.model)
        engine = MujocoDepth(world.model, world.geom_hit, world.robot_body)
        for _ in range(4):
            cells = grid.nav_cells[rng.integers(len(grid.nav_cells), size=3)]
            pose = (*grid.cell_center(cells[0]), rng.uniform(-np.pi, np.pi))
            humans = grid.cell_center(cells[1:])
            data.qpos[:] = pose
            data.mocap_pos[world.mocap_ids, :2] = humans
            data.mocap_pos[world.mocap_ids, 2] = HUMAN_ZC
            mujoco.mj_kinematics(world.model, data)
            depth, hit, cols, rows, poses = render(scene, pose, humans, cams)
            for k in range(len(cams)):
                ref_depth, ref_hit = engine.render(data, poses[k], cols, rows, MAX)
                np.testing.assert_array_equal(hit[k], ref_hit)
                np.testing.assert_allclose(depth[k], ref_depth, rtol=1e-6, atol=1e-6)
                compared += ref_hit.size
    assert compared == 8 * 4 * 3 * W * H
