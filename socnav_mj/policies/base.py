"""The interface every robot policy offers to the evaluation and recording loops."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Policy(Protocol):
    """Maps an observation (see ``socnav_mj.observation``) to a world-frame velocity (2,)."""

    name: str
    needs_prediction: bool
    """True if ``act`` wants the env's ``predict_humans()`` as its second argument."""

    def reset(self) -> None:
        """Forget anything held from the previous episode."""

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        """Velocity command in m/s."""

    def last_extras(self) -> dict[str, Any]:
        """Per-decision data worth recording (planner values, attention); may be empty."""
