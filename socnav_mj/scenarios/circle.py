"""Circle crossing (CrowdNav): humans start near a circle of radius R and head for the antipode."""

from __future__ import annotations

import math

import numpy as np

from socnav_mj.config import ScenarioConfig
from socnav_mj.obstacles import always_free
from socnav_mj.scenarios.base import (
    Free,
    Scenario,
    assemble,
    draw_attributes,
    placement_args,
    placement_error,
    robot_endpoints,
    too_close,
)
from socnav_mj.scenarios.placement import circle_placement, obstacle_args


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Each start = R(cos t, sin t) + U(-0.5, 0.5) * v_pref per axis; goal = -start.

    A start is rejected when closer than r_h + r_other + clearance to any earlier
    agent's start or goal, the robot's included, or when it or its goal lies within
    r_h + clearance of an obstacle (SPEC section 2). Open scenes and ``clearance_check``'s
    obstacles are placed by one compiled call (socnav_mj.scenarios.placement): the same
    draws, floats and generator state as the loop below, which serves any other ``free``
    (tests/test_scenarios.py).
    """
    n = cfg.n_humans
    obstacles = obstacle_args(free)
    if obstacles is not None:
        failed, starts, radii, v_pref = circle_placement(
            rng, n, float(cfg.circle_radius), placement_args(cfg), *obstacles
        )
        if failed >= 0:
            raise placement_error(cfg, failed)
        return assemble(rng, cfg, starts, -starts, radii, v_pref)
    robot_start, robot_goal = robot_endpoints(cfg)
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    # Points already taken (starts and goals of placed agents) and their owners' radii.
    taken, taken_r = np.zeros((2 * n + 2, 2)), np.zeros(2 * n + 2)
    taken[0], taken[1] = robot_start, robot_goal
    taken_r[:2] = cfg.robot_radius
    for i in range(n):
        radii[i], v_pref[i] = draw_attributes(rng, cfg)
        m = 2 * i + 2  # points taken so far
        min_dist = radii[i] + taken_r[:m] + cfg.clearance
        speed = float(v_pref[i])
        for _ in range(cfg.max_tries):
            # the angle's draw, then the noise's: one stream, one call. Python floats:
            # the same IEEE products and sums, libm's cos and sin (numpy's float64 ones)
            u0, u1, u2 = rng.random(3).tolist()
            angle = u0 * 2.0 * math.pi
            p = np.array(
                [
                    cfg.circle_radius * math.cos(angle) + (u1 - 0.5) * speed,
                    cfg.circle_radius * math.sin(angle) + (u2 - 0.5) * speed,
                ]
            )
            if not too_close(p, taken[:m], min_dist) and free(p, radii[i]) and free(-p, radii[i]):
                break
        else:
            raise placement_error(cfg, i)
        starts[i], goals[i] = p, -p
        taken[m], taken[m + 1] = p, -p
        taken_r[m : m + 2] = radii[i]
    return assemble(rng, cfg, starts, goals, radii, v_pref)
