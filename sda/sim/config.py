"""Every knob of the simulator, in one dataclass that Hydra also uses as a schema (``env``).

Construction checks every field's type and range (``sda.config_checks``) and names the key;
``make_config`` builds one from keyword overrides (gymnasium's ``gym.make`` style) and
turns an unknown keyword into an error that lists the known keys.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from sda.config_checks import CheckedConfig
from sda.sim.scene import SPLITS, SceneLayout


@dataclass(frozen=True)
class CameraSpec:
    """A level camera mounted on the robot: offsets in the robot frame, yaw in degrees."""

    name: str = "arm"
    forward: float = 0.2
    lateral: float = 0.0
    height: float = 0.65
    yaw_deg: float = 0.0


CAMERA_PRESETS = {
    "arm": CameraSpec("arm", 0.2, 0.0, 0.65, 0.0),
    "stereo_left": CameraSpec("stereo_left", 0.15, 0.08, 0.5, 20.0),
    "stereo_right": CameraSpec("stereo_right", 0.15, -0.08, 0.5, -20.0),
}


SPEED_MODES = ("constant", "half", "random")
FOUND_DISTANCES = ("geodesic", "euclidean")
HUMAN_AVOIDANCE = ("none", "orca")  # the classes: sda.sim.simulator.AVOIDANCE
DEPTH_ENGINES = ("columns", "mujoco")


REWARD_DISTANCES = ("euclidean", "geodesic")
START_DISTANCES = ("geodesic", "euclidean")


@dataclass
class RewardConfig(CheckedConfig):
    """Social-navigation reward after Habitat 3.0's ``SocialNavReward`` plus the slack and
    success terms of its ``RLTaskEnv.get_reward`` (see ``reward.py``). Every weight is a
    magnitude: penalties are subtracted, so all weights are >= 0. The defaults are the
    study's reward; ``env/reward=habitat`` sets Habitat's training command's values."""

    section = "env.reward"

    follow: float = 1.0  # per step inside the 1-2 m band (Habitat: safe_dis_reward x toward_human_reward)
    approach: float = 1.0  # per metre of distance closed while too far (or opened while too close)
    facing: float = 0.1  # times cos(angle to humanoid), while within facing_distance
    facing_distance: float = 3.0
    collision: float = 10.0  # once, on the step that collides
    needless_backup: float = 0.1  # per m/s of backward speed while farther than the band
    slack: float = 0.0  # every step (Habitat's slack_reward, -0.1 in its training command)
    success: float = 0.0  # every step once the episode succeeded: success_follow_steps found steps
    end_on_success: bool = False  # a training episode ends on its success step (evaluation always plays on)
    distance: str = "euclidean"  # what the terms measure: "euclidean", or "geodesic" (use_geo_distance)

    def validate(self):
        for key in ("follow", "approach", "facing", "collision", "needless_backup", "slack", "success"):
            self.require(getattr(self, key) >= 0, key, "a weight >= 0 (penalties are subtracted: a negative "
                         "one would reward what it should punish)")
        self.require(self.facing_distance > 0, "facing_distance", "metres, > 0")
        self.require(self.distance in REWARD_DISTANCES, "distance", f"one of {REWARD_DISTANCES}")
        self.require(self.success > 0 or not self.end_on_success, "end_on_success",
                     "needs a success weight > 0 (an episode ending on a success it is not rewarded for)")


