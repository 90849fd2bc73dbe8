"""Square crossing (CrowdNav): humans cross a w x w square from one side to the other."""

from __future__ import annotations

import numpy as np

from socnav_mj.config import ScenarioConfig
from socnav_mj.obstacles import always_free
from socnav_mj.scenarios.base import (
    Free,
    Scenario,
    assemble,
    place_start_goal_pairs,
    placement_args,
    placement_error,
)
from socnav_mj.scenarios.placement import NO_REGIONS, obstacle_args, pairs_placement


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Side s = +-1; start x = U(0,1)(w/2)s, y = U(-1/2,1/2)w; goal on the other side.

    Starts keep r_h + r_other + clearance from earlier starts (robot's included),
    goals from earlier goals, both r_h + clearance from obstacles (SPEC section 2). Open
    scenes and ``clearance_check``'s obstacles are placed by one compiled call
    (socnav_mj.scenarios.placement), any other ``free`` by ``place_start_goal_pairs``:
    the same draws, floats and generator state (tests/test_scenarios.py).
    """
    w = cfg.square_width
    obstacles = obstacle_args(free)
    if obstacles is not None:
        failed, starts, goals, radii, v_pref = pairs_placement(
            rng, cfg.n_humans, float(w), NO_REGIONS, placement_args(cfg), *obstacles
        )
        if failed >= 0:
            raise placement_error(cfg, failed)
        return assemble(rng, cfg, starts, goals, radii, v_pref)

    def endpoints(rng: np.random.Generator):
        side = 1.0 if rng.random() > 0.5 else -1.0

        def on(sign: float):
            def draw() -> np.ndarray:
                u0, u1 = rng.random(2).tolist()  # the two rng.random() calls, in one
                return np.array([u0 * w * 0.5 * sign, (u1 - 0.5) * w])

            return draw

        return on(side), on(-side)

    return place_start_goal_pairs(rng, cfg, free, endpoints)
