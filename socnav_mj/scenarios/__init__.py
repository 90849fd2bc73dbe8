"""Scenario sampling: pure functions of a ``np.random.Generator`` and a ScenarioConfig."""

from socnav_mj.scenarios.base import Scenario, sample

__all__ = ["Scenario", "sample"]
