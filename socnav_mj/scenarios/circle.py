"""Circle crossing (CrowdNav): humans start near a circle of radius R and head for the antipode."""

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
    """Each start = R(cos t, sin t) + U(-0.5, 0.5) * v_pref per axis; goal = -start.

    A start is rejected when closer than r_h + r_other + clearance to any earlier
    agent's start or goal, the robot's included (SPEC section 2).
    """
    robot_start, robot_goal = robot_endpoints(cfg)
    n = cfg.n_humans
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    # Points already taken (starts and goals of placed agents) and their owners' radii.
    taken = [robot_start, robot_goal]
    taken_r = [cfg.robot_radius, cfg.robot_radius]
    for i in range(n):
        radii[i], v_pref[i] = draw_attributes(rng, cfg)
        for _ in range(cfg.max_tries):
            angle = rng.random() * 2.0 * np.pi
            noise = (rng.random(2) - 0.5) * v_pref[i]
            p = cfg.circle_radius * np.array([np.cos(angle), np.sin(angle)]) + noise
            if not too_close(
                p, np.asarray(taken), radii[i] + np.asarray(taken_r) + cfg.clearance
            ) and (free is always_free or (free(p, radii[i]) and free(-p, radii[i]))):
                break
        else:
            raise placement_error(cfg, i)
        starts[i], goals[i] = p, -p
        taken += [p, -p]
        taken_r += [radii[i], radii[i]]
    return assemble(rng, cfg, starts, goals, radii, v_pref)
