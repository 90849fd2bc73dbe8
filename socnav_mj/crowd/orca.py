"""ORCA (van den Berg et al. 2011) through one RVO2 simulator per env.

RVO2 here only *solves*: each call copies positions and velocities in, sets
preferred velocities, runs ``doStep`` and reads back the new velocities; MuJoCo
moves the bodies. One simulator for the whole crowd is equivalent to
CrowdNav's one simulator per human, because an agent's ORCA velocity depends
only on its own preferred velocity and its neighbours' current positions and
velocities, all of which are set before every solve (SPEC section 3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import chain

import numpy as np
import rvo2

from socnav_mj.config import AGENT_RADIUS, OrcaConfig
from socnav_mj.crowd import rvo2_native
from socnav_mj.jit import kernel


def rvo2_build(path: str | None = None) -> str:
    """How the rvo2 extension at ``path`` (default: the imported one) was compiled:
    ``"-O0"`` (a plain pip install of the sdist: no CMake build type), ``"optimized"``
    (make's Release build: 4-7x faster solves, the same floats; bench/bench_rvo2_build.py)
    or ``"unknown"`` without binutils' readelf. An -O0 library calls even ``Vector2::x()``
    through the PLT, so its relocations name it; an optimized one inlines it."""
    import shutil
    import subprocess

    readelf = shutil.which("readelf")
    if readelf is None:
        return "unknown"
    try:
        run = subprocess.run(
            [readelf, "-r", "--wide", path or rvo2.__file__],
            capture_output=True,
            text=True,
            timeout=30,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if run.returncode != 0:
        return "unknown"
    return "-O0" if "_ZNK3RVO7Vector21xEv" in run.stdout else "optimized"


def preferred_velocities(
    positions: np.ndarray, goals: np.ndarray, v_pref: np.ndarray, cfg: OrcaConfig
) -> np.ndarray:
    """Toward the goal at v_pref (1 m/s with ``unit_pref_speed``), or the full
    remaining vector when closer than ``cfg.slowdown_distance``. Shapes (K, 2), (K, 2), (K,)."""
    to_goal = goals - positions
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    speed = np.ones_like(v_pref) if cfg.unit_pref_speed else v_pref
    far = dist > cfg.slowdown_distance
    scale = np.where(far, speed / np.maximum(dist, 1e-12), 1.0)
    return to_goal * scale[:, None]


@kernel
def orca_rows(
    pos: np.ndarray,
    vel: np.ndarray,
    rows: np.ndarray,
    orca_rows: np.ndarray,
    goals: np.ndarray,
    speeds: np.ndarray,
    slowdown: float,
) -> tuple[np.ndarray, bool]:
    """RVO2's rows (px, py, vx, vy, ux, uy) of the agents at ``rows`` of the states
    ``pos``, ``vel`` (M, 2): a world's (the single env: its humans, then the robot when
    visible) or many worlds' flattened ones (the crowd batch). Every preference is the
    agent's current velocity except the ORCA agents' at ``orca_rows``, which get
    ``preferred_velocities`` toward ``goals`` (Q, 2) at ``speeds`` (Q,) (ones with
    ``unit_pref_speed``) with the same floats: libm's hypot, as numpy's, then the same
    divisions and products. Compiled (socnav_mj.jit): every env's per-step call.

    Returns the rows (K, 6) and whether every value in them is finite (RVO2 must never see
    NaN or inf)."""
    state = np.empty((len(rows), 6))
    for j in range(len(rows)):
        r = rows[j]
        state[j, 0], state[j, 1], state[j, 2], state[j, 3] = (
            pos[r, 0],
            pos[r, 1],
            vel[r, 0],
            vel[r, 1],
        )
        state[j, 4], state[j, 5] = vel[r, 0], vel[r, 1]
    for q in range(len(orca_rows)):
        j = orca_rows[q]
        x, y = goals[q, 0] - state[j, 0], goals[q, 1] - state[j, 1]
        dist = math.hypot(x, y)
        if dist > slowdown:  # else the full remaining vector
            scale = speeds[q] / max(dist, 1e-12)
            x, y = x * scale, y * scale
        state[j, 4], state[j, 5] = x, y
    finite = True
    for value in state.ravel():
        if not math.isfinite(value):
            finite = False
    return state, finite


class OrcaSolver:
    """A reusable RVO2 simulator: agents are retuned when their number stays, re-added when
    it changes."""

    def __init__(self, cfg: OrcaConfig, dt: float) -> None:
        self.cfg = cfg
        self.sim = rvo2.PyRVOSimulator(
            dt,
            cfg.neighbor_dist,
            cfg.max_neighbors,
            cfg.time_horizon,
            cfg.time_horizon_obst,
            AGENT_RADIUS,  # defaults only: every agent gets its own radius and speed
            1.0,
        )
        self._radii = np.zeros(0)
        self._max_speeds = np.zeros(0)
        self._solved = np.zeros(0, dtype=bool)
        self._block: BlockSolve | None = None
        self.address = rvo2_native.address(self.sim)
        """The C++ simulator's address, for compiled solves (BlockSolve)."""

    def configure(
        self, radii: np.ndarray, max_speeds: np.ndarray, *, solved: np.ndarray | None = None
    ) -> None:
        """Set the population: true radii (K,) in m, max speeds (K,) in m/s, and which
        agents' solutions are wanted (default: all; see ``set_solved``)."""
        radii_l = np.asarray(radii, dtype=float).tolist()
        speeds_l = np.asarray(max_speeds, dtype=float).tolist()
        solved_l = [True] * len(radii_l) if solved is None else np.asarray(solved, bool).tolist()
        if radii_l != self._radii.tolist() or speeds_l != self._max_speeds.tolist():
            if not (math.isfinite(sum(radii_l)) and math.isfinite(sum(speeds_l))):
                raise ValueError("ORCA radii and max speeds must be finite")
            self._populate(radii_l, speeds_l)
        if solved_l != self._solved.tolist():
            self.set_solved(np.array(solved_l, dtype=bool))

    def _populate(self, radii: list[float], max_speeds: list[float]) -> None:
        """Agents of these radii and speeds. The same number as before keeps its agents
        and retunes them (every solve rewrites their positions and velocities, and
        ``doStep`` rebuilds neighbours and ORCA lines, so that is exact); another
        number is added afresh, every agent wanted."""
        sim, c = self.sim, self.cfg
        if len(radii) == len(self._radii):
            for i, (r, s) in enumerate(zip(radii, max_speeds, strict=True)):
                sim.setAgentRadius(i, r + c.radius_margin)
                sim.setAgentMaxSpeed(i, s)
        else:
            sim.clearAgents()
            for r, s in zip(radii, max_speeds, strict=True):
                sim.addAgent(
                    (0.0, 0.0),
                    c.neighbor_dist,
                    c.max_neighbors,
                    c.time_horizon,
                    c.time_horizon_obst,
                    r + c.radius_margin,
                    s,
                    (0.0, 0.0),
                )
            self._solved = np.ones(len(radii), dtype=bool)
        self._radii, self._max_speeds = np.array(radii), np.array(max_speeds)

    def set_solved(self, solved: np.ndarray) -> None:
        """Mark which agents' ORCA velocities are wanted (bool (K,)).

        RVO2 solves every agent in ``doStep``; the robot's and Social Force humans'
        solutions are thrown away. Giving those agents no neighbours and a vanishing
        obstacle horizon makes their solve trivial. Exact for the others: an agent's
        solution reads only its neighbours' positions, velocities and radii.
        """
        c = self.cfg
        solved = np.asarray(solved, dtype=bool)
        for i, wanted in enumerate(solved.tolist()):
            self.sim.setAgentMaxNeighbors(i, c.max_neighbors if wanted else 0)
            self.sim.setAgentTimeHorizonObst(i, c.time_horizon_obst if wanted else 1e-6)
        self._solved = solved.copy()

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        """Static obstacles as counter-clockwise polygons (M, 2); once per layout (RVO2
        cannot remove obstacles, so a solver holds one layout for its lifetime)."""
        if not polygons:
            return
        if self.sim.getNumObstacleVertices():
            raise ValueError("this ORCA solver already holds obstacles")
        for poly in polygons:
            self.sim.addObstacle([(float(x), float(y)) for x, y in poly])
        self.sim.processObstacles()

    @property
    def n_agents(self) -> int:
        return len(self._radii)

    def solve(
        self, positions: np.ndarray, velocities: np.ndarray, pref_velocities: np.ndarray
    ) -> np.ndarray:
        """New velocities (K, 2) for all configured agents from one state. No side effects
        beyond the simulator's scratch state, which every call overwrites completely."""
        k = self.n_agents
        if (
            positions.shape != (k, 2)
            or velocities.shape != (k, 2)
            or pref_velocities.shape != (k, 2)
        ):
            raise ValueError(f"ORCA solve expects ({k}, 2) arrays")
        state = np.empty((k, 6))
        state[:, 0:2], state[:, 2:4], state[:, 4:6] = positions, velocities, pref_velocities
        if not np.isfinite(state).all():
            raise ValueError("ORCA input contains NaN or inf")
        return self.solve_array(state)

    def solve_array(self, rows: np.ndarray) -> np.ndarray:
        """``solve_rows`` on an array (K, 6) of finite rows (unchecked), one per configured
        agent: new velocities (K, 2), in one compiled call where rvo2_native is available."""
        if self._block is None or self._block.starts[-1] != len(self._radii):
            self._block = BlockSolve([self], [len(self._radii)])
        return self._block(rows)

    def solve_rows(self, rows: list[list[float]]) -> list[tuple[float, float]]:
        """``solve`` on plain rows (px, py, vx, vy, ux, uy), one per configured agent, all
        finite (unchecked), through rvo2's own Python calls: ``BlockSolve``'s fallback
        and the reference its compiled path is held to."""
        sim = self.sim
        set_p, set_v, set_pv = sim.setAgentPosition, sim.setAgentVelocity, sim.setAgentPrefVelocity
        for i, (px, py, vx, vy, ux, uy) in enumerate(rows):
            set_p(i, (px, py))
            set_v(i, (vx, vy))
            set_pv(i, (ux, uy))
        sim.doStep()
        get = sim.getAgentVelocity
        return [get(i) for i in range(len(rows))]


