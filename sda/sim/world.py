"""The MuJoCo model of a scene: static boxes, the robot base, kinematic humanoids.

The robot is a cylinder on two slide joints and a hinge, driven by setting its joint
velocities each step; MuJoCo's frictionless contacts then stop it at walls and let it
slide along them. Humanoids are mocap capsules that collide with nothing (their motion is
scripted), but rays see them. Compiled models, with the scene's occupancy grid, are
cached per (scene, humanoid count).
"""

from __future__ import annotations

from collections import OrderedDict

import mujoco
import numpy as np

from sda.sim.navgrid import NavGrid
from sda.sim.raycast import HIT_FLOOR, HIT_HUMANOID, HIT_NONE, HIT_STATIC
from sda.sim.scene import Scene

ROBOT_RADIUS = 0.3
ROBOT_HALF_HEIGHT = 0.3
HUMAN_RADIUS = 0.25
HUMAN_HEIGHT = 1.7
HUMAN_HALF = HUMAN_HEIGHT / 2 - HUMAN_RADIUS  # half length of the capsule's cylinder
HUMAN_ZC = HUMAN_HEIGHT / 2
DT = 0.04
SUBSTEPS = 4  # MuJoCo steps of DT / SUBSTEPS: keeps wall penetration to about a centimetre


def scene_xml(scene: Scene, n_humans: int) -> str:
    w, d = scene.size
    geoms = [f'<geom name="floor" type="plane" pos="{w / 2} {d / 2} 0" size="{w} {d} 0.1" '
             'contype="0" conaffinity="0"/>']
    for i, (x0, y0, x1, y1, h) in enumerate(scene.boxes):
        geoms.append(f'<geom name="box{i}" type="box" pos="{(x0 + x1) / 2} {(y0 + y1) / 2} {h / 2}" '
                     f'size="{(x1 - x0) / 2} {(y1 - y0) / 2} {h / 2}"/>')
    humans = "".join(
        f'<body name="human{k}" mocap="true" pos="{-10.0 - 2 * k} -10 {HUMAN_ZC}">'
        f'<geom name="human{k}" type="capsule" size="{HUMAN_RADIUS} {HUMAN_HALF}" '
        'contype="0" conaffinity="0"/></body>'
        for k in range(n_humans))
    return f"""<mujoco model="sda_scene_{scene.seed}">
  <option timestep="{DT / SUBSTEPS}" gravity="0 0 0"/>
  <size memory="256K"/>
  <default><geom condim="1"/></default>
  <worldbody>
    {''.join(geoms)}
    <body name="robot" pos="0 0 {ROBOT_HALF_HEIGHT + 0.05}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="robot" type="cylinder" size="{ROBOT_RADIUS} {ROBOT_HALF_HEIGHT}" mass="30"/>
    </body>
    {humans}
  </worldbody>
</mujoco>"""


class WorldModel:
    """A compiled scene, its occupancy grid and the lookup tables the simulator needs."""

    def __init__(self, scene: Scene, n_humans: int):
        self.scene = scene
        self.nav = NavGrid.from_scene(scene)
        self.model = mujoco.MjModel.from_xml_string(scene_xml(scene, n_humans))
        self.robot_body = self.model.body("robot").id
        self.mocap_ids = np.array([self.model.body(f"human{k}").mocapid[0] for k in range(n_humans)])
        hit = np.full(self.model.ngeom, HIT_NONE, dtype=np.uint8)
        hit[self.model.geom("floor").id] = HIT_FLOOR
        for i in range(len(scene.boxes)):
            hit[self.model.geom(f"box{i}").id] = HIT_STATIC
        for k in range(n_humans):
            hit[self.model.geom(f"human{k}").id] = HIT_HUMANOID + k
        self.geom_hit = hit


class ModelCache:
    """Least-recently-used cache of compiled scenes (compiling and rasterising cost a few ms)."""

    def __init__(self, capacity: int):
        self.capacity = capacity
        self._items: OrderedDict = OrderedDict()

    def get(self, scene: Scene, n_humans: int) -> WorldModel:
        key = (scene.seed, n_humans)
        item = self._items.get(key)
        if item is None:
            item = WorldModel(scene, n_humans)
            self._items[key] = item
            if len(self._items) > self.capacity:
                self._items.popitem(last=False)
        else:
            self._items.move_to_end(key)
        return item
