import math

import numpy as np
import pytest

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ScenarioError
from socnav_mj.obstacles import Obstacle, ObstacleSet, obstacle_distances
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.presets import env_config
from socnav_mj.recording import Recorder, run_episode
from socnav_mj.scenarios import sample
from socnav_mj.world.scene import Scene, SceneError, scene_path

FLOOR = '<geom name="floor" type="plane" size="20 20 0.1"/>'


def xml(body: str) -> str:
    return f"<mujoco><worldbody>{body}</worldbody></mujoco>"


def test_obstacle_geometry_by_hand():
    box = Obstacle("b", "box", (1.0, 0.0), (1.0, 0.5), yaw=math.pi / 2)  # 1 x 2 m, rotated
    np.testing.assert_allclose(
        box.distance(np.array([[1.0, 2.0], [1.0, 0.0], [2.0, 0.0]])), [1.0, -0.5, 0.5]
    )
    np.testing.assert_allclose(box.nearest(np.array([[1.0, 3.0]])), [[1.0, 1.0]], atol=1e-12)
    poly = box.polygon()
    area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    assert area == pytest.approx(2.0)  # positive: counter-clockwise, as RVO2 wants
    cyl = Obstacle("c", "cylinder", (0.0, 0.0), (0.5, 0.5))
    np.testing.assert_allclose(cyl.distance(np.array([[2.0, 0.0]])), [1.5])
    np.testing.assert_allclose(cyl.nearest(np.array([[0.0, -3.0]])), [[0.0, -0.5]], atol=1e-12)


def test_scene_edit_round_trip(tmp_path):
    s = Scene.from_string(xml(FLOOR))
    s.add_wall("north", (-5, 3), (5, 3))
    s.add_box("table", (1, 1), (0.6, 0.4), yaw=0.3)
    s.add_cylinder("pillar", (-2, 0), 0.3)
    s.move("table", (2, 1))
    s.remove("pillar")
    assert s.names() == ["north", "table"]
    s.save(tmp_path / "a.xml")
    back = Scene.load(tmp_path / "a.xml")
    for a, b in zip(back.obstacles(), s.obstacles(), strict=True):
        assert a.name == b.name and a.kind == b.kind
        np.testing.assert_allclose(a.center, b.center, atol=1e-6)  # MJCF keeps 6 digits
        np.testing.assert_allclose(a.half, b.half, atol=1e-6)
        assert a.yaw == pytest.approx(b.yaw, abs=1e-6)
    back.save(tmp_path / "b.xml")
    assert (tmp_path / "a.xml").read_text() == (tmp_path / "b.xml").read_text()


@pytest.mark.parametrize(
    "text,message",
    [
        ("<mujoco><worldbody><geom", "does not parse"),
        (xml('<geom name="b" type="box" size="1 1 1"/>'), "has no floor"),
        (
            xml(FLOOR + '<geom name="s" type="sphere" size="0.5"/>'),
            "unsupported type sphere; obstacles may be box, cylinder",
        ),
        (xml(FLOOR + '<geom type="box" size="1 1 1"/>'), "needs a name"),
        (  # its geoms collided yet were no obstacles: humans were placed inside them
            xml(FLOOR + '<body name="desk"><geom name="top" type="box" size="1 1 1"/></body>'),
            "body 'desk' holds geoms, which would not be obstacles",
        ),
        (
            xml(
                FLOOR + '<body name="cart" pos="0 0 0.5"><freejoint/><body name="lid">'
                '<geom name="c" type="box" size="0.3 0.3 0.3"/></body></body>'
            ),
            "body 'cart' has a joint; a scene holds static obstacles only",
        ),
        ('<robot name="r"><link name="base"/></robot>', "not an MJCF file .its root .*<robot>"),
        (
            xml(FLOOR + '<geom name="tilt" type="box" size="1 1 1" euler="30 0 0"/>'),
            "scene .*s.xml: obstacle 'tilt' is tilted",
        ),
        (
            xml(FLOOR + '<frame pos="1 0 0"><geom name="s" type="sphere" size="0.5"/></frame>'),
            "unsupported type sphere",
        ),
    ],
)
def test_bad_scene_files_are_one_line_errors(tmp_path, text, message):
    p = tmp_path / "s.xml"
    p.write_text(text)
    with pytest.raises(SceneError, match=message) as err:
        Scene.load(p)
    assert "\n" not in str(err.value)


def test_frames_group_obstacles():
    s = Scene.from_string(
        xml(
            FLOOR + '<frame pos="2 1 0" euler="0 0 90"><geom name="a" type="box" '
            'pos="1 0 0.5" size="0.6 0.2 0.5"/></frame>'
        )
    )
    (a,) = s.obstacles()
    assert a.center == pytest.approx((2.0, 2.0)) and a.yaw == pytest.approx(math.pi / 2)


def test_obstacle_on_the_robot_start_is_a_clear_error():
    s = Scene.from_string(
        xml(FLOOR + '<geom name="crate" type="box" pos="0 -4 0.5" size="0.5 0.5 0.5"/>')
    )
    env = SocNavEnv("SimpleCircle", scene=s)
    with pytest.raises(ScenarioError, match="covers .* the robot's start"):
        env.reset(seed=0)


