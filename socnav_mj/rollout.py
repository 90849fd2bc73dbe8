"""The Policy protocol and the one episode loop every caller uses.

Evaluation and recording (``socnav_mj.recording.run_episode``), the trainer's imitation
and exploration episodes and its validation all run ``run_episode``: reset with a seed
(or a given scenario), hand the scene's obstacles (and, to a policy that has them, the
env's collision test through ``set_collision_test`` and its control step through
``set_time_step``, as CrowdNav sets every policy's time step from its env's) to the
policy, then act until the episode terminates or is truncated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from socnav_mj.errors import ConfigError
from socnav_mj.obstacles import rvo_polygons
from socnav_mj.scenarios import Scenario
from socnav_mj.types import Kinematics


class Policy(Protocol):
    """Maps an observation (see ``socnav_mj.observation``) to a world-frame velocity (2,)."""

    name: str
    needs_prediction: bool
    """True if ``act`` wants the env's ``predict_humans()`` as its second argument."""
    kinematics: Kinematics
    """The actions ``act`` returns: world-frame (vx, vy) or unicycle (v, omega); the env's
    ``robot.kinematics`` must be the same."""

    def reset(self) -> None:
        """Forget anything held from the previous episode."""

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        """The scene's static obstacles (counter-clockwise polygons, grown by the physics'
        wall margin: a robot contact within it is a collision), before an episode in a
        scene that has them; policies that see obstacles in the observation ignore it."""

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        """Velocity command in m/s."""

    def last_extras(self) -> dict[str, Any]:
        """Per-decision data worth recording (planner values, attention); may be empty."""


@dataclass
class Rollout:
    """What one episode gave: rewards (T,), its outcome and end time, and with
    ``keep_observations`` the T decision observations plus the final one."""

    rewards: np.ndarray
    outcome: str
    time: float
    observations: list[dict[str, np.ndarray]] = field(default_factory=list)


def bind_to_env(policy: Policy, base: Any) -> None:
    """Give ``policy`` what it plans with from the env ``base`` (optional hooks): the
    collision test its lookahead scores by and the control step it looks ahead over."""
    follow_collision_test = getattr(policy, "set_collision_test", None)
    if follow_collision_test is not None:
        follow_collision_test(base.cfg.collision_test)
    follow_time_step = getattr(policy, "set_time_step", None)
    if follow_time_step is not None:
        follow_time_step(base.dt)


def run_episode(
    env: Any,
    policy: Policy,
    seed: int | None,
    *,
    scenario: Scenario | None = None,
    keep_observations: bool = False,
    before_step: Callable[[dict[str, Any]], None] | None = None,
) -> Rollout:
    """One episode of ``policy`` in ``env`` (a SocNavEnv, possibly wrapped). ``scenario``
    replaces the env's own draw; ``before_step`` receives each decision's extras (a
    Recorder stores them with the step)."""
    base = env.unwrapped
    if policy.kinematics != base.cfg.robot.kinematics:
        raise ConfigError(
            f"policy {policy.name} drives a {policy.kinematics} robot, the env's robot is "
            f"{base.cfg.robot.kinematics} (set robot.kinematics={policy.kinematics})"
        )
    obs, _ = env.reset(seed=seed, options=None if scenario is None else {"scenario": scenario})
    policy.reset()
    bind_to_env(policy, base)  # first: a new time step may give a policy a new solver
    if base.obstacles:  # grown by the margin within which touching a wall is a collision
        policy.set_obstacles(rvo_polygons(base.obstacles, base.cfg.physics.wall_margin))
    observations, rewards = [], []
    while True:
        if keep_observations:
            observations.append(obs)
        prediction = base.predict_humans() if policy.needs_prediction else None
        action = policy.act(obs, prediction)
        if before_step is not None:
            before_step(policy.last_extras())
        obs, r, terminated, truncated, info = env.step(action)
        rewards.append(r)
        if terminated or truncated:
            if keep_observations:
                observations.append(obs)
            return Rollout(np.asarray(rewards), info["outcome"], info["time"], observations)
