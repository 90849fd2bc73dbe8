"""Flow crossing (corridors, doorways): humans walk between two end regions, both ways."""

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
    uniform,
)
from socnav_mj.scenarios.placement import obstacle_args, pairs_placement


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Each human flips a coin for its direction (A -> B or B -> A), starts uniformly in
    one region and heads for a uniform point of the other. Starts keep r_h + r_other +
    clearance from earlier starts (robot's included), goals from earlier goals, both
    r_h + clearance from obstacles. Open scenes and ``clearance_check``'s obstacles are
    placed by one compiled call (socnav_mj.scenarios.placement), any other ``free`` by
    ``place_start_goal_pairs``: the same draws, floats and generator state
    (tests/test_scenarios.py)."""
    obstacles = obstacle_args(free)
    if obstacles is not None:
        regions = np.array([cfg.region_a, cfg.region_b], dtype=float)
        failed, starts, goals, radii, v_pref = pairs_placement(
            rng, cfg.n_humans, 0.0, regions, placement_args(cfg), *obstacles
        )
        if failed >= 0:
            raise placement_error(cfg, failed)
        return assemble(rng, cfg, starts, goals, radii, v_pref)

    def endpoints(rng: np.random.Generator):
        a, b = (cfg.region_a, cfg.region_b) if rng.random() < 0.5 else (cfg.region_b, cfg.region_a)

        def inside(region: tuple[float, float, float, float]):
            x0, x1, y0, y1 = region

            def draw() -> np.ndarray:
                ux, uy = rng.random(2).tolist()  # rng.uniform's two draws, in one call
                return np.array([uniform(x0, x1, ux), uniform(y0, y1, uy)])

            return draw

        return inside(a), inside(b)

    return place_start_goal_pairs(rng, cfg, free, endpoints)
