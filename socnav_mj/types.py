"""Closed sets shared by every layer: human models and episode outcomes."""

from __future__ import annotations

from enum import IntEnum, StrEnum


class HumanModel(IntEnum):
    """Which crowd model drives a human; stored per human as a small int array."""

    ORCA = 0
    SOCIAL_FORCE = 1


class CrowdMix(StrEnum):
    """The ``human_model`` option of an environment."""

    ORCA = "orca"
    SOCIAL_FORCE = "sf"
    DIVERSE = "diverse"


class Crossing(StrEnum):
    """Scenario layout (SPEC section 2)."""

    CIRCLE = "circle"
    SQUARE = "square"
    FLOW = "flow"


class Outcome(StrEnum):
    """How an episode ended; priority collision > success > timeout (SPEC section 4)."""

    SUCCESS = "success"
    COLLISION = "collision"
    TIMEOUT = "timeout"
