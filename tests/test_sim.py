import mujoco
import numpy as np
import pytest

from sda.sim.config import make_config
from sda.sim.simulator import COLLISION_DISTANCE, SocialNavSim
from sda.sim.world import DT, ROBOT_RADIUS


def make_sim(num_envs=2, seed=0, **kw):
    return SocialNavSim(make_config(**kw), num_envs=num_envs, seed=seed)


def place(sim, e, robot_pose, human_xy=None, freeze_humans=True):
    data = sim.datas[e]
    data.qpos[:] = robot_pose
    data.qvel[:] = 0
    mujoco.mj_forward(sim.worlds[e].model, data)
    sim.robot_pose[e] = robot_pose
    if human_xy is not None:
        sim.humans.pos[e, 0] = human_xy
    if freeze_humans:
        sim.humans.pause[e] = 10**9


def rollout(sim, steps, rng):
    out = []
    for _ in range(steps):
        obs, r, term, trunc = sim.step(rng.uniform(-1, 1, (sim.num_envs, 2)))
        out.append({k: v.copy() for k, v in obs.items()} | {"reward": r.copy()})
        if (term | trunc).any():
            sim.reset(term | trunc)
    return out


def test_same_seed_same_episodes():
    a, b = make_sim(3, seed=7), make_sim(3, seed=7)
    oa, ob = a.reset(), b.reset()
    np.testing.assert_array_equal(a.episode_id, b.episode_id)
    for k in oa:
        np.testing.assert_array_equal(oa[k], ob[k])
    ra = rollout(a, 60, np.random.default_rng(0))
    rb = rollout(b, 60, np.random.default_rng(0))
    for x, y in zip(ra, rb):
        for k in x:
            np.testing.assert_array_equal(x[k], y[k])
    c = make_sim(3, seed=8)
    c.reset()
    assert not np.array_equal(c.episode_id, a.episode_id)


def test_episode_id_replays_regardless_of_env_slot():
    a, b = make_sim(1), make_sim(3)
    a.reset(episode_ids=[11])
    b.reset(episode_ids=[5, 6, 11])
    actions = np.random.default_rng(3).uniform(-1, 1, (40, 2))
    for act in actions:
        oa, *_ = a.step(act[None])
        ob, *_ = b.step(np.stack([act, act, act]))
        np.testing.assert_array_equal(oa["depth"][0], ob["depth"][2])
        np.testing.assert_array_equal(oa["human_pos"][0], ob["human_pos"][2])


def test_resetting_one_env_leaves_the_others_untouched():
    a, b = make_sim(3, seed=1), make_sim(3, seed=1)
    a.reset(), b.reset()
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    for _ in range(20):
        a.step(rng_a.uniform(-1, 1, (3, 2)))
        b.step(rng_b.uniform(-1, 1, (3, 2)))
    before = {k: v.copy() for k, v in a.obs.items()}
    obs = a.reset(np.array([True, False, False]))
    assert a.steps.tolist()[0] == 0 and a.steps.tolist()[1:] == [20, 20]
    for k in before:
        np.testing.assert_array_equal(obs[k][1:], before[k][1:])
    assert not np.array_equal(obs["robot_pose"][0], before["robot_pose"][0])
    for _ in range(20):
        act = rng_a.uniform(-1, 1, (3, 2))
        rng_b.uniform(-1, 1, (3, 2))
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        for k in ("depth", "robot_pose", "human_pos", "hgps"):
            np.testing.assert_array_equal(oa[k][1:], ob[k][1:])
        np.testing.assert_array_equal(ra[1:], rb[1:])


def test_bad_actions_raise_and_out_of_range_is_clipped():
    sim = make_sim(2)
    sim.reset()
    with pytest.raises(ValueError, match=r"NaN or inf in env\(s\) \[1\]"):
        sim.step([[0.0, 0.0], [np.nan, 0.0]])
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        sim.step(np.zeros(2))
    a, b = make_sim(1), make_sim(1)
    a.reset(episode_ids=[3]), b.reset(episode_ids=[3])
    oa, *_ = a.step([[5.0, -7.0]])
    ob, *_ = b.step([[1.0, -1.0]])
    np.testing.assert_array_equal(oa["robot_pose"], ob["robot_pose"])


