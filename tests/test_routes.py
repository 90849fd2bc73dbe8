"""Humans' routes round obstacles (socnav_mj.crowd.routes): waypoints, sight lines,
steering targets, and what they change in a scene (and do not in open arenas)."""

import math

import numpy as np
import pytest

from socnav_mj.crowd.routes import CORNER_OFFSET, Routes, clear
from socnav_mj.env import SocNavEnv
from socnav_mj.obstacles import Obstacle
from socnav_mj.types import ObstacleKind


def box(name, x, y, hx, hy):
    return Obstacle(name, ObstacleKind.BOX, np.array([x, y]), np.array([hx, hy]), 0.0)


# a wall along x = 0 from y = -3 to y = 1, open above
WALL = [box("w", 0.0, -1.0, 0.1, 2.0)]


def test_waypoints_sit_out_from_the_corners_and_sight_lines_avoid_the_wall():
    r = Routes(WALL)
    corner = 0.1 + CORNER_OFFSET  # mitred: out along both axes
    expected = {(-corner, 1.0 + CORNER_OFFSET), (corner, 1.0 + CORNER_OFFSET)}
    assert expected <= {tuple(np.round(n, 9)) for n in r.nodes}
    assert not clear(-2.0, 0.0, 2.0, 0.0, r.edges)  # through the wall
    assert clear(-2.0, 2.0, 2.0, 2.0, r.edges)  # above its end
    assert not clear(-2.0, 1.2, 2.0, 1.2, r.edges)  # within the 0.25 m sight clearance


def test_steering_targets_go_round_the_wall_at_the_route_length():
    r = Routes(WALL)
    pos, goal = np.array([[-2.0, 0.0]]), np.array([[2.0, 0.0]])
    dist = r.goal_distances(goal)
    target = r.steer(pos, goal, dist, np.array([True]))[0]
    a, b = np.array([-0.6, 1.5]), np.array([0.6, 1.5])  # the two waypoints above the end
    length = math.dist(pos[0], a) + math.dist(a, b) + math.dist(b, goal[0])
    np.testing.assert_allclose(np.linalg.norm(target - pos[0]), length)
    direction = (target - pos[0]) / length
    np.testing.assert_allclose(direction, (a - pos[0]) / math.dist(pos[0], a))
    # a goal in sight, or an inactive human, keeps its goal
    in_sight = np.array([[2.0, 3.5]])  # the line passes the wall's end 0.75 m above it
    on = np.array([True])
    np.testing.assert_array_equal(r.steer(pos, in_sight, r.goal_distances(in_sight), on), in_sight)
    np.testing.assert_array_equal(r.steer(pos, goal, dist, np.array([False])), goal)


def test_open_scenes_have_no_routes_and_walled_ones_can_turn_them_off():
    assert SocNavEnv("SimpleCircle").crowd.routes is None
    assert SocNavEnv("Doorway").crowd.routes is not None
    assert SocNavEnv("Doorway", config={"crowd": {"routes": False}}).crowd.routes is None


def _at_goal(model: str, routes: bool, episodes: int = 12) -> int:
    """Humans of ``model`` alone in Doorway (each its goal in the other room) who arrive."""
    cfg = {"crowd": {"routes": routes}}
    env = SocNavEnv("Doorway", human_model=model, n_humans=1, robot_visible=False, config=cfg)
    arrived = 0
    for ep in range(episodes):
        env.reset(seed=3000 + ep)
        done = False
        while not done and not env.crowd.reached.all():
            _, _, term, trunc, _ = env.step(np.zeros(2))
            done = term or trunc
        arrived += int(env.crowd.reached.sum())
    return arrived


@pytest.mark.parametrize("model", ["orca", "sf"])
def test_routes_take_humans_through_the_door(model):
    with_routes, straight = _at_goal(model, True), _at_goal(model, False)
    assert with_routes > straight, (with_routes, straight)
    if model == "orca":
        assert with_routes >= 10  # of 12


def test_no_route_through_a_corner_of_a_sealed_room():
    """Four walls closing a room: a sight line exactly through a corner of the clearance
    outline counts as blocked (it used to pass by rounding, so outside waypoints got a
    route to a goal inside and humans were led to the corner)."""
    walls = [
        box("n", 0.0, 1.5, 1.6, 0.1),
        box("s", 0.0, -1.5, 1.6, 0.1),
        box("e", 1.5, 0.0, 0.1, 1.6),
        box("w", -1.5, 0.0, 0.1, 1.6),
    ]
    r = Routes(walls)
    outside = np.abs(r.nodes).max(axis=1) > 1.6
    assert outside.sum() >= 4
    assert np.isinf(r.goal_distances(np.zeros((1, 2)))[0, outside]).all()
    for corner in ([-2.1, -2.1], [2.1, 2.1], [-1.5, -1.5]):
        assert not clear(corner[0], corner[1], 0.0, 0.0, r.edges), corner
    # a line along an outline edge but beyond its end is clear; one overlapping it is not
    edge = r.edges[0]
    ax, ay, bx, by = edge
    ext = np.array([bx - ax, by - ay])
    assert clear(bx + 0.5 * ext[0], by + 0.5 * ext[1], bx + ext[0], by + ext[1], r.edges[:1])
    assert not clear(ax - 0.1 * ext[0], ay - 0.1 * ext[1], bx, by, r.edges[:1])
