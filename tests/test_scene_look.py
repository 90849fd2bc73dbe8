"""What a user sees of a hand-written scene: the arena's look for what it leaves unstyled,
episode views that frame the walls around the crowd, stills that draw no robot the scene
does not place."""

import os

import numpy as np
import pytest

from socnav_mj.config import PhysicsConfig
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import SocNavError
from socnav_mj.obstacles import Obstacle
from socnav_mj.types import ObstacleKind
from socnav_mj.world import build_world
from socnav_mj.world.builder import UNSTYLED_RGBA
from socnav_mj.world.render import scenario_extent
from socnav_mj.world.scene import OBSTACLE_RGBA, Scene

PLAIN = """<mujoco><worldbody>
  <geom name="floor" type="plane" size="20 20 0.1"/>
  <geom name="wall" type="box" pos="0 2 0.5" size="3 0.1 0.5"/>
  <geom name="post" type="cylinder" pos="-2 -1 0.5" size="0.3 0.5" rgba="0.8 0.1 0.1 1"/>
</worldbody></mujoco>"""


def test_unstyled_geoms_and_a_scene_without_light_get_the_arenas_look():
    world = build_world(2, PhysicsConfig(), arena=Scene.from_string(PLAIN).spec)
    m = world.model
    floor, wall, post = (m.geom(n) for n in ("floor", "wall", "post"))
    assert floor.matid[0] >= 0 and m.mat_texid[floor.matid[0]].max() >= 0  # checker floor
    np.testing.assert_allclose(wall.rgba, OBSTACLE_RGBA)  # was MuJoCo's grey, as the floor
    np.testing.assert_allclose(post.rgba, [0.8, 0.1, 0.1, 1])  # the scene's own colour stays
    assert m.nlight == 1 and m.vis.headlight.ambient[0] == pytest.approx(0.35)
    styled = build_world(2, PhysicsConfig(), arena=Scene.load(_packaged("doorway")).spec).model
    assert styled.nlight == 1 and styled.ntex == 1  # the scene's own, nothing added


def test_the_look_changes_no_physics():
    """The same scene, styled by hand as the arena would style it: equal episodes."""
    styled = PLAIN.replace('size="3 0.1 0.5"/>', 'size="3 0.1 0.5" rgba="0.3 0.28 0.26 1"/>')
    assert styled != PLAIN and tuple(UNSTYLED_RGBA) == (0.5, 0.5, 0.5, 1.0)
    runs = []
    for text in (PLAIN, styled):
        env = SocNavEnv("SimpleCircle", scene=Scene.from_string(text), human_model="diverse")
        obs, _ = env.reset(seed=4242)
        trace = [obs["humans"].copy()]
        for _ in range(30):
            obs, _, terminated, truncated, _ = env.step([0.3, 0.3])
            trace.append(obs["humans"].copy())
            if terminated or truncated:
                break
        assert len(trace) > 10
        runs.append(np.array(trace))
    np.testing.assert_array_equal(runs[0], runs[1])


def _box(name, center, half):
    return Obstacle(name, ObstacleKind.BOX, center, half, 0.0)


def test_episode_views_frame_the_walls_near_the_crowd_only():
    starts, goals = np.array([[3.0, 0.0], [-3.6, 1.0]]), np.array([[-3.0, 0.0], [3.6, -1.0]])
    robot = [np.array([0.0, -3.0]), np.array([0.0, 3.0])]
    assert scenario_extent(starts, goals, robot) == pytest.approx(1.1 * 3.6 + 1.0)
    room = [_box("north", (0.0, 5.1), (6.0, 0.1)), _box("south", (0.0, -5.1), (6.0, 0.1))]
    # the walls' parts within 3.6 + 2 m of the centre: faces at |y| = 5.2, x up to 5.6
    assert scenario_extent(starts, goals, robot, room) == pytest.approx(5.6 + 0.8)
    hall = [_box("far", (0.0, 12.0), (30.0, 0.15))]  # crosses the view's x range, 12 m out
    assert scenario_extent(starts, goals, robot, hall) == pytest.approx(1.1 * 3.6 + 1.0)
    long_wall = [_box("long", (0.0, 4.5), (40.0, 0.1))]  # ends far out, passes near the crowd
    assert scenario_extent(starts, goals, robot, long_wall) == pytest.approx(5.6 + 0.8)
    inner = [_box("near", (0.0, 4.0), (1.0, 0.1))]  # within the agents' own view
    assert scenario_extent(starts, goals, robot, inner) == pytest.approx(1.1 * 3.6 + 1.0)


def test_a_still_without_robot_sites_draws_no_robot(tmp_path):
    if os.environ.get("MUJOCO_GL") not in (None, "egl", "osmesa"):
        pytest.skip(f"MUJOCO_GL={os.environ['MUJOCO_GL']} is not a headless backend")
    import imageio.v3 as iio

    from socnav_mj.recording.video import scene_still

    def yellow(img):
        return ((img[..., 0] > 200) & (img[..., 1] > 150) & (img[..., 2] < 90)).sum()

    sited = PLAIN.replace("</worldbody>", '<site name="robot_start" pos="0 -3 0"/></worldbody>')
    try:
        scene_still(Scene.from_string(sited), tmp_path / "sited.png")
    except SocNavError as exc:
        pytest.skip(f"no GL backend here: {exc}")
    scene_still(Scene.from_string(PLAIN), tmp_path / "plain.png")
    assert yellow(iio.imread(tmp_path / "sited.png")) > 50
    assert yellow(iio.imread(tmp_path / "plain.png")) == 0


def _packaged(name):
    from socnav_mj.world.scene import scene_path

    return scene_path(name)


def test_render_frames_each_episode_once_and_again_after_close():
    if os.environ.get("MUJOCO_GL") not in (None, "egl", "osmesa"):
        pytest.skip(f"MUJOCO_GL={os.environ['MUJOCO_GL']} is not a headless backend")
    env = SocNavEnv("SimpleCircle", render_mode="rgb_array")  # its view follows the starts

    def framed():
        s = env.scenario
        return scenario_extent(
            s.human_starts, s.human_goals, [s.robot_start, s.robot_goal], env.obstacles
        )

    env.reset(seed=11)
    try:
        env.render()
    except SocNavError as exc:
        pytest.skip(f"no GL backend here: {exc}")
    first = env._renderer.extent
    assert first == pytest.approx(framed())
    for seed in range(12, 60):  # an episode whose humans start farther out than the robot
        env.reset(seed=seed)
        if framed() != pytest.approx(first):
            break
    env.render()
    assert env._renderer.extent == pytest.approx(framed()) != first
    env.close()
    env.render()  # a new renderer, framed again
    assert env._renderer.extent == pytest.approx(framed())
    env.close()