@dataclass
class SimConfig(CheckedConfig):
    section = "env"

    split: str = "train"
    num_scenes: int = 0  # draw scenes from the first num_scenes of the split; 0: all of it
    scene_width: list[float] = field(default_factory=lambda: [8.0, 12.0])  # metres, range of apartment widths
    scene_depth: list[float] = field(default_factory=lambda: [6.0, 10.0])  # metres, range of apartment depths
    scene_rooms: list[int] = field(default_factory=lambda: [3, 6])  # range of rooms per apartment
    n_humans: int = 1
    speed_mode: str = "constant"
    human_speed: float = 1.0  # m/s while walking
    pause_prob: float = 0.5  # chance of a pause on reaching a goal
    pause_min_steps: int = 25
    pause_max_steps: int = 75
    random_speed_change_prob: float = 0.02  # per step, speed_mode=random
    waypoint_radius: float = 0.0  # metres: a humanoid this close to its waypoint has reached it (0: on it)
    human_avoidance: str = "none"  # "none": humanoids ignore the robot and each other; "orca": ORCA (sda/sim/orca.py)
    orca_time_horizon: float = 2.0  # seconds ahead ORCA keeps humanoids and the robot apart
    orca_obstacle_horizon: float = 1.0  # seconds ahead ORCA keeps a humanoid off the boxes
    orca_neighbor_distance: float = 3.0  # metres: neighbours and boxes farther than this are ignored
    max_lin_vel: float = 1.5  # m/s at action 1 (humans walk at 1.0: the robot outruns them)
    max_ang_vel: float = 2.0  # rad/s at action 1
    max_steps: int = 1500
    cameras: list[str] = field(default_factory=lambda: ["arm"])
    depth_width: int = 32
    depth_height: int = 24
    hfov_deg: float = 90.0
    max_depth: float = 10.0
    depth_engine: str = "columns"
    found_distance: str = "geodesic"  # the 1-2 m band of "found": "geodesic" (Habitat) or "euclidean"
    follow_min: float = 1.0
    follow_max: float = 2.0
    facing_cos: float = 0.5  # "facing": cos(angle between heading and humanoid) above this
    backup_yield_distance: float = 1.5
    yield_speed: float = 0.1
    success_follow_steps: int = 400
    min_start_distance: float = 3.0  # metres between robot and humanoid at start (start_distance says how)
    max_start_distance: float = 0.0  # ... and at most this far; 0: no limit
    start_distance: str = "geodesic"  # how the start range is measured: "geodesic" or "euclidean" (Habitat's)
    start_hidden: bool = True  # the humanoid starts out of the robot's line of sight
    detect_min_pixels: int = 1
    scene_cache: int = 256
    reward: RewardConfig = field(default_factory=RewardConfig)

    def validate(self):
        need = self.require
        need(self.split in SPLITS, "split", f"expected one of {sorted(SPLITS)}")
        need(0 <= self.num_scenes <= SPLITS.get(self.split, (0, 0))[1], "num_scenes",
             f"split {self.split!r} has {SPLITS.get(self.split, (0, 0))[1]} scenes")
        need(1 <= self.n_humans <= 3, "n_humans", "between 1 and 3")
        # the upper bounds: a 0.1 m grid of 60 x 60 m (360,000 cells) is searched at every
        # reset; a 1 km apartment would take minutes before the first step
        for key, low, high in (("scene_width", 4.0, 60.0), ("scene_depth", 4.0, 60.0), ("scene_rooms", 1, 64)):
            pair = getattr(self, key)
            need(len(pair) == 2 and low <= pair[0] <= pair[1] <= high, key,
                 f"[min, max] with {low} <= min <= max <= {high}")
        need(self.speed_mode in SPEED_MODES, "speed_mode", f"one of {SPEED_MODES}")
        need(self.depth_engine in DEPTH_ENGINES, "depth_engine", f"one of {DEPTH_ENGINES}")
        need(len(self.cameras) >= 1 and all(c in CAMERA_PRESETS for c in self.cameras), "cameras",
             f"a non-empty list of {sorted(CAMERA_PRESETS)}")
        need(0 < self.depth_width <= 512, "depth_width", "1..512 pixels")
        need(0 < self.depth_height <= 512, "depth_height", "1..512 pixels")
        need(0 < self.hfov_deg < 180, "hfov_deg", "strictly between 0 and 180")
        for key in ("human_speed", "max_lin_vel", "max_ang_vel", "max_depth"):
            need(getattr(self, key) > 0, key, "must be positive")
        # Upper bounds far above any person or robot: past them a 0.04 s step moves farther
        # than the 0.5 m the collision and band checks resolve (a humanoid at 1e30 m/s was
        # "found" and "followed" in every episode)
        for key, most in (("human_speed", 5.0), ("max_lin_vel", 5.0), ("max_ang_vel", 20.0)):
            need(getattr(self, key) <= most, key, f"at most {most:g} (m/s or rad/s)")
        need(self.success_follow_steps >= 1, "success_follow_steps", "at least 1 found step")
        need(self.yield_speed >= 0, "yield_speed", "m/s, >= 0")
        need(self.backup_yield_distance > 0, "backup_yield_distance", "metres, > 0")
        need(self.max_steps >= 1, "max_steps", "at least 1")
        need(0 <= self.pause_min_steps <= self.pause_max_steps, "pause_min_steps",
             "0 <= pause_min_steps <= pause_max_steps")
        need(0 <= self.pause_prob <= 1, "pause_prob", "a probability")
        need(0 <= self.random_speed_change_prob <= 1, "random_speed_change_prob", "a probability")
        need(self.waypoint_radius >= 0, "waypoint_radius", "metres, >= 0")
        need(self.human_avoidance in HUMAN_AVOIDANCE, "human_avoidance", f"one of {HUMAN_AVOIDANCE}")
        need(self.human_avoidance != "orca" or self.waypoint_radius > 0, "waypoint_radius",
             "> 0 with human_avoidance=orca: an avoiding humanoid rarely lands on its waypoint (e.g. 0.2)")
        for key in ("orca_time_horizon", "orca_obstacle_horizon", "orca_neighbor_distance"):
            need(getattr(self, key) > 0, key, "must be > 0")
        need(0 < self.follow_min < self.follow_max, "follow_min", "0 < follow_min < follow_max")
        need(self.found_distance in FOUND_DISTANCES, "found_distance", f"one of {FOUND_DISTANCES}")
        need(-1 <= self.facing_cos <= 1, "facing_cos", "a cosine in [-1, 1]")
        need(self.min_start_distance >= 0, "min_start_distance", "non-negative")
        need(self.start_distance in START_DISTANCES, "start_distance", f"one of {START_DISTANCES}")
        need(self.max_start_distance == 0 or self.max_start_distance > self.min_start_distance,
             "max_start_distance", "0 (no limit) or above min_start_distance")
        need(self.detect_min_pixels >= 1, "detect_min_pixels", "at least 1")
        need(self.scene_cache >= 1, "scene_cache", "at least 1")

    @property
    def layout(self) -> SceneLayout:
        return SceneLayout(tuple(self.scene_width), tuple(self.scene_depth), tuple(self.scene_rooms))

    def to_dict(self) -> dict:
        return asdict(self)


def make_config(**overrides) -> SimConfig:
    """A validated ``SimConfig`` from keyword overrides (``reward`` may be a dict)."""
    known = {f.name for f in fields(SimConfig)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise TypeError(f"unknown sim option(s) {unknown}; known options: {sorted(known)}")
    reward = overrides.pop("reward", None)
    if isinstance(reward, dict):
        reward_keys = {f.name for f in fields(RewardConfig)}
        bad = sorted(set(reward) - reward_keys)
        if bad:
            raise TypeError(f"unknown reward option(s) {bad}; known options: {sorted(reward_keys)}")
        reward = RewardConfig(**reward)
    if "cameras" in overrides:
        overrides["cameras"] = list(overrides["cameras"])
    return SimConfig(**overrides) if reward is None else SimConfig(reward=reward, **overrides)
