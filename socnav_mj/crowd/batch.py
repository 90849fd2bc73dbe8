"""The crowds of many worlds, their setpoints computed in one pass (socnav_mj.vector).

Each world keeps its own ``Crowd`` (its humans' goals, models, ORCA simulator), so world k
gets the setpoints ``Crowd.setpoints`` gives it alone: the per-agent arithmetic is the
same elementwise numpy (preferred velocities, arrivals) or the same call (RVO2, Social
Force), only gathered across worlds so that the Python cost is paid once per step.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain

import numpy as np

from socnav_mj.config import CrowdConfig
from socnav_mj.crowd.crowd import Crowd
from socnav_mj.crowd.orca import preferred_velocities
from socnav_mj.crowd.social_force import (
    desired_directions,
    obstacle_forces,
    source_steps,
    target_forces,
    target_setpoints,
)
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
        self._parts: list[tuple[np.ndarray, ...] | None] = [None] * n_worlds
        self._sf_parts: list[dict[str, np.ndarray] | None] = [None] * n_worlds
        self._restarted: set[int] = set()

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
        self._restarted.add(k)
        self._layout_stale = True

    def _world_layout(self, k: int, n_agents: int) -> tuple[np.ndarray, ...] | None:
        """World k's part of the layout: the flattened-state rows of the agents its ORCA
        humans see (``Crowd.world_setpoints`` order: humans, then the robot when visible), the
        ORCA humans among them, their output rows, goals and preferred speeds."""
        c = self.crowds[k]
        if not len(c.orca_idx):
            return None
        seen = np.arange(k * n_agents + 1, k * n_agents + 1 + c.n)
        if self.cfg.robot_visible:
            seen = np.append(seen, k * n_agents)
        return (
            seen,
            c.orca_idx,
            k * self.n_max + c.orca_idx,
            c.goals[c.orca_idx],
            c.v_pref[c.orca_idx],
        )

    def _layout(self, n_agents: int) -> None:
        """The rows of every world's ORCA agents in the flattened (B * n_agents) state,
        rebuilt after resets from each world's cached part."""
        for k in self._restarted:
            self._parts[k] = self._world_layout(k, n_agents)
            self._sf_parts[k] = self._world_sf_part(k, n_agents)
        self._restarted.clear()
        parts = [(k, p) for k, p in enumerate(self._parts) if p is not None]
        self._spans, start, offsets = [], 0, []
        for k, p in parts:
            self._spans.append((k, start, start + len(p[0])))
            offsets.append(start)
            start += len(p[0])
        cat = np.concatenate
        if parts:
            self._rows = cat([p[0] for _, p in parts])
            self._orca_rows = cat([p[1] + o for (_, p), o in zip(parts, offsets, strict=True)])
            self._orca_out = cat([p[2] for _, p in parts])
            self._orca_goals = cat([p[3] for _, p in parts])
            self._orca_v_pref = cat([p[4] for _, p in parts])
        else:
            self._rows = self._orca_rows = self._orca_out = np.zeros(0, dtype=np.int64)
            self._orca_goals, self._orca_v_pref = np.zeros((0, 2)), np.zeros(0)
        self._sf_groups = self._social_force_groups()
        self._layout_stale = False

    def _world_sf_part(self, k: int, n_agents: int) -> dict[str, np.ndarray] | None:
        """World k's part of its Social Force group (None without SF humans): the
        flattened-state rows of the agents its humans see, their rows in the standing mask,
        the SF humans among them and their output rows (the robot last, never standing)."""
        c = self.crowds[k]
        if not len(c.sf_idx):
            return None
        seen = np.arange(k * n_agents + 1, k * n_agents + 1 + c.n)
        hum = np.arange(k * (self.n_max + 1), k * (self.n_max + 1) + c.n)
        if self.cfg.robot_visible:
            seen = np.append(seen, k * n_agents)
            hum = np.append(hum, k * (self.n_max + 1) + self.n_max)
        return {"rows": seen, "reached": hum, "ti": c.sf_idx, "out": k * self.n_max + c.sf_idx}

    def _social_force_groups(self) -> list[dict[str, np.ndarray]]:
        """The worlds with Social Force humans, grouped by how many agents those humans
        see (K), so that each group is one stack of (G, K) arrays."""
        by_k: dict[int, list[int]] = {}
        for k, part in enumerate(self._sf_parts):
            if part is not None:
                by_k.setdefault(len(part["rows"]), []).append(k)
        groups = []
        v0 = self.cfg.social_force.v0
        cat = np.concatenate
        for worlds in by_k.values():
            cs = [self.crowds[k] for k in worlds]
            parts = [self._sf_parts[k] for k in worlds]
            v_pref = np.stack([c._v_pref for c in cs])
            groups.append(
                {
                    "rows": cat([p["rows"] for p in parts]),
                    "reached": cat([p["reached"] for p in parts]),
                    "radii": np.stack([c._radii for c in cs]),
                    "goals": np.stack([c._goals for c in cs]),
                    "v_pref": v_pref,
                    "strengths": v_pref if v0 is None else np.full(v_pref.shape, v0),
                    "tg": np.repeat(np.arange(len(parts)), [len(p["ti"]) for p in parts]),
                    "ti": cat([p["ti"] for p in parts]),
                    "out": cat([p["out"] for p in parts]),
                }
            )
        return groups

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
            solved: list[tuple[float, float]] = []
            for k, s, e in self._spans:  # worlds not stepping get placeholders (zeroed below)
                if worlds[k]:
                    solved += self.crowds[k].orca.solve_rows(state[s:e])
                else:
                    solved += [(0.0, 0.0)] * (e - s)
            # fromiter over the flattened pairs: ~3x cheaper than np.array on a list of tuples
            flat = np.fromiter(chain.from_iterable(solved), float, 2 * len(solved))
            flat_out[self._orca_out] = flat.reshape(-1, 2)[self._orca_rows]
        if self._sf_groups:
            self._social_forces(pos, vel, flat_out)
        out[self.reached] = 0.0
        out[~worlds] = 0.0
        return out

    def _social_forces(self, pos: np.ndarray, vel: np.ndarray, flat_out: np.ndarray) -> None:
        """``Crowd.social_force`` of every world at once, group by group, into the
        flattened (B * n_max, 2) output (socnav_mj.crowd.social_force.target_forces: the
        same per-pair arithmetic as one world alone)."""
        cfg = self.cfg.social_force
        flat_pos, flat_vel = pos.reshape(-1, 2), vel.reshape(-1, 2)
        standing = np.zeros((len(self.crowds), self.n_max + 1), dtype=bool)
        standing[:, : self.n_max] = self.reached
        standing = standing.ravel()
        obstacles = self.crowds[0].obstacles
        for grp in self._sf_groups:
            g, k = grp["radii"].shape
            p = flat_pos[grp["rows"]].reshape(g, k, 2)
            v = flat_vel[grp["rows"]].reshape(g, k, 2)
            e = desired_directions(
                p.reshape(-1, 2), grp["goals"].reshape(-1, 2), standing[grp["reached"]]
            ).reshape(g, k, 2)
            steps, steps_sq = source_steps(v, e, cfg)
            tg, ti = grp["tg"], grp["ti"]
            target_pos, target_r = p[tg, ti], grp["radii"][tg, ti]
            f = target_forces(
                target_pos,
                target_r,
                ti,
                p[tg],
                grp["radii"][tg],
                grp["strengths"][tg],
                steps[tg],
                steps_sq[tg],
                cfg,
            )
            walls = None
            if len(obstacles):
                near = obstacles.nearest(target_pos)
                walls = obstacle_forces(target_pos, target_r, near, cfg)
            flat_out[grp["out"]] = target_setpoints(
                f, e[tg, ti], v[tg, ti], grp["v_pref"][tg, ti], self.crowds[0].dt, cfg, walls=walls
            )

    def mark_arrivals(self, human_pos: np.ndarray, worlds: np.ndarray) -> None:
        """``Crowd.mark_arrivals`` of the flagged worlds; ``human_pos`` (B, n_max, 2)."""
        d = np.hypot(*np.moveaxis(human_pos - self._goals, -1, 0))
        self.reached |= (d < self._radii) & self._present & worlds[:, None]
