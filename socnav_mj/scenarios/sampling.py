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
from socnav_mj.obstacles import Obstacle
from socnav_mj.scenarios import circle, flow, square
from socnav_mj.scenarios.base import Free, Scenario, robot_endpoints, too_close
from socnav_mj.scenarios.placement import clearance_check
from socnav_mj.types import Crossing, StandingPlace

STANDING_PATH_SPAN = (0.25, 0.75)
"""Where along the robot's start->goal line a ``path`` standing human stands (fractions)."""
STANDING_PATH_HALF_WIDTH = 1.5
"""m: how far to either side of that line it may stand (uniform), so the robot meets it
head-on or passes it close by."""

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
            return _standing(rng, cfg, sampler(rng, cfg, free), free)
        except ScenarioError:
            continue
    return _standing(rng, cfg, sampler(rng, cfg, free), free)


def _standing(
    rng: np.random.Generator, cfg: ScenarioConfig, scenario: Scenario, free: Free
) -> Scenario:
    """Make each human, with probability ``standing_share``, stand the whole episode (its
    goal is where it starts): at its own start, or moved near the robot's path
    (``standing_place``). Nothing is drawn when the share is 0."""
    if cfg.standing_share <= 0 or scenario.n_humans == 0:
        return scenario
    stand = rng.random(scenario.n_humans) < cfg.standing_share
    starts = scenario.human_starts.copy()
    if cfg.standing_place == StandingPlace.PATH:
        for i in np.flatnonzero(stand):
            starts[i] = _near_path(rng, cfg, scenario, starts, stand, int(i), free)
    goals = scenario.human_goals.copy()
    goals[stand] = starts[stand]
    return replace(scenario, human_starts=starts, human_goals=goals)


def _near_path(
    rng: np.random.Generator,
    cfg: ScenarioConfig,
    scenario: Scenario,
    starts: np.ndarray,
    stand: np.ndarray,
    i: int,
    free: Free,
) -> np.ndarray:
    """A free point near the robot's start->goal line for standing human ``i``: clear by
    the radii sum + clearance of the robot's start and goal, of every other human's start
    (as placed so far) and of the moving humans' goals. Its own start if none is found in
    ``max_tries`` draws."""
    a, b = scenario.robot_start, scenario.robot_goal
    length = float(np.hypot(*(b - a)))
    if length == 0.0:
        return starts[i]
    along = (b - a) / length
    across = np.array([-along[1], along[0]])
    r = scenario.human_radii
    others = np.arange(scenario.n_humans) != i
    moving = others & ~stand
    points = np.vstack([a, b, starts[others], scenario.human_goals[moving]])
    owners = np.concatenate([[scenario.robot_radius] * 2, r[others], r[moving]])
    min_dist = r[i] + owners + cfg.clearance
    for _ in range(cfg.max_tries):
        u = rng.uniform(*STANDING_PATH_SPAN)
        v = rng.uniform(-STANDING_PATH_HALF_WIDTH, STANDING_PATH_HALF_WIDTH)
        p = a + u * length * along + v * across
        if not too_close(p, points, min_dist) and free(p, r[i]):
            return p
    return starts[i]
