"""Square crossing (CrowdNav): humans cross a w x w square from one side to the other."""

from __future__ import annotations

import numpy as np

from socnav_mj.config import ScenarioConfig
from socnav_mj.obstacles import always_free
from socnav_mj.scenarios.base import (
    Free,
    Scenario,
    assemble,
    draw_attributes,
    placement_error,
    robot_endpoints,
    too_close,
)


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Side s = +-1; start x = U(0,1)(w/2)s, y = U(-1/2,1/2)w; goal on the other side.

    Starts keep r_h + r_other + clearance from earlier starts (robot's included),
    goals from earlier goals (SPEC section 2).
    """
    robot_start, robot_goal = robot_endpoints(cfg)
    n, w = cfg.n_humans, cfg.square_width
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    start_pts, goal_pts = [robot_start], [robot_goal]
    owner_r = [cfg.robot_radius]
    for i in range(n):
        radii[i], v_pref[i] = draw_attributes(rng, cfg)
        side = 1.0 if rng.random() > 0.5 else -1.0
        min_dist = radii[i] + np.asarray(owner_r) + cfg.clearance
        for sign, points, out in ((side, start_pts, starts), (-side, goal_pts, goals)):
            for _ in range(cfg.max_tries):
                p = np.array([rng.random() * w * 0.5 * sign, (rng.random() - 0.5) * w])
                if not too_close(p, np.asarray(points), min_dist) and free(p, radii[i]):
                    break
            else:
                raise placement_error(cfg, i)
            out[i] = p
        start_pts.append(starts[i])
        goal_pts.append(goals[i])
        owner_r.append(radii[i])
    return assemble(rng, cfg, starts, goals, radii, v_pref)
