"""Flow crossing (corridors, doorways): humans walk between two end regions, both ways."""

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


def _uniform(rng: np.random.Generator, region: tuple[float, float, float, float]) -> np.ndarray:
    x0, x1, y0, y1 = region
    return np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Each human flips a coin for its direction (A -> B or B -> A), starts uniformly in
    one region and heads for a uniform point of the other. Starts keep r_h + r_other +
    clearance from earlier starts (robot's included), goals from earlier goals."""
    robot_start, robot_goal = robot_endpoints(cfg)
    n = cfg.n_humans
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    start_pts, goal_pts, owner_r = [robot_start], [robot_goal], [cfg.robot_radius]
    for i in range(n):
        radii[i], v_pref[i] = draw_attributes(rng, cfg)
        a, b = (cfg.region_a, cfg.region_b) if rng.random() < 0.5 else (cfg.region_b, cfg.region_a)
        min_dist = radii[i] + np.asarray(owner_r) + cfg.clearance
        for region, points, out in ((a, start_pts, starts), (b, goal_pts, goals)):
            for _ in range(cfg.max_tries):
                p = _uniform(rng, region)
                if not too_close(p, np.asarray(points), min_dist) and free(p, radii[i]):
                    break
            else:
                raise placement_error(cfg, i)
            out[i] = p
        start_pts.append(starts[i])
        goal_pts.append(goals[i])
        owner_r.append(radii[i])
    return assemble(rng, cfg, starts, goals, radii, v_pref)
