"""The crowd of one episode: who follows which model, where they go, who has arrived.

``Crowd.setpoints`` is a pure function of a snapshot and the crowd's
per-episode attributes; it never touches MuJoCo. The only state that evolves
is the sticky ``reached`` mask, updated by ``mark_arrivals`` after a step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from socnav_mj.config import AGENT_RADIUS, CrowdConfig
from socnav_mj.crowd.orca import (
    OrcaSolver,
    orca_rows,
)
from socnav_mj.crowd.routes import Routes
from socnav_mj.crowd.social_force import social_force_setpoints
from socnav_mj.jit import kernel
from socnav_mj.obstacles import Obstacle, ObstacleSet, rvo_polygons
from socnav_mj.scenarios import Scenario
from socnav_mj.types import HumanModel

_ORCA, _SOCIAL_FORCE = int(HumanModel.ORCA), int(HumanModel.SOCIAL_FORCE)
_NO_HUMANS = np.zeros(0, dtype=np.int64)
_NO_HUMANS.setflags(write=False)


@kernel
def mark_arrivals(
    human_pos: np.ndarray, goals: np.ndarray, radii: np.ndarray, reached: np.ndarray
) -> None:
    """Set ``reached`` (N,) where a human's centre (N, 2) is within its radius of its goal:
    libm's hypot, as numpy's (socnav_mj.jit; the single env's per-step call)."""
    for i in range(len(radii)):
        if math.hypot(human_pos[i, 0] - goals[i, 0], human_pos[i, 1] - goals[i, 1]) < radii[i]:
            reached[i] = True


@kernel
def mark_world_arrivals(
    human_pos: np.ndarray,
    goals: np.ndarray,
    radii: np.ndarray,
    present: np.ndarray,
    worlds: np.ndarray,
    reached: np.ndarray,
) -> None:
    """``mark_arrivals`` of many worlds (B, n_max, ...; the crowd batch's call): present
    humans of the flagged worlds (B,) only."""
    for k in range(len(worlds)):
        if not worlds[k]:
            continue
        for i in range(radii.shape[1]):
            if present[k, i]:
                dx = human_pos[k, i, 0] - goals[k, i, 0]
                if math.hypot(dx, human_pos[k, i, 1] - goals[k, i, 1]) < radii[k, i]:
                    reached[k, i] = True


@dataclass(frozen=True)
class CrowdSnapshot:
    """One instant of the world as the crowd sees it. Humans (N, 2), robot (2,); m, m/s."""

    human_pos: np.ndarray
    human_vel: np.ndarray
    robot_pos: np.ndarray
    robot_vel: np.ndarray


class Crowd:
    """Human setpoints for a whole crowd from one snapshot (SPEC section 3)."""

    def __init__(
        self,
        cfg: CrowdConfig,
        dt: float,
        obstacles: Sequence[Obstacle] = (),
        routes: Routes | None = None,
    ) -> None:
        """``routes``: the layout's waypoints when another crowd of it has built them."""
        self.cfg = cfg
        self.dt = dt
        self.obstacles = ObstacleSet(obstacles)
        self.orca = OrcaSolver(cfg.orca, dt)
        self.orca.set_obstacles(rvo_polygons(self.obstacles.obstacles))
        if routes is None and cfg.routes and obstacles:
            routes = Routes(self.obstacles.obstacles)
        self.routes = routes if cfg.routes and obstacles else None
        self.start(None)

    def start(self, scenario: Scenario | None) -> None:
        """Take the humans of a new episode; None empties the crowd."""
        if scenario is None:
            self.n = 0
            self.goals = np.zeros((0, 2))
            self.radii = self.v_pref = np.zeros(0)
            self.models = np.zeros(0, dtype=np.int8)
            self.robot_goal, self.robot_radius, self.robot_v_pref = np.zeros(2), AGENT_RADIUS, 1.0
        else:
            self.n = scenario.n_humans
            self.goals = scenario.human_goals.copy()
            self.radii = scenario.human_radii.copy()
            self.v_pref = scenario.human_v_pref.copy()
            self.models = scenario.human_models.copy()
            self.robot_goal = scenario.robot_goal.copy()
            self.robot_radius, self.robot_v_pref = scenario.robot_radius, scenario.robot_v_pref
        self.reached = np.zeros(self.n, dtype=bool)
        if self.routes is not None:  # each waypoint's way to each human's goal
            self.route_lengths = self.routes.goal_distances(self.goals)
        models = self.models.tolist()  # a list's scan beats two flatnonzero calls
        self._all_orca = _SOCIAL_FORCE not in models
        if self._all_orca:
            self.orca_idx, self.sf_idx = np.arange(self.n), _NO_HUMANS
        else:
            self.orca_idx = np.flatnonzero(self.models == _ORCA)
            self.sf_idx = np.flatnonzero(self.models == _SOCIAL_FORCE)
        # the ORCA humans' goals and preferred speeds, for orca_rows (gathered once)
        speeds = np.ones(self.n) if self.cfg.orca.unit_pref_speed else self.v_pref
        self._orca_goals, self._orca_speeds = self.goals[self.orca_idx], speeds[self.orca_idx]
        # Agents seen by both models: the humans, then the robot when it is visible.
        visible = self.cfg.robot_visible
        if visible:
            self._radii = np.concatenate((self.radii, (self.robot_radius,)))
            self._v_pref = np.concatenate((self.v_pref, (self.robot_v_pref,)))
            self._goals = np.concatenate((self.goals, self.robot_goal[None]))
        else:
            self._radii, self._v_pref, self._goals = self.radii, self.v_pref, self.goals
        # the world rows (socnav_mj.world.state) of the agents seen: humans, then the robot
        self._world_rows = np.arange(1, self.n + 1 + visible) % (self.n + 1)
        self._seen_reached = np.zeros(self.n + visible, dtype=bool)
        if len(self.orca_idx):
            solved = np.zeros(len(self._radii), dtype=bool)
            solved[self.orca_idx] = True
            self.orca.configure(self._radii, self._v_pref, solved=solved)

    def setpoints(self, snap: CrowdSnapshot) -> np.ndarray:
        """Velocity setpoints (N, 2) in m/s for every human, from one snapshot."""
        if self.n == 0:
            return np.zeros((0, 2))
        pos = np.vstack([snap.robot_pos, snap.human_pos])  # the world's layout: robot first
        vel = np.vstack([snap.robot_vel, snap.human_vel])
        return self.world_setpoints(pos, vel)

    def world_setpoints(self, agent_pos: np.ndarray, agent_vel: np.ndarray) -> np.ndarray:
        """``setpoints`` from a world's agent arrays (n_agents, 2), row 0 the robot and
        rows 1..N the humans (socnav_mj.world.state's layout): the env's per-step call,
        without a snapshot's copies."""
        n = self.n
        if n == 0:
            return np.zeros((0, 2))
        orca_goals, goals = self._orca_goals, self._goals
        if self.routes is not None:  # steering targets instead of goals hidden by walls
            steer = self.routes.steer(
                agent_pos[1 : n + 1], self.goals, self.route_lengths, ~self.reached
            )
            orca_goals = steer[self.orca_idx]
            goals = np.concatenate((steer, self._goals[n:]))  # the robot's, when seen, stays
        if self._all_orca:
            return self._stand(self._orca_solve(agent_pos, agent_vel, orca_goals)[:n])
        out = np.zeros((n, 2))
        if len(self.orca_idx):
            out[self.orca_idx] = self._orca_solve(agent_pos, agent_vel, orca_goals)[self.orca_idx]
        if len(self.sf_idx):
            # every agent the humans see (K, 2): the humans, then the robot when visible
            pos, vel = agent_pos[self._world_rows], agent_vel[self._world_rows]
            out[self.sf_idx] = self.social_force(pos, vel, goals)
        return self._stand(out)

    def _orca_solve(
        self, agent_pos: np.ndarray, agent_vel: np.ndarray, goals: np.ndarray
    ) -> np.ndarray:
        """RVO2's new velocities (K, 2) of every agent seen, from rows built in one compiled
        call (orca_rows: every agent prefers its velocity, ORCA humans their ``goals``)."""
        rows, finite = orca_rows(
            agent_pos, agent_vel, self._world_rows, self.orca_idx, goals,
            self._orca_speeds, self.cfg.orca.slowdown_distance,
        )  # fmt: skip
        if not finite:
            raise ValueError("ORCA input contains NaN or inf")
        return self.orca.solve_array(rows)

    def _stand(self, out: np.ndarray) -> np.ndarray:
        """Zero the setpoints (N, 2) of the humans who have arrived."""
        if True in self.reached.tolist():  # 10x cheaper than .any() on a few humans
            out[self.reached] = 0.0
        return out

    def social_force(
        self, pos: np.ndarray, vel: np.ndarray, goals: np.ndarray | None = None
    ) -> np.ndarray:
        """Setpoints (S, 2) of the Social Force humans from ``world_setpoints``' arrays;
        ``goals`` of every agent seen (default: their own)."""
        reached = self.reached
        if self.cfg.robot_visible:  # the robot, seen last, never stands
            reached = self._seen_reached
            reached[: self.n] = self.reached
        walls = self.obstacles.nearest(pos[self.sf_idx]) if len(self.obstacles) else None
        return social_force_setpoints(
            self.sf_idx,
            pos,
            vel,
            self._radii,
            self._goals if goals is None else goals,
            self._v_pref,
            reached,
            self.dt,
            self.cfg.social_force,
            obstacle_nearest=walls,
        )

    def mark_arrivals(self, human_pos: np.ndarray) -> None:
        """Humans whose centre is within their own radius of their goal stand from now on."""
        if self.n:
            mark_arrivals(human_pos, self.goals, self.radii, self.reached)

    def standing(self) -> np.ndarray:
        """(N,) bool copy of the humans that have arrived and stand still."""
        return self.reached.copy()
