"""Exploration for training: a policy that, with probability epsilon, takes a uniformly
random action of the planner's action set instead of its own (CrowdNav's explorer for RL,
``train.il_epsilon`` for the ORCA demonstrator). It draws from its own generator exactly as
CrowdNav does: one uniform number per decision while epsilon > 0, then an index on a hit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from socnav_mj.robot import N_ACTIONS, Kinematics, action_velocities, command
from socnav_mj.rollout import Policy
from socnav_mj.types import CollisionTest


class EpsilonRandom:
    """``policy`` with epsilon-random actions of the 81-action set of ``action_set``
    kinematics, given in the policy's own action convention; a Policy itself."""

    def __init__(
        self,
        policy: Policy,
        epsilon: float,
        rng: np.random.Generator,
        action_set: Kinematics = Kinematics.HOLONOMIC,
        dt: float = 0.25,
    ) -> None:
        self.policy, self.epsilon, self.rng = policy, epsilon, rng
        self.action_set = Kinematics(action_set)
        self.kinematics = policy.kinematics
        self.name = f"{policy.name}-eps{epsilon:g}"
        self.needs_prediction = policy.needs_prediction
        self.dt = dt
        self._explored = False

    def reset(self) -> None:
        self.policy.reset()

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        self.policy.set_obstacles(polygons)

    def set_collision_test(self, test: CollisionTest) -> None:
        follow = getattr(self.policy, "set_collision_test", None)  # optional (rollout.py)
        if follow is not None:
            follow(test)

    def set_time_step(self, dt: float) -> None:
        self.dt = dt
        follow = getattr(self.policy, "set_time_step", None)  # optional (rollout.py)
        if follow is not None:
            follow(dt)

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        self._explored = self.epsilon > 0.0 and self.rng.random() < self.epsilon
        if self._explored:
            robot = obs["robot"]
            index = int(self.rng.integers(N_ACTIONS))
            v_pref, theta = float(robot[7]), float(robot[8])
            if self.kinematics == Kinematics.UNICYCLE:  # (v, omega) for a unicycle robot
                return command(index, v_pref, theta, Kinematics.UNICYCLE, self.dt)
            return action_velocities(v_pref, theta, self.action_set)[index].copy()
        return self.policy.act(obs, prediction)

    def last_extras(self) -> dict[str, Any]:
        return {} if self._explored else self.policy.last_extras()
