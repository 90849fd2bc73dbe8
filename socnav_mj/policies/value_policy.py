"""A trained value network plus its planner, as a Policy for evaluation and recording."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from socnav_mj.policies.checkpoint import load_model, model_name
from socnav_mj.policies.planner import Decision, Planner
from socnav_mj.robot import command
from socnav_mj.types import CollisionTest, Kinematics


class ValuePolicy:
    """Greedy one-step-lookahead policy. Needs the env's human prediction ("query env")."""

    needs_prediction = True

    def __init__(self, net: torch.nn.Module, planner: Planner, *, name: str | None = None) -> None:
        self.net, self.planner = net, planner
        self.name = name or net.kind
        self.last: Decision | None = None

    def reset(self) -> None:
        self.last = None

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        """Nothing to do: obstacles reach the network through the observation."""

    def set_collision_test(self, test: CollisionTest) -> None:
        """The env's collision test: the lookahead scores actions by the env's own rule."""
        self.planner.collision_test = CollisionTest(test)

    def set_time_step(self, dt: float) -> None:
        """The env's control step: the lookahead moves the robot and discounts over it, as
        the env's humans are predicted over it (CrowdNav's ``policy.time_step``)."""
        self.planner.dt = float(dt)

    @property
    def kinematics(self) -> Kinematics:
        return self.planner.kinematics

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        self.last = self.planner.decide(obs, prediction)
        self._slots = np.flatnonzero(obs["humans_mask"] > 0.5), len(obs["humans_mask"])
        if self.planner.kinematics == Kinematics.UNICYCLE:  # (v, omega) of the same action
            robot = obs["robot"]
            return command(
                self.last.index, float(robot[7]), float(robot[8]), Kinematics.UNICYCLE,
                self.planner.dt,
            )  # fmt: skip
        return self.last.action

    def last_extras(self) -> dict[str, Any]:
        if self.last is None:
            return {}
        out: dict[str, Any] = {"values": self.last.values, "action_index": self.last.index}
        if self.last.attention is not None:  # per human slot: hidden and absent ones get 0
            slots, n = self._slots
            full = np.zeros(n, dtype=self.last.attention.dtype)
            full[slots] = self.last.attention[: len(slots)]
            out["attention"] = full
        return out


def load_value_policy(
    path: str, *, name: str | None = None, goal_horizon: float | None = None
) -> ValuePolicy:
    """ValuePolicy from a model file or run directory (picklable factory for eval workers).

    ``goal_horizon`` overrides the planner's (see socnav_mj.policies.planner); the
    policy's name then says so (``-gh8``), so tables and video names tell the two apart.
    """
    torch.set_num_threads(1)
    net, meta = load_model(path)
    settings = dict(meta.get("planner", {}))
    label = name or model_name(meta, net.kind)
    if goal_horizon is not None:
        settings["goal_horizon"] = goal_horizon
        label = f"{label}-gh{goal_horizon:g}"
    planner = Planner(net, **settings)
    return ValuePolicy(net, planner, name=label)
