"""One-step lookahead over the 81 actions in one batched forward pass (SPEC section 5).

For every action a: value(a) = r(s, a) + gamma^(dt v_pref) V(s'_a), where the
humans' next states are predicted once per decision (they react to the robot's
current state, not to the action): by the crowd models themselves ("query env",
``env.predict_humans()``, as CrowdNav) or at constant velocity. r is the env's
own reward function (socnav_mj.reward) on the predicted straight-line motion; its
collision and distance test follows the env's ``collision_test``: the robot's and the
humans' predicted motion (``contact``, default), or CrowdNav's, whose env scores an action
against the humans' *current* velocities (``crowdnav``; CrowdNav's planner takes that
reward from the env's ``onestep_lookahead``; at constant velocity its planner scores the
step's end distances only, and so does ours under ``crowdnav``). ``human_order`` is the
order an LSTM-RL sees the next humans in (socnav_mj.types.HumanOrder; CrowdNav-trained
LSTM-RL weights get CrowdNav's). The planner holds a network, never the env.

``goal_horizon`` (off by default, i.e. CrowdNav's planner) is our extension for
goals farther than the training episodes ever were: the networks see a waypoint
``goal_horizon`` metres along the line to the goal instead of the goal itself, so
the goal-distance feature stays inside its trained range (docs/differences.md;
the frame's axis still points at the real goal and the reward uses the real goal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from socnav_mj import events
from socnav_mj.config import RewardConfig
from socnav_mj.policies.features import rotate
from socnav_mj.reward import reward
from socnav_mj.robot import N_ACTIONS, Kinematics, action_velocities
from socnav_mj.types import CollisionTest, HumanOrder, Prediction


@dataclass(frozen=True)
class Decision:
    """Chosen action (2,) m/s, its index, all 81 lookahead values and, for SARL, the
    attention weights (N,) of the chosen action's next state."""

    action: np.ndarray
    index: int
    values: np.ndarray
    attention: np.ndarray | None