def test_bad_config_names_the_key():
    with pytest.raises(TypeError, match="unknown sim option"):
        make_config(n_humanz=2)
    with pytest.raises(ValueError, match="n_humans=4"):
        make_config(n_humans=4)
    with pytest.raises(ValueError, match="speed_mode"):
        make_config(speed_mode="sprint")
    with pytest.raises(ValueError, match="cameras"):
        make_config(cameras=["belly"])


def test_robot_moves_at_commanded_speed_and_walls_stop_it():
    sim = make_sim(1, max_steps=4000)
    sim.reset(episode_ids=[0])
    nav = sim.nav_grid(0)
    # The most open cell: drive 10 steps at full speed, well inside its clearance.
    i, j = np.unravel_index(np.argmax(np.where(nav.nav, nav.clearance, -1)), nav.nav.shape)
    start = nav.cell_center((i, j))
    place(sim, 0, (start[0], start[1], 0.0), human_xy=start + (50.0, 50.0))
    for _ in range(5):
        sim.step([[1.0, 0.0]])
    np.testing.assert_allclose(sim.robot_pose[0], (start[0] + 5 * 1.5 * DT, start[1], 0.0), atol=1e-6)
    assert sim.forward_speed[0] == pytest.approx(1.5)
    # Now drive forward for 15 s in every direction: the robot never enters a box.
    boxes = sim.worlds[0].scene.boxes
    for yaw in np.linspace(-np.pi, np.pi, 8, endpoint=False):
        place(sim, 0, (start[0], start[1], yaw), human_xy=start + (50.0, 50.0))
        for _ in range(375):
            sim.step([[1.0, 0.0]])
            x, y = sim.robot_pose[0, :2]
            gap = np.hypot(np.maximum(0, np.maximum(boxes[:, 0] - x, x - boxes[:, 2])),
                           np.maximum(0, np.maximum(boxes[:, 1] - y, y - boxes[:, 3])))
            assert gap.min() > ROBOT_RADIUS - 0.02
        assert np.hypot(*(sim.robot_pose[0, :2] - start)) > 0.5


def test_collision_with_the_humanoid_terminates():
    sim = make_sim(1)
    sim.reset(episode_ids=[2])
    x, y, _ = sim.robot_pose[0]
    place(sim, 0, (x, y, 0.0), human_xy=(x + COLLISION_DISTANCE - 0.01, y))
    _, reward, terminated, truncated = sim.step([[0.0, 0.0]])
    assert terminated[0] and not truncated[0] and reward[0] < -5
    assert sim.episode_metrics[0]["CR"] == 1.0 and sim.episode_metrics[0]["episode_steps"] == 1
    with pytest.raises(RuntimeError, match="reset"):
        sim.step([[0.0, 0.0]])


def test_truncation_at_the_step_limit():
    sim = make_sim(1, max_steps=30)
    sim.reset(episode_ids=[1])
    for t in range(30):
        _, _, term, trunc = sim.step([[0.0, 0.0]])
        assert trunc[0] == (t == 29) and not term[0]
    assert sim.episode_metrics[0]["episode_steps"] == 30


def test_start_positions_hide_the_humanoid():
    sim = make_sim(8, split="val")
    for _ in range(3):
        sim.reset()
        for e in range(8):
            nav = sim.nav_grid(e)
            human = sim.humans.pos[e, 0]
            field = nav.distance_field(human)
            assert nav.geodesic(field, sim.robot_pose[e, :2]) >= 3.0
            assert not nav.line_of_sight(sim.robot_pose[e, :2], human)


