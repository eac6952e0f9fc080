"""The batched social-navigation simulator: numpy + MuJoCo, no torch.

One ``SocialNavSim`` runs ``num_envs`` independent episodes in lock step. It owns the
physics (the robot in MuJoCo, the humanoids) and the sensing (depth, hit ids, where the
target is); the task on top (reward, termination, record, metrics) is its
``SocialNavTask`` (``task.py``). Each env has
its own scene, MuJoCo data and random stream; per-step work is vectorised across envs
except ``mj_step`` itself. An episode is a pure function of ``(split, episode_id)``:
the env-level seed only decides which episode ids are drawn, so evaluation can replay
fixed test episodes and training is reproducible bit for bit.
"""

from __future__ import annotations

import logging
import math
import zlib

import mujoco
import numpy as np

from sda.resources import check_memory
from sda.sim.config import CAMERA_PRESETS, SimConfig
from sda.sim.geometry import wrap_angle
from sda.sim.humanoids import Humanoids, generator_from_state
from sda.sim.navgrid import NavGrid
from sda.sim.orca import OrcaAvoidance
from sda.sim.raycast import HIT_HUMANOID, MujocoDepth, camera_poses, cast_depth_columns, pixel_slopes
from sda.sim.scene import load_scene, split_size
from sda.sim.task import SocialNavTask
from sda.sim.world import DT, HUMAN_HALF, HUMAN_RADIUS, HUMAN_ZC, ROBOT_RADIUS, SUBSTEPS, ModelCache

log = logging.getLogger(__name__)
COLLISION_DISTANCE = ROBOT_RADIUS + HUMAN_RADIUS
# env.human_avoidance -> how humanoids change their preferred velocity (None: they do not)
AVOIDANCE = {"none": lambda cfg: None, "orca": OrcaAvoidance}
IDLE_EPISODE = 2**31  # played by envs with nothing left to evaluate; evaluators drop its results
START_CANDIDATES = 64  # start cells drawn per round
START_ROUNDS = 8  # rounds before giving up on the start rules


MAX_EPISODE_ID = 2**63 - 1  # episode ids are int64 (the metrics' episode_id column)


def non_negative_ints(values, what: str) -> np.ndarray:
    """``values`` as int64, or a ValueError naming ``what`` for a negative, fractional,
    non-finite, too large (beyond int64) or non-numeric one (numpy would truncate 2.7 to
    episode 2, wrap 2**64-1 round to -1, or fail deep inside)."""
    array = np.asarray(values)
    if array.dtype.kind == "b" or array.dtype.kind not in "iuf":
        raise ValueError(f"{what} must be non-negative integers, got {list(np.ravel(values))}")
    bad = [v for v in array.ravel().tolist()
           if not math.isfinite(v) or v < 0 or v != int(v) or v > MAX_EPISODE_ID]
    if bad:
        raise ValueError(f"{what} must be non-negative integers below 2**63, got {bad}")
    return array.astype(np.int64)


