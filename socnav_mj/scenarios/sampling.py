"""The dispatcher over crossing types: one ``sample`` for every layout.

It sits above ``base`` and the per-layout samplers (which import ``base``), so the
package has no import cycle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from socnav_mj.config import ScenarioConfig
from socnav_mj.errors import ScenarioError
from socnav_mj.obstacles import Obstacle, clearance_check
from socnav_mj.scenarios import circle, flow, square
from socnav_mj.scenarios.base import Scenario, robot_endpoints
from socnav_mj.types import Crossing

SAMPLERS = {
    Crossing.CIRCLE: circle.sample,
    Crossing.SQUARE: square.sample,
    Crossing.FLOW: flow.sample,
}


def sample(
    rng: np.random.Generator, cfg: ScenarioConfig, obstacles: Sequence[Obstacle] = ()
) -> Scenario:
    """Sample a scenario of the configured crossing type. Raises ScenarioError if it cannot fit.

    With ``obstacles``, no start or goal lies inside or within radius + clearance of one
    (open scenes draw exactly the same numbers as without the argument).
    """
    cfg.validate()
    free = clearance_check(obstacles, cfg.clearance)
    start, goal = robot_endpoints(cfg)
    for what, p in (("start", start), ("goal", goal)):
        if not free(p, cfg.robot_radius):
            raise ScenarioError(
                f"an obstacle covers (or is within {cfg.clearance} m of) the "
                f"robot's {what} at {p.tolist()}: move the obstacle or the {what}"
            )
    sampler = SAMPLERS[cfg.crossing]
    # Sequential placement can paint itself into a corner (dense circles): start the
    # whole scene over, a bounded number of times, drawing on from the same generator.
    for _ in range(cfg.max_restarts - 1):
        try:
            return _standing(rng, cfg, sampler(rng, cfg, free))
        except ScenarioError:
            continue
    return _standing(rng, cfg, sampler(rng, cfg, free))


def _standing(rng: np.random.Generator, cfg: ScenarioConfig, scenario: Scenario) -> Scenario:
    """Give each human with probability ``standing_share`` its start as its goal (it then
    stands from the first step). Nothing is drawn when the share is 0."""
    if cfg.standing_share <= 0 or scenario.n_humans == 0:
        return scenario
    stand = rng.random(scenario.n_humans) < cfg.standing_share
    goals = scenario.human_goals.copy()
    goals[stand] = scenario.human_starts[stand]
    return replace(scenario, human_goals=goals)
