"""The crowds of many worlds, their setpoints computed in one pass (socnav_mj.vector).

Each world keeps its own ``Crowd`` (its humans' goals, models, ORCA simulator), so world k
gets the setpoints ``Crowd.setpoints`` gives it alone: the per-agent arithmetic is the
same elementwise numpy (preferred velocities, arrivals) or the same call (RVO2, Social
Force), only gathered across worlds so that the Python cost is paid once per step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from socnav_mj.config import CrowdConfig
from socnav_mj.crowd.crowd import Crowd, CrowdSnapshot
from socnav_mj.crowd.orca import preferred_velocities
from socnav_mj.obstacles import Obstacle
from socnav_mj.scenarios import Scenario


class CrowdBatch:
    """B crowds over world state arrays (B, n_agents, 2): agent 0 the robot, 1.. humans."""

    def __init__(
        self,
        cfg: CrowdConfig,
        dt: float,
        n_worlds: int,
        n_max: int,
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        self.cfg = cfg
        self.crowds = [Crowd(cfg, dt, obstacles) for _ in range(n_worlds)]
        self.n_max = n_max
        self.reached = np.zeros((n_worlds, n_max), dtype=bool)
        self._goals = np.zeros((n_worlds, n_max, 2))
        self._radii = np.zeros((n_worlds, n_max))
        self._present = np.zeros((n_worlds, n_max), dtype=bool)
        self._layout_stale = True

    def start(self, k: int, scenario: Scenario) -> None:
        """World k's new episode."""
        crowd = self.crowds[k]
        crowd.start(scenario)
        n = crowd.n
        self.reached[k] = False
        crowd.reached = self.reached[k, :n]  # one array: arrivals marked here, read there
        self._goals[k] = 0.0
        self._goals[k, :n] = crowd.goals
        self._radii[k] = 0.0
        self._radii[k, :n] = crowd.radii
        self._present[k] = False
        self._present[k, :n] = True
        self._layout_stale = True

    def _layout(self, n_agents: int) -> None:
        """Rows, in the flattened (B * n_agents) state, of every agent each world's ORCA
        humans see (``Crowd._agents`` order: humans, then the robot when visible)."""
        rows, spans, orca_rows, orca_out = [], [], [], []
        goals, v_pref, start = [], [], 0
        visible = self.cfg.robot_visible
        for k, c in enumerate(self.crowds):
            if not len(c.orca_idx):
                continue
            seen = list(range(k * n_agents + 1, k * n_agents + 1 + c.n))
            if visible:
                seen.append(k * n_agents)
            rows += seen
            spans.append((k, start, start + len(seen)))
            orca_rows.append(start + c.orca_idx)
            orca_out.append(k * self.n_max + c.orca_idx)
            goals.append(c.goals[c.orca_idx])
            v_pref.append(c.v_pref[c.orca_idx])
            start += len(seen)
        self._rows = np.array(rows, dtype=np.int64)
        self._spans = spans
        cat = np.concatenate
        self._orca_rows = cat(orca_rows) if orca_rows else np.zeros(0, dtype=np.int64)
        self._orca_out = cat(orca_out) if orca_out else np.zeros(0, dtype=np.int64)
        self._orca_goals = cat(goals) if goals else np.zeros((0, 2))
        self._orca_v_pref = cat(v_pref) if v_pref else np.zeros(0)
        self._sf_worlds = [k for k, c in enumerate(self.crowds) if len(c.sf_idx)]
        self._layout_stale = False

    def setpoints(self, pos: np.ndarray, vel: np.ndarray, worlds: np.ndarray) -> np.ndarray:
        """Human setpoints (B, n_max, 2) from world states ``pos``, ``vel`` (B, n_agents, 2)
        for the worlds flagged in ``worlds`` (B,) bool; zero elsewhere."""
        b, a = pos.shape[:2]
        if self._layout_stale:
            self._layout(a)
        out = np.zeros((b, self.n_max, 2))
        flat_out = out.reshape(-1, 2)
        if len(self._rows):
            p = pos.reshape(-1, 2)[self._rows]
            v = vel.reshape(-1, 2)[self._rows]
            if not (np.isfinite(p).all() and np.isfinite(v).all()):
                raise ValueError("ORCA input contains NaN or inf")
            pref = v.copy()  # Crowd.orca_preferences, for all worlds at once
            pref[self._orca_rows] = preferred_velocities(
                p[self._orca_rows], self._orca_goals, self._orca_v_pref, self.cfg.orca
            )
            state = np.hstack([p, v, pref]).tolist()
            solved = np.empty((len(self._rows), 2))
            for k, s, e in self._spans:
                if worlds[k]:
                    solved[s:e] = self.crowds[k].orca.solve_rows(state[s:e])
            flat_out[self._orca_out] = solved[self._orca_rows]
        for k in self._sf_worlds:
            if worlds[k]:
                c = self.crowds[k]
                out[k, c.sf_idx] = self._social_force(c, pos[k], vel[k])
        out[self.reached] = 0.0
        out[~worlds] = 0.0
        return out

    def _social_force(self, c: Crowd, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """``Crowd.setpoints``' Social Force part for one world's state (n_agents, 2)."""
        n = c.n
        seen_pos, seen_vel = c._agents(
            CrowdSnapshot(pos[1 : n + 1], vel[1 : n + 1], pos[0], vel[0])
        )
        return c.social_force(seen_pos, seen_vel)

    def mark_arrivals(self, human_pos: np.ndarray, worlds: np.ndarray) -> None:
        """``Crowd.mark_arrivals`` of the flagged worlds; ``human_pos`` (B, n_max, 2)."""
        d = np.hypot(*np.moveaxis(human_pos - self._goals, -1, 0))
        self.reached |= (d < self._radii) & self._present & worlds[:, None]
