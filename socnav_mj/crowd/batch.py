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
from socnav_mj.crowd.crowd import Crowd, mark_world_arrivals
from socnav_mj.crowd.orca import BlockSolve, orca_rows
from socnav_mj.crowd.social_force import obstacle_forces, worlds_setpoints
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
        first = Crowd(cfg, dt, obstacles)  # the waypoints, built once for every world
        self.crowds = [first] + [
            Crowd(cfg, dt, obstacles, first.routes) for _ in range(n_worlds - 1)
        ]
        self.n_max = n_max
        self.reached = np.zeros((n_worlds, n_max), dtype=bool)
        self._goals = np.zeros((n_worlds, n_max, 2))
        self._radii = np.zeros((n_worlds, n_max))
        self._present = np.zeros((n_worlds, n_max), dtype=bool)
        self.routes = first.routes  # one layout: every world's waypoints the same
        if self.routes is not None:
            self._route_lengths = np.zeros((n_worlds, n_max, len(self.routes.nodes)))
        self._layout_stale = True
        self._parts: list[tuple[np.ndarray, ...] | None] = [None] * n_worlds
        self._sf_parts: list[dict[str, np.ndarray] | None] = [None] * n_worlds
        self._restarted: set[int] = set()
        # per world at the last full layout: (humans, their models) and its slices of the
        # ORCA and Social Force agent arrays, so that a restart of the same shape only
        # rewrites its goals, speeds and radii (_refresh)
        self._shapes: list[tuple[int, bytes] | None] = [None] * n_worlds
        self._orca_slices: list[slice | None] = [None] * n_worlds
        self._sf_slices: list[slice | None] = [None] * n_worlds
        self._built = False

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
        if self.routes is not None:
            self._route_lengths[k, :n] = crowd.route_lengths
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

    def _shape(self, k: int) -> tuple[int, bytes]:
        """What world k's layout rows depend on: its number of humans and their models."""
        c = self.crowds[k]
        return c.n, c.models.tobytes()

    def _layout(self, n_agents: int) -> None:
        """The rows of every world's ORCA agents in the flattened (B * n_agents) state,
        rebuilt after resets from each world's cached part; restarts of the same shape
        (humans and models, e.g. every episode of an all-ORCA crowd of fixed size) only
        rewrite their slices."""
        for k in self._restarted:
            self._parts[k] = self._world_layout(k, n_agents)
            self._sf_parts[k] = self._world_sf_part(k, n_agents)
        if self._built and all(self._shapes[k] == self._shape(k) for k in self._restarted):
            for k in self._restarted:
                self._refresh(k)
            self._restarted.clear()
            self._layout_stale = False
            return
        self._restarted.clear()
        parts = [(k, p) for k, p in enumerate(self._parts) if p is not None]
        sizes = [len(p[0]) for _, p in parts]
        offsets = np.cumsum([0] + sizes[:-1]).tolist()
        self._orca_worlds = np.array([k for k, _ in parts], dtype=np.int64)
        self._solve = BlockSolve([self.crowds[k].orca for k, _ in parts], sizes)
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
        self._orca_slices = [None] * len(self.crowds)
        start = 0
        for k, p in parts:
            self._orca_slices[k] = slice(start, start + len(p[1]))
            start += len(p[1])
        self._sf = self._social_force_layout()
        self._shapes = [self._shape(k) for k in range(len(self.crowds))]
        self._built = True
        self._layout_stale = False

    def _refresh(self, k: int) -> None:
        """Rewrite world k's goals, preferred speeds and radii in the layout (its rows are
        those of the last full layout: same shape)."""
        part, orca = self._parts[k], self._orca_slices[k]
        if part is not None and orca is not None:
            self._orca_goals[orca] = part[3]
            self._orca_v_pref[orca] = part[4]
        agents = self._sf_slices[k]
        if self._sf is not None and agents is not None:
            c = self.crowds[k]
            self._sf["radii"][agents] = c._radii
            self._sf["goals"][agents] = c._goals
            self._sf["v_pref"][agents] = c._v_pref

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
        # where each agent seen finds its steering target among all worlds' humans (-1:
        # the robot, whose goal stays)
        steer = np.append(k * self.n_max + np.arange(c.n), [-1] * self.cfg.robot_visible)
        return {
            "rows": seen,
            "reached": hum,
            "ti": c.sf_idx,
            "out": k * self.n_max + c.sf_idx,
            "steer": steer,
        }

    def _social_force_layout(self) -> dict[str, np.ndarray] | None:
        """Every world with Social Force humans concatenated in ``worlds_setpoints``'
        layout (None without any): the flattened-state rows of the agents seen, their
        rows in the standing mask, each world's first agent and first target, the targets
        (within their world) and their rows among the agents seen, the attributes, and
        the output rows."""
        worlds = [k for k, part in enumerate(self._sf_parts) if part is not None]
        self._sf_slices = [None] * len(self.crowds)
        if not worlds:
            return None
        parts = [self._sf_parts[k] for k in worlds]
        crowds = [self.crowds[k] for k in worlds]
        cat = np.concatenate
        agent_start = np.cumsum([0] + [len(p["rows"]) for p in parts])
        for j, k in enumerate(worlds):
            self._sf_slices[k] = slice(int(agent_start[j]), int(agent_start[j + 1]))
        per_world = [len(p["ti"]) for p in parts]
        targets = cat([p["ti"] for p in parts])
        return {
            "rows": cat([p["rows"] for p in parts]),
            "reached": cat([p["reached"] for p in parts]),
            "agent_start": agent_start,
            "target_start": np.cumsum([0] + per_world),
            "targets": targets,
            "target_rows": np.repeat(agent_start[:-1], per_world) + targets,
            "radii": cat([c._radii for c in crowds]),
            "goals": cat([c._goals for c in crowds]),
            "steer": cat([p["steer"] for p in parts]),
            "v_pref": cat([c._v_pref for c in crowds]),
            "out": cat([p["out"] for p in parts]),
        }

    def setpoints(self, pos: np.ndarray, vel: np.ndarray, worlds: np.ndarray) -> np.ndarray:
        """Human setpoints (B, n_max, 2) from world states ``pos``, ``vel`` (B, n_agents, 2)
        for the worlds flagged in ``worlds`` (B,) bool; zero elsewhere."""
        b, a = pos.shape[:2]
        if self._layout_stale:
            self._layout(a)
        out = np.zeros((b, self.n_max, 2))
        flat_out = out.reshape(-1, 2)
        steer = None
        if self.routes is not None:  # Crowd.world_setpoints' steering targets, every world
            steer = self.routes.steer(
                pos[:, 1 : 1 + self.n_max].reshape(-1, 2),
                self._goals.reshape(-1, 2),
                self._route_lengths.reshape(b * self.n_max, -1),
                (self._present & ~self.reached).ravel(),
            )
        if len(self._rows):
            orca = self.cfg.orca  # Crowd.world_setpoints' rows, for all worlds in one call
            speeds = np.ones(len(self._orca_v_pref)) if orca.unit_pref_speed else self._orca_v_pref
            goals = self._orca_goals if steer is None else steer[self._orca_out]
            rows, finite = orca_rows(
                pos.reshape(-1, 2), vel.reshape(-1, 2), self._rows, self._orca_rows,
                goals, speeds, orca.slowdown_distance,
            )  # fmt: skip
            if not finite:
                raise ValueError("ORCA input contains NaN or inf")
            solved = self._solve(rows, worlds[self._orca_worlds])
            flat_out[self._orca_out] = solved[self._orca_rows]
        if self._sf is not None:
            self._social_forces(pos, vel, flat_out, steer)
        out[self.reached] = 0.0
        out[~worlds] = 0.0
        return out

    def _social_forces(
        self, pos: np.ndarray, vel: np.ndarray, flat_out: np.ndarray, steer: np.ndarray | None
    ) -> None:
        """``Crowd.social_force`` of every world in one compiled call
        (socnav_mj.crowd.social_force.worlds_setpoints: each world's own arithmetic), into
        the flattened (B * n_max, 2) output; ``steer``: every human's steering target."""
        cfg, sf = self.cfg.social_force, self._sf
        goals = sf["goals"]
        if steer is not None:
            goals = goals.copy()
            humans = sf["steer"] >= 0
            goals[humans] = steer[sf["steer"][humans]]
        p, v = pos.reshape(-1, 2)[sf["rows"]], vel.reshape(-1, 2)[sf["rows"]]
        standing = np.zeros((len(self.crowds), self.n_max + 1), dtype=bool)
        standing[:, : self.n_max] = self.reached
        walls = None
        obstacles = self.crowds[0].obstacles
        if len(obstacles):
            rows = sf["target_rows"]
            near = obstacles.nearest(p[rows])
            walls = obstacle_forces(p[rows], sf["radii"][rows], near, cfg)
        flat_out[sf["out"]] = worlds_setpoints(
            sf["agent_start"],
            sf["target_start"],
            sf["targets"],
            p,
            v,
            sf["radii"],
            goals,
            sf["v_pref"],
            standing.ravel()[sf["reached"]],
            self.crowds[0].dt,
            cfg,
            walls=walls,
        )

    def mark_arrivals(self, human_pos: np.ndarray, worlds: np.ndarray) -> None:
        """``Crowd.mark_arrivals`` of the flagged worlds; ``human_pos`` (B, n_max, 2)."""
        mark_world_arrivals(
            human_pos, self._goals, self._radii, self._present, worlds, self.reached
        )