def present(obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(robot (9,), humans (N, 5)) in float64, padding dropped. Obstacles, when the scene
    has them, come last as static entries (their nearest points, with the wall's contact
    margin as radius): the networks
    see them as standing humans, and the lookahead's collision test covers them."""
    mask = obs["humans_mask"] > 0.5
    humans = obs["humans"][mask]
    if "obstacles" in obs:
        humans = np.concatenate([humans, obs["obstacles"][obs["obstacles_mask"] > 0.5]])
    return obs["robot"].astype(np.float64), humans.astype(np.float64)


FAR = 1e3
"""m: where the planner puts the one masked row it feeds a network when no human is
perceived (SARL and LSTM-RL ignore it; CADRL rates the robot against it)."""


class Planner:
    """Batched one-step lookahead with a value network."""

    def __init__(
        self,
        net: torch.nn.Module,
        *,
        dt: float = 0.25,
        gamma: float = 0.9,
        kinematics: Kinematics = Kinematics.HOLONOMIC,
        prediction: Prediction = Prediction.QUERY,
        reward_cfg: RewardConfig | None = None,
        goal_horizon: float | None = None,
        collision_test: CollisionTest = CollisionTest.CONTACT,
        human_order: HumanOrder = HumanOrder.DISTANCE,
    ) -> None:
        if goal_horizon is not None and not goal_horizon > 0:
            raise ValueError(f"goal_horizon must be > 0 metres (or None), got {goal_horizon}")
        self.net = net
        first = next(net.parameters(), None)  # move the net before making a planner
        self.device = first.device if first is not None else torch.device("cpu")
        self.dt = dt
        self.gamma = gamma
        self.kinematics = Kinematics(kinematics)
        self.prediction = Prediction(prediction)
        self.reward_cfg = reward_cfg or RewardConfig()
        self.goal_horizon = goal_horizon
        self.collision_test = CollisionTest(collision_test)
        self.human_order = HumanOrder(human_order)
        self._velocities: dict[tuple[float, float], np.ndarray] = {}

    def actions(self, v_pref: float, theta: float) -> np.ndarray:
        """The (81, 2) world-frame velocities the planner chooses among."""
        if self.kinematics == Kinematics.UNICYCLE:
            return action_velocities(v_pref, theta, self.kinematics)
        key = (v_pref, 0.0)
        if key not in self._velocities:
            self._velocities[key] = action_velocities(v_pref)
        return self._velocities[key]

    def predict_humans(self, humans: np.ndarray, predicted: dict | None) -> np.ndarray:
        """Next human states (N, 5): the crowd's own prediction, or constant velocity."""
        nxt = humans.copy()
        if self.prediction == Prediction.QUERY and predicted is not None:
            sel = predicted["mask"] > 0.5  # the observed humans, in order; obstacles stay put
            n = int(sel.sum())
            nxt[:n, 0:2] = predicted["positions"][sel]
            nxt[:n, 2:4] = predicted["velocities"][sel]
        else:
            nxt[:, 0:2] = humans[:, 0:2] + humans[:, 2:4] * self.dt
        return nxt

    def waypoint(self, robot: np.ndarray) -> np.ndarray:
        """The robot state with its goal pulled to at most ``goal_horizon`` metres away."""
        to_goal = robot[5:7] - robot[0:2]
        dist = float(np.hypot(*to_goal))
        if self.goal_horizon is None or dist <= self.goal_horizon:
            return robot
        out = robot.copy()
        out[5:7] = robot[0:2] + to_goal * (self.goal_horizon / dist)
        return out

    def evaluate(
        self, obs: dict[str, np.ndarray], predicted: dict | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Lookahead values (81,) of every action and SARL attention (81, N) if any."""
        robot, humans = present(obs)
        v_pref, theta = float(robot[7]), float(robot[8])
        vel = self.actions(v_pref, theta)
        nxt_pos = robot[0:2] + vel * self.dt
        h_next = self.predict_humans(humans, predicted)
        # immediate reward of each action on straight-line motion
        if len(humans):
            rel0 = humans[None, :, 0:2] - robot[None, None, 0:2]
            rel_end = h_next[None, :, 0:2] - nxt_pos[:, None, :]
            if self.collision_test != CollisionTest.CROWDNAV:
                d = events.closest_approach(np.broadcast_to(rel0, rel_end.shape), rel_end)
            elif self.prediction == Prediction.QUERY:  # the env's: current velocities vs a
                rel1 = rel0 + (humans[None, :, 2:4] - vel[:, None, :]) * self.dt
                d = events.closest_approach(np.broadcast_to(rel0, rel1.shape), rel1)
            else:  # CrowdNav's own compute_reward: distances at the step's end only
                d = np.hypot(rel_end[..., 0], rel_end[..., 1])
            d_min = (d - humans[None, :, 4] - robot[4]).min(axis=1)
        else:
            d_min = np.full(N_ACTIONS, np.inf)
        goal_dist = np.hypot(*(nxt_pos - robot[5:7]).T)
        progress = (
            float(np.hypot(*(robot[0:2] - robot[5:7]))) - goal_dist
            if self.reward_cfg.goal_progress
            else 0.0
        )
        r, _ = reward(
            d_min < 0.0, goal_dist < robot[4], d_min, self.dt, self.reward_cfg, progress=progress
        )
        # value of each next state, all 81 in one forward pass
        nxt_robot = np.repeat(self.waypoint(robot)[None], N_ACTIONS, axis=0)
        nxt_robot[:, 0:2], nxt_robot[:, 2:4] = nxt_pos, vel
        if self.kinematics == Kinematics.UNICYCLE:
            nxt_robot[:, 8] = np.where(
                np.hypot(*vel.T) > 0, np.arctan2(vel[:, 1], vel[:, 0]), theta
            )
        if self.human_order == HumanOrder.CROWDNAV:
            v, attention = self._values_in_crowdnav_order(nxt_robot, robot, humans, h_next)
        else:
            v, attention = self._values(nxt_robot, h_next)
        values = r + self.gamma ** (self.dt * v_pref) * v
        return values, attention

    def _values_in_crowdnav_order(
        self, robots: np.ndarray, robot: np.ndarray, humans: np.ndarray, h_next: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``_values`` with the next humans in CrowdNav's lookahead order (HumanOrder):
        the env's with query prediction, the current far-to-near one at constant velocity
        (Python's stable reverse sort, as CrowdNav's ``sorted(..., reverse=True)``)."""
        if self.prediction == Prediction.QUERY or len(humans) < 2:
            return self._values(robots, h_next, keep_order=True)
        dist = np.hypot(*(humans[:, 0:2] - robot[0:2]).T).tolist()
        order = sorted(range(len(humans)), key=lambda i: dist[i], reverse=True)
        v, attention = self._values(robots, h_next[order], keep_order=True)
        if attention is not None:  # back to the humans' own order
            attention = attention[:, np.argsort(order)]
        return v, attention

    def _values(
        self, robots: np.ndarray, humans: np.ndarray, *, keep_order: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """V of B robot states (B, 9) that share one crowd (N, 5), in one forward pass, and
        the network's attention (B, N) if it has one."""
        rb = torch.as_tensor(robots, dtype=torch.float32)
        present = len(humans) > 0
        if not present:  # nobody perceived: one absent row, far away (the nets mask it)
            humans = np.array([[robots[0, 0] + FAR, robots[0, 1], 0.0, 0.0, 0.3]])
        hb = torch.as_tensor(humans, dtype=torch.float32)[None].expand(len(rb), -1, -1)
        mask = torch.full(hb.shape[:2], present, dtype=torch.bool)
        with torch.inference_mode():
            x = rotate(rb, hb, holonomic=self.kinematics == Kinematics.HOLONOMIC)
            if self.device.type != "cpu":
                x, mask = x.to(self.device), mask.to(self.device)
            v, w = self.net.evaluate(x, mask, keep_order=keep_order)
            return v.double().cpu().numpy(), None if w is None else w.cpu().numpy()

    def state_value(self, obs: dict[str, np.ndarray]) -> float:
        """V(s) of the observed state itself (no lookahead), as the network rates it."""
        robot, humans = present(obs)
        return float(self._values(robot[None], humans)[0][0])

    def decide(self, obs: dict[str, np.ndarray], predicted: dict | None = None) -> Decision:
        """The greedy action of the lookahead (exploration: socnav_mj.learning.exploration)."""
        robot = obs["robot"]
        values, attention = self.evaluate(obs, predicted)
        index = int(np.argmax(values))
        vel = self.actions(float(robot[7]), float(robot[8]))[index]
        att = None if attention is None else attention[index]
        return Decision(vel.copy(), index, values, att)
