"""Every ``gymnasium.register`` call: one versioned id per named environment.

Each id has a vector entry point too: ``gymnasium.make_vec(id, num_envs=N)`` builds one
``socnav_mj.vector.SocNavVectorEnv`` (N worlds in one MuJoCo model).
"""

from __future__ import annotations

import gymnasium as gym

from socnav_mj.presets import ENVIRONMENTS

NAMESPACE = "socnav_mj"


def env_id(name: str) -> str:
    """The gymnasium id of a named environment: ``env_id("DenseSquare")`` is
    ``"socnav_mj/DenseSquare-v0"``."""
    return f"{NAMESPACE}/{name}-v0"


def register_all() -> None:
    """Register every named environment (idempotent; importing socnav_mj calls it). The
    env checker is off: tests/test_env.py runs gymnasium's own checker on every id."""
    for name in ENVIRONMENTS:
        if env_id(name) not in gym.registry:
            gym.register(
                id=env_id(name),
                entry_point="socnav_mj.env:SocNavEnv",
                vector_entry_point="socnav_mj.vector:SocNavVectorEnv",
                kwargs={"env_name": name},
                disable_env_checker=True,
            )