@pytest.mark.parametrize("mode,speed", [("constant", 1.0), ("half", 0.5)])
def test_humanoid_walks_at_its_speed_mode(mode, speed):
    sim = make_sim(4, speed_mode=mode, pause_prob=0.0)
    sim.reset()
    start = sim.robot_pose.copy()
    steps = []
    for _ in range(100):
        before = sim.humans.pos[:, 0].copy()
        obs, _, term, trunc = sim.step(np.zeros((4, 2)))
        if (term | trunc).any():
            break
        steps.append(np.linalg.norm(sim.humans.pos[:, 0] - before, axis=1))
    steps = np.array(steps)
    assert steps.max() <= speed * DT + 1e-9
    assert np.median(steps) == pytest.approx(speed * DT, rel=1e-6)
    np.testing.assert_allclose(sim.robot_pose, start, atol=1e-9)  # zero actions: the robots stayed put


def test_several_humanoids_and_random_speed():
    sim = make_sim(2, n_humans=3, speed_mode="random", random_speed_change_prob=0.2)
    obs = sim.reset()
    assert sim.humans.pos.shape == (2, 3, 2)
    for _ in range(30):
        obs, _, term, trunc = sim.step(np.zeros((2, 2)))
        if (term | trunc).any():
            sim.reset(term | trunc)
    assert len(np.unique(sim.humans.speed_factor)) > 2


def test_mujoco_depth_engine_renders_the_same_episode():
    a, b = make_sim(2, depth_engine="columns"), make_sim(2, depth_engine="mujoco")
    a.reset(), b.reset()
    rng = np.random.default_rng(0)
    for _ in range(10):
        act = rng.uniform(-1, 1, (2, 2))
        oa, *_ = a.step(act)
        ob, *_ = b.step(act)
        np.testing.assert_array_equal(oa["hit_id"], ob["hit_id"])
        np.testing.assert_allclose(oa["depth"], ob["depth"], atol=1e-5)


def test_avoidance_seam_gets_the_robot_and_the_obstacles_and_sets_the_velocity():
    seen = []

    def sidestep(preferred, context):
        seen.append(context)
        return np.tile([0.0, 0.5], preferred.shape[:-1] + (1,))  # always 0.5 m/s along +y

    sim = SocialNavSim(make_config(n_humans=2), num_envs=2, seed=0, avoidance=sidestep)
    sim.reset()
    before = sim.humans.pos.copy()
    sim.step(np.tile([1.0, 0.0], (2, 1)))
    ctx = seen[-1]
    assert ctx.positions.shape == (2, 2, 2) and ctx.dt == DT
    np.testing.assert_allclose(ctx.robot_xy, sim.robot_pose[:, :2])
    assert np.linalg.norm(ctx.robot_velocity, axis=1).max() > 1.0  # commanded 1.5 m/s forward
    for e in range(2):
        own = ctx.boxes[ctx.box_start[e]:ctx.box_start[e + 1]]
        np.testing.assert_array_equal(own, sim.worlds[e].scene.boxes)
    np.testing.assert_allclose(sim.humans.pos - before, np.tile([0.0, 0.5 * DT], (2, 2, 1)), atol=1e-12)


@pytest.mark.parametrize("radius,advanced", [(0.0, False), (0.3, True)])
def test_waypoint_arrival_is_by_radius(radius, advanced):
    sim = make_sim(1, pause_prob=0.0, waypoint_radius=radius)
    sim.reset()
    h = sim.humans
    h.waypoints[0, 0, :2] = [[2.0, 2.0], [4.0, 2.0]]
    h.n_waypoints[0, 0], h.next_wp[0, 0] = 2, 0
    h.pos[0, 0] = [1.75, 2.0]  # 0.25 m short of the first waypoint, more than one step away
    h.speed_factor[0, 0] = 0.1  # 0.004 m per step: it cannot step onto the waypoint
    h.step(DT, sim.robot_pose[:, :2])
    assert h.next_wp[0, 0] == (1 if advanced else 0)


def test_a_start_that_cannot_meet_the_rules_is_recorded_not_hidden():
    """No cell of a 10 m x 6 m apartment is 50 m (geodesic) from the humanoid."""
    impossible = make_sim(1, min_start_distance=50.0, max_steps=5)
    impossible.reset(episode_ids=[0])
    assert not impossible.start_rules_met[0]
    for _ in range(5):
        impossible.step(np.zeros((1, 2)))
    assert impossible.episode_metrics[0]["start_rules_met"] == 0.0
    sim = make_sim(1, max_steps=5)
    sim.reset(episode_ids=[0])
    assert sim.start_rules_met[0]


