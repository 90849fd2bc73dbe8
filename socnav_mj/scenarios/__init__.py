"""Scenario sampling: pure functions of a ``np.random.Generator`` and a ScenarioConfig."""

from socnav_mj.scenarios.base import Scenario, robot_endpoints
from socnav_mj.scenarios.sampling import sample

__all__ = ["Scenario", "robot_endpoints", "sample"]