class BlockSolve:
    """The solves of many ``OrcaSolver``s over consecutive blocks of one row array: block
    j (``sizes[j]`` rows, one per agent of ``solvers[j]``) by ``solvers[j]``. One compiled
    call for all where RVO2 can be called from it (socnav_mj.crowd.rvo2_native), else each
    solver's ``solve_rows``: the same floats either way."""

    def __init__(self, solvers: Sequence[OrcaSolver], sizes: Sequence[int]) -> None:
        self.solvers = list(solvers)
        self.starts = np.concatenate(([0], np.cumsum(sizes, dtype=np.int64)))
        self._all = np.ones(len(self.solvers), dtype=bool)
        self._sims = (
            np.array([s.address for s in self.solvers], dtype=np.uint64)
            if rvo2_native.available()
            else None
        )

    def __call__(self, rows: np.ndarray, stepping: np.ndarray | None = None) -> np.ndarray:
        """New velocities (K, 2) from finite rows (K, 6) (px, py, vx, vy, ux, uy; unchecked);
        zeros in the blocks where ``stepping`` (per solver, default all) is False."""
        stepping = self._all if stepping is None else stepping
        if self._sims is not None:
            return rvo2_native.solve_blocks(self._sims, self.starts, stepping, rows)
        listed = rows.tolist()
        solved: list[tuple[float, float]] = []
        for j, solver in enumerate(self.solvers):
            s, e = int(self.starts[j]), int(self.starts[j + 1])
            solved += solver.solve_rows(listed[s:e]) if stepping[j] else [(0.0, 0.0)] * (e - s)
        # fromiter over the flattened pairs: ~3x cheaper than np.array on a list of tuples
        return np.fromiter(chain.from_iterable(solved), float, 2 * len(solved)).reshape(-1, 2)