def _points_across_a_wall(sim, gap=1.5):
    """Two navigable points ``gap`` metres apart on either side of an interior wall, the
    way round longer than 2 m."""
    nav, scene = sim.worlds[0].nav, sim.worlds[0].scene
    for x0, y0, x1, y1, _ in scene.boxes[4:scene.n_walls]:  # the first four are the outer walls
        if x1 - x0 < y1 - y0:  # a wall along y: points left and right of it
            cx = (x0 + x1) / 2
            for y in np.arange(y0 + 0.5, y1 - 0.5, 0.1):
                a, b = (cx - gap / 2, y), (cx + gap / 2, y)
                if nav.nav[nav.cell(a)] and nav.nav[nav.cell(b)] and not nav.line_of_sight(a, b):
                    if nav.geodesic(nav.distance_field(a), b) > 2.5:
                        return a, b
    return None


def _episode_with_a_wall(sim):
    """The first episode id whose scene has two points across an interior wall, and them."""
    for eid in range(50):
        sim.reset(episode_ids=[eid])
        pair = _points_across_a_wall(sim)
        if pair:
            return eid, pair
    raise AssertionError("no scene with an interior wall along y in the first 50 episodes")


@pytest.mark.parametrize("found_distance,found", [("geodesic", False), ("euclidean", True)])
def test_a_humanoid_behind_a_wall_is_found_only_by_euclidean_distance(found_distance, found):
    sim = make_sim(1, found_distance=found_distance, max_steps=3)
    eid, ((ax, ay), human) = _episode_with_a_wall(sim)
    for _ in range(3):
        place(sim, 0, (ax, ay, 0.0), human_xy=human)  # facing +x: the humanoid, through the wall
        sim.step([[0.0, 0.0]])
    assert (sim.episode_metrics[0]["S"] == 1.0) == found


def test_the_geodesic_reward_distance_goes_round_the_wall_and_is_continuous_beyond_its_reach():
    """reward.distance=geodesic (Habitat's use_geo_distance): 1.5 m through a wall reads as
    the way round (capped at the 3 m reach of the facing term); in the open, and beyond
    the reach, it is the straight line."""
    from sda.resources import env_preset
    sim = make_sim(1, reward=env_preset("habitat")["reward"], max_steps=3)
    eid, ((ax, ay), human) = _episode_with_a_wall(sim)
    place(sim, 0, (ax, ay, 0.0), human_xy=human)
    nav = sim.worlds[0].nav
    way_round = nav.geodesic(nav.distance_field((ax, ay)), human)
    d = sim._reward_distance(np.array([1.5]), np.array([human]))[0]
    assert d == pytest.approx(min(way_round, 3.0), abs=1e-6) and d > 2.5
    far = np.array([[ax + 10.0, ay]])
    assert sim._reward_distance(np.array([10.0]), far)[0] == 10.0
    euclidean = make_sim(1, max_steps=3)
    euclidean.reset(episode_ids=[eid])
    assert euclidean._reward_distance(np.array([1.5]), np.array([human]))[0] == 1.5


def test_the_habitat_start_is_5_m_straight_line():
    """env=habitat's start rule (min_distance_start_agents 5, Euclidean, no line-of-sight
    rule): every start at least 5 m from the humanoid in a straight line, on a cell that
    can reach it."""
    from sda.resources import env_preset
    sim = make_sim(8, **(env_preset("habitat") | {"split": "val"}))
    for _ in range(3):
        sim.reset()
        assert sim.start_rules_met.all()
        for e in range(8):
            human = sim.humans.pos[e, 0]
            nav = sim.nav_grid(e)
            assert np.linalg.norm(sim.robot_pose[e, :2] - human) >= 5.0
            assert np.isfinite(nav.geodesic(nav.distance_field(human), sim.robot_pose[e, :2]))