def test_scene_bad_path_and_names():
    with pytest.raises(SceneError, match="does not exist"):
        SocNavEnv("SimpleCircle", scene="no/such/scene.xml")
    assert scene_path("corridor").name == "corridor.xml"


@pytest.mark.parametrize("name", ["Corridor", "Doorway", "Room"])
def test_sampling_keeps_starts_and_goals_clear_of_obstacles(name):
    env = SocNavEnv(name)
    cfg = env.cfg.scenario
    for seed in range(30):
        s = sample(np.random.default_rng(seed), cfg, env.obstacles)
        for pts in (s.human_starts, s.human_goals):
            assert np.all(obstacle_distances(env.obstacles, pts) > s.human_radii + cfg.clearance)


def test_robot_driven_into_a_wall_collides():
    env = SocNavEnv("Corridor", n_humans=1)
    env.reset(seed=0)
    for _ in range(40):
        _, r, term, _, info = env.step([0.0, 1.0])  # straight at the north wall
        if term:
            break
    assert info["outcome"] == "collision" and info["obstacle_collision"] and not info["collision"]
    assert r == -0.25


def _wall_overlap_bench():
    """bench/wall_overlap.py, the script whose numbers the docs quote."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "bench" / "wall_overlap.py"
    spec = importlib.util.spec_from_file_location("wall_overlap", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["Corridor", "Doorway"])
@pytest.mark.parametrize("model", ["orca", "sf", "diverse"])
def test_crowds_respect_walls(name, model, episodes=6):
    assert SocNavEnv(name).sim.stride == 1  # the trace samples every physics step
    worst = _wall_overlap_bench().worst_overlap(name, model, episodes)
    assert 0 <= worst < 0.02  # never more than 2 cm into a wall, so no centre ever inside


@pytest.mark.slow
@pytest.mark.parametrize("name", ["Corridor", "Doorway"])
@pytest.mark.parametrize("model", ["orca", "sf", "diverse"])
def test_crowds_respect_walls_over_200_episodes(name, model):
    test_crowds_respect_walls(name, model, episodes=200)


def test_value_planner_accepts_obstacles_without_new_weights():
    import torch

    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner

    env = SocNavEnv("Doorway")
    obs, _ = env.reset(seed=0)
    assert obs["obstacles"].shape == (6, 5) and np.all(obs["obstacles"][:, 2:4] == 0)
    assert np.allclose(obs["obstacles"][:, 4], 0.05)  # the wall margin: contact within it
    torch.manual_seed(0)
    d = Planner(make_network("sarl")).decide(obs, env.predict_humans())
    assert d.values.shape == (81,) and d.attention.shape == (6 + 6,)


def test_open_scenes_are_unchanged_by_scene_support():
    cfg = env_config("SimpleCircle")
    a = sample(np.random.default_rng(3), cfg.scenario)
    b = sample(np.random.default_rng(3), cfg.scenario, [])
    np.testing.assert_array_equal(a.human_starts, b.human_starts)
    assert "obstacles" not in SocNavEnv("SimpleCircle").observation_space.spaces


def test_obstacle_set_matches_each_obstacle_alone():
    """The vectorized set (what every env step uses) against the per-obstacle geometry,
    on points outside, on and inside rotated boxes and cylinders."""
    obstacles = [
        Obstacle("wall", "box", (1.0, -2.0), (2.0, 0.1), 0.3),
        Obstacle("table", "box", (-3.0, 1.0), (0.6, 0.4), -1.1),
        Obstacle("pillar", "cylinder", (2.0, 2.0), (0.5, 0.5)),
        Obstacle("crate", "box", (0.0, 3.0), (0.5, 0.5), 0.0),
    ]
    rng = np.random.default_rng(0)
    points = np.concatenate(
        [rng.uniform(-5, 5, (300, 2)), [[1.0, -2.0], [-3.1, 1.05], [2.1, 2.0], [0.2, 3.3]]]
    )
    group = ObstacleSet(obstacles)
    nearest = group.nearest(points)
    for w, o in enumerate(obstacles):
        np.testing.assert_allclose(nearest[:, w], o.nearest(points), atol=1e-12)
    alone = np.min([o.distance(points) for o in obstacles], axis=0)
    np.testing.assert_allclose(group.distances(points), alone, atol=1e-12)
    assert (group.distances(points[-4:]) < 0).all()  # the last four are inside


def test_a_finer_wall_step_still_samples_the_trace_every_0_025_s():
    fine = SocNavEnv("Corridor", config={"physics": {"wall_timestep": 0.0125}}).unwrapped
    assert fine.world.model.opt.timestep == 0.0125 and fine.sim.stride == 2
    open_ = SocNavEnv("SimpleCircle").unwrapped
    assert open_.world.model.opt.timestep == 0.025 and open_.sim.stride == 1
    fine.reset(seed=0)
    assert fine.sim.step(np.zeros((fine.world.handles.n_agents, 2))).trace.shape[0] == 11


def test_grown_rvo_polygons_keep_boxes_boxes_and_widen_cylinders():
    from socnav_mj.obstacles import rvo_polygons
    from socnav_mj.types import ObstacleKind

    box = Obstacle("b", ObstacleKind.BOX, np.array([1.0, 2.0]), np.array([1.0, 0.5]), 0.0)
    (plain,) = rvo_polygons([box])
    (grown,) = rvo_polygons([box], 0.05)
    assert len(grown) == 4
    np.testing.assert_allclose(np.abs(grown - [1.0, 2.0]).max(axis=0), [1.05, 0.55])
    np.testing.assert_allclose(np.abs(plain - [1.0, 2.0]).max(axis=0), [1.0, 0.5])
    pillar = Obstacle("c", ObstacleKind.CYLINDER, np.zeros(2), np.array([0.3, 0.3]), 0.0)
    (ring,) = rvo_polygons([pillar], 0.05)
    inner = np.hypot(*((ring[:-1] + ring[1:]) / 2).T)  # edge midpoints: the inscribed radius
    assert inner.min() >= 0.35 - 1e-9


@pytest.mark.parametrize("name", ["Doorway", "Corridor", "Room"])
def test_the_orca_robot_keeps_out_of_the_wall_margin(name):
    """A robot contact within physics.wall_margin of a wall is a collision, so the ORCA
    baseline is given obstacles grown by it; before, it drove into the band in 75 % of
    Doorway episodes (a QA pass)."""
    env = SocNavEnv(name)  # humans push it wallwards
    margin = env.cfg.physics.wall_margin
    gaps = []
    step = env.step

    def watched(action):
        out = step(action)
        trace = env.robot_trace()
        gaps.append(float((obstacle_distances(env.obstacles, trace) - env._radii[0]).min()))
        return out

    env.step = watched
    outcomes = [str(run_episode(Recorder(env), OrcaRobotPolicy(), s).outcome) for s in range(10)]
    assert len(gaps) > 10 and min(gaps) > margin, (outcomes, min(gaps))
    assert outcomes.count("success") >= 3, outcomes  # it does get somewhere


def _door_crossings(wall_distance: str, episodes: int = 6) -> tuple[int, int]:
    """Social Force humans that end Doorway on the other side of the wall (all of them have
    their goals there), the robot parked at its start."""
    cfg = {"crowd": {"social_force": {"wall_distance": wall_distance}}}
    env = SocNavEnv("Doorway", human_model="sf", config=cfg)
    crossed = total = 0
    for ep in range(episodes):
        env.reset(seed=2000 + ep)
        side = np.sign(env.agent_states()[0][1:, 0])
        assert np.all(np.sign(env.scenario.human_goals[:, 0]) == -side)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(np.zeros(2))
            done = term or trunc
        crossed += int((np.sign(env.agent_states()[0][1:, 0]) != side).sum())
        total += len(side)
    return crossed, total


def test_social_force_humans_get_through_the_doorway():
    """Helbing's wall term measured from the centre lets them through the 1.2 m door; from
    the surface (our earlier form, an option) its jambs held every one back (a QA pass)."""
    crossed, total = _door_crossings("centre")
    assert total == 36 and crossed >= 4, crossed
    assert _door_crossings("surface") == (0, 36)


def test_a_robot_that_ends_a_step_in_the_wall_margin_collides_in_that_step():
    """A robot contact with a wall means "within physics.wall_margin"; when a step ends
    inside that band, MuJoCo lists the contact only at the next step's first substep: the
    step itself is the collision (as for humans, tests/test_reward_metrics.py). Approaches
    at 24 speeds: some cross into the band in a step's last substep."""
    env = SocNavEnv("Corridor", n_humans=0)
    margin = env.cfg.physics.wall_margin
    for speed in np.linspace(0.2, 1.0, 24):
        env.reset(seed=1)
        for _ in range(80):
            _, _, term, trunc, info = env.step([0.0, speed])  # straight at the north wall
            robot = env.agent_states()[0][:1]
            gap = float(obstacle_distances(env.obstacles, robot)[0]) - env._radii[0]
            if gap < margin:
                assert info["obstacle_collision"] and term and info["outcome"] == "collision"
            if term or trunc:
                break
        assert info["outcome"] == "collision", speed


def test_robot_sites_are_where_their_frame_or_body_puts_them():
    """A site's own pos was read, so a <frame> (which the refusal of child bodies now
    suggests) or a static body moved the obstacles but not the robot's start and goal."""
    s = Scene.from_string(
        xml(
            FLOOR + '<frame pos="1 2 0" euler="0 0 90"><site name="robot_start" pos="0 -4 0"/>'
            '</frame><body name="marks" pos="0 1 0"><site name="robot_goal" pos="0 3 0"/></body>'
        )
    )
    np.testing.assert_allclose(s.site("robot_start"), [5.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(s.site("robot_goal"), [0.0, 4.0], atol=1e-12)
    assert s.site("nowhere") is None
    env = SocNavEnv("SimpleCircle", scene=s)
    env.reset(seed=3)
    np.testing.assert_allclose(env.scenario.robot_start, [5.0, 2.0], atol=1e-12)