class SocialNavSim:
    """Batched simulator. ``reset(mask)`` then ``step(actions)``; observations are dicts of
    numpy arrays with a leading env dimension (buffers reused between calls: copy to keep)."""

    def __init__(self, cfg: SimConfig, num_envs: int = 1, seed: int = 0, avoidance=None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise TypeError(f"num_envs must be a whole number of sub-envs, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        check_memory("num_envs", int(num_envs))
        self.cfg = cfg
        self.num_envs = E = num_envs
        self.cameras = [CAMERA_PRESETS[name] for name in cfg.cameras]
        self.cols, self.rows = pixel_slopes(cfg.depth_width, cfg.depth_height, cfg.hfov_deg)
        self.models = ModelCache(cfg.scene_cache)
        self.n_scenes = cfg.num_scenes or split_size(cfg.split)
        self._split_code = zlib.crc32(cfg.split.encode())
        self.seed(seed)
        self.humans = Humanoids(cfg, E, avoidance if avoidance is not None else AVOIDANCE[cfg.human_avoidance](cfg))
        self.worlds: list = [None] * E
        self.datas: list = [None] * E
        self.episode_id = np.full(E, -1, dtype=np.int64)
        self.scene_index = np.zeros(E, dtype=np.int64)
        self.robot_pose = np.zeros((E, 3))
        self.robot_start = np.zeros((E, 2))
        self.start_rules_met = np.ones(E, dtype=bool)  # the start met the distance and sight rules
        self.warned_start = False  # whether a start that misses those rules was logged
        self.forward_speed = np.zeros(E)
        self.steps = np.zeros(E, dtype=np.int64)
        self.task = SocialNavTask(cfg, E)
        K, H, W = len(self.cameras), cfg.depth_height, cfg.depth_width
        self.depth = np.zeros((E, K, H, W), dtype=np.float32)
        self.hit = np.zeros((E, K, H, W), dtype=np.uint8)
        self._box_start = np.zeros(E + 1, dtype=np.int64)
        self._boxes = np.zeros((0, 5))
        self.obs = {}
        self._all_envs = np.arange(E)

    STATE = ("episode_id", "scene_index", "robot_pose", "robot_start", "start_rules_met", "forward_speed", "steps",
             "depth", "hit")

    def state(self) -> dict:
        """Everything of the simulator that lives on between two steps, as numpy arrays and
        plain data only, so an interrupted run stores it without pickling objects: the
        arrays above, the episode-id streams, each env's MuJoCo integration state, the
        humanoids and the task. The worlds are rebuilt from ``scene_index`` on load."""
        integration = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = []
        for world, data in zip(self.worlds, self.datas):
            if world is None:
                physics.append(None)
                continue
            out = np.empty(mujoco.mj_stateSize(world.model, integration))
            mujoco.mj_getState(world.model, data, out, integration)
            physics.append(out)
        return {"arrays": {k: getattr(self, k).copy() for k in self.STATE},
                "episode_rngs": [g.bit_generator.state for g in self._episode_rngs],
                "physics": physics, "obs": {k: v.copy() for k, v in self.obs.items()},
                "humans": self.humans.state(), "task": self.task.state()}

    def load_state(self, state: dict):
        """Continue from a ``state()`` of a simulator built with the same config."""
        cfg, integration = self.cfg, mujoco.mjtState.mjSTATE_INTEGRATION
        for k in self.STATE:
            setattr(self, k, np.array(state["arrays"][k], dtype=getattr(self, k).dtype))
        self._episode_rngs = [generator_from_state(g) for g in state["episode_rngs"]]
        for e, physics in enumerate(state["physics"]):
            if physics is None:
                self.worlds[e] = self.datas[e] = None
                continue
            world = self.models.get(load_scene(cfg.split, int(self.scene_index[e]), cfg.layout), cfg.n_humans)
            self.worlds[e], self.datas[e] = world, mujoco.MjData(world.model)
            mujoco.mj_setState(world.model, self.datas[e], np.asarray(physics, dtype=np.float64), integration)
            mujoco.mj_forward(world.model, self.datas[e])
        self.humans.load_state(state["humans"], [None if w is None else w.nav for w in self.worlds])
        self.task.load_state(state["task"])
        self.obs = {k: np.array(v) for k, v in state["obs"].items()}
        if all(w is not None for w in self.worlds):
            self._refresh_boxes()

    def seed(self, seed: int):
        """Reseed the streams that draw each env's episode ids."""
        seed = non_negative_ints([seed], "seeds")[0]
        self._episode_rngs = [np.random.default_rng([int(seed), e]) for e in range(self.num_envs)]

    # ------------------------------------------------------------------ reset
    def reset(self, mask=None, episode_ids=None) -> dict:
        """Start new episodes in the envs selected by ``mask`` (all by default).

        ``episode_ids`` (one per selected env) replays given episodes; by default each env
        draws the next id from its own seeded stream.
        """
        envs = np.arange(self.num_envs) if mask is None else np.nonzero(np.asarray(mask, dtype=bool))[0]
        if episode_ids is not None:
            episode_ids = non_negative_ints(np.atleast_1d(np.asarray(episode_ids)), "episode ids")
            if episode_ids.shape != envs.shape:
                raise ValueError(f"got {episode_ids.shape[0]} episode ids for {len(envs)} envs being reset")
        for n, e in enumerate(envs):
            eid = int(episode_ids[n]) if episode_ids is not None else int(self._episode_rngs[e].integers(2**31))
            self._reset_env(int(e), eid)
        self._refresh_boxes()
        self._observe(np.zeros(self.num_envs, dtype=bool), envs)
        return self.obs

    def nav_grid(self, e: int) -> NavGrid:
        """Occupancy grid and planner of env ``e``'s current scene (privileged: the map)."""
        return self.worlds[e].nav

    def _reset_env(self, e: int, episode_id: int):
        cfg = self.cfg
        rng = np.random.default_rng([self._split_code, episode_id])
        index = int(rng.integers(self.n_scenes))
        world = self.models.get(load_scene(cfg.split, index, cfg.layout), cfg.n_humans)
        nav = world.nav
        if self.worlds[e] is not world:
            self.worlds[e], self.datas[e] = world, mujoco.MjData(world.model)
        data = self.datas[e]
        mujoco.mj_resetData(world.model, data)
        cells = nav.nav_cells
        humans = nav.cell_center(cells[rng.integers(len(cells), size=cfg.n_humans)])
        fields = [nav.distance_field(h) for h in humans]
        robot_xy, self.start_rules_met[e] = self._robot_start(nav, rng, humans, fields[0])
        yaw = rng.uniform(-np.pi, np.pi)
        data.qpos[:] = (robot_xy[0], robot_xy[1], yaw)
        mujoco.mj_forward(world.model, data)
        self.humans.reset_env(e, nav, rng, humans, fields)
        self.episode_id[e], self.scene_index[e] = episode_id, index
        self.robot_pose[e] = (robot_xy[0], robot_xy[1], yaw)
        self.robot_start[e] = robot_xy
        self.forward_speed[e] = 0.0
        self.steps[e] = 0
        self.task.start(e)

    def _robot_start(self, nav: NavGrid, rng, humans, target_field) -> tuple[np.ndarray, bool]:
        """A start within [min_start_distance, max_start_distance] of the target humanoid
        (geodesic, or with ``start_distance=euclidean`` straight-line from a cell that can
        reach it, as Habitat's ``min_distance_start_agents``), out of its line of sight if
        ``start_hidden``, and clear of every humanoid, with whether it meets those rules.
        Candidates are drawn in rounds; if none of ``START_ROUNDS`` rounds has one, the
        candidate whose distance is nearest to the range (the episode record's
        ``start_rules_met`` is then 0)."""
        cfg = self.cfg
        far = cfg.max_start_distance or np.inf
        tried = []
        for _ in range(START_ROUNDS):
            cells = nav.nav_cells[rng.integers(len(nav.nav_cells), size=START_CANDIDATES)]
            geo = target_field[cells[:, 0], cells[:, 1]]
            if cfg.start_distance == "euclidean":
                straight = np.linalg.norm(nav.cell_center(cells) - humans[0], axis=1)
                geo = np.where(np.isfinite(geo), straight, np.inf)
            for ij, g in zip(cells, geo):
                xy = nav.cell_center(ij)
                if (cfg.min_start_distance <= g <= far
                        and np.linalg.norm(humans - xy, axis=1).min() > 2 * COLLISION_DISTANCE
                        and not (cfg.start_hidden and nav.line_of_sight(xy, humans[0]))):
                    return xy, True
            tried.append((cells, geo))
        cells, geo = (np.concatenate(parts) for parts in zip(*tried))
        miss = np.where(np.isfinite(geo), np.maximum(cfg.min_start_distance - geo, geo - far), np.inf)
        best = int(np.argmin(miss))
        if not self.warned_start:  # once per simulator: a setting no scene can meet would repeat it every episode
            self.warned_start = True
            log.warning("no start meets env.min_start_distance=%g, env.max_start_distance=%g and env.start_hidden=%s "
                        "in a scene of %s: the episode starts %.1f m from the humanoid instead (episodes.csv marks "
                        "such episodes start_rules_met=0; the summary counts them)", cfg.min_start_distance,
                        cfg.max_start_distance, cfg.start_hidden, cfg.split, geo[best])
        return nav.cell_center(cells[best]), False

    def _refresh_boxes(self):
        counts = [len(w.scene.boxes) for w in self.worlds]
        self._box_start[1:] = np.cumsum(counts)
        self._boxes = np.concatenate([w.scene.boxes for w in self.worlds])

    # ------------------------------------------------------------------ step
    def check_actions(self, actions) -> np.ndarray:
        """Validate a (num_envs, 2) action batch; finite values are clipped to [-1, 1]."""
        a = np.asarray(actions)
        if a.dtype.kind not in "fiu":
            raise ValueError(f"actions must be numbers (linear, angular velocity), got dtype {a.dtype}")
        a = a.astype(np.float64)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2) "
                             f"(linear, angular velocity per env), got {a.shape}")
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            raise ValueError(f"actions contain NaN or inf in env(s) {np.nonzero(bad)[0].tolist()}: "
                             f"{a[bad].tolist()}")
        return np.clip(a, -1.0, 1.0)

    @property
    def episode_metrics(self) -> list:
        """Per env: the metrics of its last finished episode (None while one runs)."""
        return self.task.episode_metrics

    def step(self, actions):
        """Advance every env by one 0.04 s step. Returns (obs, reward, terminated, truncated).

        Envs whose episode has already ended are not advanced: reset them first.
        """
        cfg = self.cfg
        a = self.check_actions(actions)
        if self.task.done.any():
            raise RuntimeError(f"env(s) {np.nonzero(self.task.done)[0].tolist()} finished their episode; "
                               "call reset(mask) on them before stepping")
        v, w = a[:, 0] * cfg.max_lin_vel, a[:, 1] * cfg.max_ang_vel
        yaw = self.robot_pose[:, 2]
        heading = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
        old_xy = self.robot_pose[:, :2].copy()
        for e in range(self.num_envs):
            world, data = self.worlds[e], self.datas[e]
            data.qvel[0] = v[e] * heading[e, 0]
            data.qvel[1] = v[e] * heading[e, 1]
            data.qvel[2] = w[e]
            mujoco.mj_step(world.model, data, nstep=SUBSTEPS)
            self.robot_pose[e] = data.qpos[:3]
        self.robot_pose[:, 2] = wrap_angle(self.robot_pose[:, 2])
        moved = self.robot_pose[:, :2] - old_xy
        self.forward_speed = (moved * heading).sum(axis=1) / DT
        self.humans.step(DT, self.robot_pose[:, :2], moved / DT, self._boxes, self._box_start)
        self.steps += 1
        obs = self._observe(np.ones(self.num_envs, dtype=bool), self._all_envs)
        return obs, self.task.reward, self.task.terminated, self.task.truncated

    def _observe(self, stepped: np.ndarray, rendered: np.ndarray) -> dict:
        """Sense the current state (only the envs in ``rendered`` are re-rendered) and let
        the task score it; close the episodes that ended."""
        cfg = self.cfg
        for e in rendered:
            data = self.datas[e]
            data.mocap_pos[self.worlds[e].mocap_ids, :2] = self.humans.pos[e]
            data.mocap_pos[self.worlds[e].mocap_ids, 2] = HUMAN_ZC
        self._render(rendered)
        target = self.humans.pos[:, 0]
        rel = target - self.robot_pose[:, :2]
        distance = np.linalg.norm(rel, axis=1)
        bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - self.robot_pose[:, 2])
        visible = (self.hit == HIT_HUMANOID).sum(axis=(1, 2, 3)) >= cfg.detect_min_pixels
        all_dist = np.linalg.norm(self.humans.pos - self.robot_pose[:, None, :2], axis=2)
        collided = (all_dist < COLLISION_DISTANCE).any(axis=1)
        clearance = np.array([self.worlds[e].nav.clearance_at(self.robot_pose[e, :2]) for e in range(self.num_envs)])
        band_distance = self._band_distance(distance, target)
        behaviour = self.task.update(stepped, self.steps, distance, band_distance,
                                     self._reward_distance(distance, target), bearing, visible,
                                     collided, self.forward_speed, target, clearance)
        for e in self.task.ended():
            self.task.finish(int(e), int(self.steps[e]), self.worlds[e].nav, self.robot_start[e],
                             episode_id=self.episode_id[e], scene_index=self.scene_index[e],
                             start_rules_met=self.start_rules_met[e])
        self.obs = {
            "depth": self.depth,
            "hit_id": self.hit,
            "hgps": np.stack([distance, bearing], axis=1).astype(np.float32),
            "human_pos": target.astype(np.float32),
            "robot_pose": self.robot_pose.astype(np.float32),
            "behaviour": behaviour,
        }
        return self.obs

    def _band_distance(self, distance: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The distance the follow band is judged by: Euclidean, or (``found_distance=
        geodesic``, as Habitat's ``social_nav_stats``) geodesic, so a humanoid 1.5 m away
        behind a wall is not "found". Only pairs within ``follow_max`` need a search: the
        geodesic is never shorter than the straight line."""
        if self.cfg.found_distance == "euclidean":
            return distance
        out = distance.copy()
        limit = self.cfg.follow_max
        for e in np.nonzero(distance <= limit)[0]:
            out[e] = self.worlds[e].nav.geodesic_within(self.robot_pose[e, :2], target[e], limit)
        return out

    def _reward_distance(self, distance: np.ndarray, target: np.ndarray) -> np.ndarray:
        """What the reward measures: ``distance`` (Euclidean), or (``reward.distance=
        geodesic``, Habitat's ``use_geo_distance``) the geodesic up to a reach R (the larger
        of the band's edge and ``facing_distance``) and max(Euclidean, R) beyond it, which
        is continuous where the two meet. Habitat searches the whole path every step; the
        band and the facing term, which the geodesic changes, are all decided within R,
        and a search bounded by R is cheap (docs/deviations.md)."""
        if self.cfg.reward.distance == "euclidean":
            return distance
        reach = max(self.cfg.follow_max, self.cfg.reward.facing_distance)
        out = np.maximum(distance, reach)
        for e in np.nonzero(distance <= reach)[0]:
            out[e] = min(self.worlds[e].nav.geodesic_within(self.robot_pose[e, :2], target[e], reach), reach)
        return out

    def _render(self, envs: np.ndarray):
        cfg = self.cfg
        poses = camera_poses(self.robot_pose, self.cameras)
        if cfg.depth_engine == "columns":
            cast_depth_columns(envs, self._boxes, self._box_start, self.humans.pos, HUMAN_RADIUS, HUMAN_ZC, HUMAN_HALF,
                               poses, self.cols, self.rows, cfg.max_depth, self.depth, self.hit)
            return
        for e in envs:
            world, data = self.worlds[e], self.datas[e]
            mujoco.mj_kinematics(world.model, data)
            engine = MujocoDepth(world.model, world.geom_hit, world.robot_body)
            for k in range(len(self.cameras)):
                self.depth[e, k], self.hit[e, k] = engine.render(data, poses[e, k], self.cols, self.rows,
                                                                 cfg.max_depth)
