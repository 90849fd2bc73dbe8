"""Physics stepping: velocity setpoints -> actuator ctrl -> substeps -> contact events.

This is the one place ``mj_step`` runs (a control step's calls in one compiled call,
socnav_mj.world.native_steps, where this MuJoCo build allows; else from Python, the same
floats). It records agent positions every
``physics.sample_interval`` (every substep in open scenes, every other one in
walled scenes, whose physics step is halved), so distances are taken along the
whole path and not only at the control-step boundary, and which agents touched;
it refuses to go on from a diverged state instead of letting MuJoCo silently
reset it.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from socnav_mj.errors import SimulationError
from socnav_mj.jit import kernel
from socnav_mj.world import World
from socnav_mj.world.builder import VectorWorld
from socnav_mj.world.handles import NOT_AGENT
from socnav_mj.world.native_steps import native_steps

_DIVERGENCE = np.array(
    [
        int(w)
        for w in (
            mujoco.mjtWarning.mjWARN_BADQACC,
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADCTRL,
        )
    ]
)
_NO_PAIRS = np.zeros(0, dtype=np.int64)
_NO_PAIRS.setflags(write=False)


@kernel
def diverged(warning_counts: np.ndarray, watched: np.ndarray, positions: np.ndarray) -> bool:
    """Whether any ``watched`` MuJoCo warning has fired (its counter is non-zero) or any
    position is not finite: one compiled call per step (socnav_mj.jit)."""
    for w in watched:
        if warning_counts[w]:
            return True
    for value in positions.ravel():
        if not math.isfinite(value):
            return True
    return False


def _contacts(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """The current contacts' geom pairs (ncon, 2) and whether each touches (dist < 0, not
    only within a pair's margin): copies, MjData's contact buffer is rewritten every step."""
    con = data.contact
    return con.geom.copy(), con.dist < 0


class ContactBuffer:
    """The contacts of every sample of a step, gathered without building MjData's contact
    wrapper each sample (~4 us, a tenth of a 32-world step's Python): MuJoCo keeps its
    contacts at the start of the arena (``d->contact = d->arena``, engine_memory.h), so
    views of ``dist`` and ``geom`` over the whole arena, bound once from the first sample
    with two or more contacts (their stride is ``sizeof(mjContact)``) and checked against
    the wrapper there, read any later sample's ``ncon`` rows in one compiled call. Until
    bound, or when the check fails, samples go through ``_contacts``."""

    def __init__(self, data: mujoco.MjData) -> None:
        self._data = data  # the views read its arena: keep it alive
        self._views: tuple[np.ndarray, np.ndarray] | None = None
        self._unbound = True
        self.geoms = np.empty((256, 2), dtype=np.int32)
        self.touching = np.empty(256, dtype=np.bool_)
        self.count = 0

    def __getstate__(self) -> dict:
        """A copy (deepcopy, pickle) binds anew: the views read this MjData's arena only."""
        return {**self.__dict__, "_views": None, "_unbound": True}

    def clear(self) -> None:
        self.count = 0

    def add(self, ncon: int) -> None:
        """Append the ``ncon`` contacts of the sample just stepped."""
        if self.count + ncon > len(self.touching):
            grow = max(2 * len(self.touching), self.count + ncon)
            self.geoms = np.resize(self.geoms, (grow, 2))
            self.touching = np.resize(self.touching, grow)
        if self._views is None:
            if self._unbound and ncon >= 2:
                self._views = self._bind()
            if self._views is None:
                geoms, touching = _contacts(self._data)
                self.geoms[self.count : self.count + ncon] = geoms
                self.touching[self.count : self.count + ncon] = touching
                self.count += ncon
                return
        dist, geom = self._views
        self.count = _copy_contacts(ncon, dist, geom, self.geoms, self.touching, self.count)

    def _bind(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Views (capacity,) dist and (capacity, 2) geom over the arena, or None (for good)
        where they do not read what the wrapper does."""
        self._unbound = False
        con = self._data.contact
        dist, geom = con.dist, con.geom
        size = dist.strides[0]
        base, geom_offset = dist.ctypes.data, geom.ctypes.data - dist.ctypes.data
        capacity = self._data.narena // size
        if not (0 < geom_offset <= size - 8 and geom.strides == (size, 4) and capacity >= 2):
            return None
        memory = (ctypes.c_char * (capacity * size)).from_address(base)
        views = (
            np.ndarray((capacity,), np.float64, memory, 0, (size,)),
            np.ndarray((capacity, 2), np.int32, memory, geom_offset, (size, 4)),
        )
        n = self._data.ncon
        same = np.array_equal(views[0][:n], dist) and np.array_equal(views[1][:n], geom)
        return views if same else None


@kernel
def _copy_contacts(
    ncon: int,
    dist: np.ndarray,
    geom: np.ndarray,
    geoms_out: np.ndarray,
    touching_out: np.ndarray,
    count: int,
) -> int:
    """Rows ``count ..`` of the outputs from the first ``ncon`` contacts; the new count."""
    for c in range(ncon):
        geoms_out[count + c, 0] = geom[c, 0]
        geoms_out[count + c, 1] = geom[c, 1]
        touching_out[count + c] = dist[c] < 0.0
    return count + ncon


def _contact_events(
    geoms: np.ndarray,
    touching: np.ndarray,
    geom_agent: np.ndarray,
    geom_world: np.ndarray,
    n_agents: int,
    n_worlds: int,
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Per world: robot-human contact, robot-obstacle contact and the sorted unique codes
    ``i * n_agents + j`` of touching human pairs, from the contacts (M, 2) geom pairs and
    (M,) touching flags of all samples of a step at once (the same flags as sample by
    sample, classified in one compiled call; the single env classifies its few contacts
    in Python: ``_listed_contact_events``)."""
    pairs = [_NO_PAIRS] * n_worlds
    if not len(touching):
        return np.zeros(n_worlds, dtype=bool), np.zeros(n_worlds, dtype=bool), pairs
    robot_human, robot_obstacle, unique = _classify_contacts(
        geoms, touching, geom_agent, geom_world, n_agents, n_worlds
    )
    if len(unique):
        a2 = n_agents * n_agents
        codes = unique % a2
        # sorted by world: each world's codes are one run, found by one searchsorted
        bounds = np.searchsorted(unique // a2, np.arange(n_worlds + 1)).tolist()
        for k in range(n_worlds):
            if bounds[k + 1] > bounds[k]:
                pairs[k] = codes[bounds[k] : bounds[k + 1]].copy()
    return robot_human, robot_obstacle, pairs


@kernel
def _classify_contacts(
    geoms: np.ndarray,
    touching: np.ndarray,
    geom_agent: np.ndarray,
    geom_world: np.ndarray,
    n_agents: int,
    n_worlds: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_contact_events``' flags per world and the sorted unique world-and-pair codes
    ``(world * n_agents + i) * n_agents + j`` of touching human pairs, in one compiled pass
    over the contacts (geoms (M, 2), touching (M,)): every contact holds an agent geom."""
    robot_human = np.zeros(n_worlds, dtype=np.bool_)
    robot_obstacle = np.zeros(n_worlds, dtype=np.bool_)
    codes = np.empty(len(geoms), dtype=np.int64)
    m = 0
    for c in range(len(geoms)):
        g1, g2 = geoms[c, 0], geoms[c, 1]
        a, b = geom_agent[g1], geom_agent[g2]
        lo, hi = min(a, b), max(a, b)
        world = max(geom_world[g1], geom_world[g2])
        if lo == 0 and hi > 0:
            robot_human[world] = True
        elif hi == 0 and lo == NOT_AGENT:
            robot_obstacle[world] = True
        elif lo > 0 and touching[c]:
            codes[m] = (world * n_agents + lo) * n_agents + hi
            m += 1
    return robot_human, robot_obstacle, np.unique(codes[:m])


class PhysicsEvents(NamedTuple):
    """What happened during one control step (a tuple: built every step, and a frozen
    dataclass costs several times more to build).

    Attributes:
        trace: (n_samples + 1, n_agents, 2) positions at the start and after each sample.
        robot_human_contact: a robot-human MuJoCo contact existed at some sample.
        robot_obstacle_contact: a robot contact with a non-agent geom (wall, obstacle).
        human_pairs: sorted unique codes ``i * n_agents + j`` (1 <= i < j) of human
            pairs that touched at some sample.
    """

    trace: np.ndarray
    robot_human_contact: bool
    robot_obstacle_contact: bool
    human_pairs: np.ndarray


class Simulator:
    """Steps a World; owns the substep trace buffer."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.stride = world.sample_stride
        self.n_samples = world.n_substeps // world.sample_stride
        self._owner = world.handles.geom_agent.tolist()  # Python ints: a few contacts a step
        self._n_agents = world.handles.n_agents
        self._trace_shape = (self.n_samples + 1, self._n_agents, 2)
        self._warning_counts = world.data.warning.number  # a live view: MjData never moves
        # the substeps in one compiled call where this MuJoCo build allows it
        self._native = native_steps(world.model, world.data)
        agent = world.handles.geom_agent
        self._geom_world = np.where(agent != NOT_AGENT, 0, -1).astype(np.int64)

    def step(self, setpoints: np.ndarray) -> PhysicsEvents:
        """Apply velocity setpoints (n_agents, 2) in m/s for one control step."""
        w = self.world
        model, data, state = w.model, w.data, w.state
        trace = np.empty(self._trace_shape)
        pos = state.pos
        trace[0] = pos
        state.set_setpoints(setpoints)
        native = self._native
        if native is not None and native.usable():
            flat = trace.reshape(self.n_samples + 1, -1)
            count = native.run(self.stride, self.n_samples, pos.reshape(-1), flat)
            self._check(pos)
            if not count:
                return PhysicsEvents(trace, False, False, _NO_PAIRS)
            robot_human, robot_obstacle, pairs = _contact_events(
                native.geoms[:count], native.touching[:count], w.handles.geom_agent,
                self._geom_world, self._n_agents, 1,
            )  # fmt: skip
            return PhysicsEvents(trace, bool(robot_human[0]), bool(robot_obstacle[0]), pairs[0])
        # (geom pairs, distances) of each sample that has contacts, as Python lists: a
        # step sees a few contacts, and list work is cheaper than numpy on so few
        contacts: list[tuple[list[list[int]], list[float]]] = []
        stride, mj_step = self.stride, mujoco.mj_step
        for k in range(1, self.n_samples + 1):
            mj_step(model, data, stride)
            trace[k] = pos
            if data.ncon:
                con = data.contact
                contacts.append((con.geom.tolist(), con.dist.tolist()))
        self._check(pos)
        if not contacts:
            return PhysicsEvents(trace, False, False, _NO_PAIRS)
        return PhysicsEvents(trace, *_listed_contact_events(contacts, self._owner, self._n_agents))

    def _check(self, pos: np.ndarray) -> None:
        """MuJoCo answers a diverged state by silently resetting the data (and a bad ctrl
        by ignoring it); its warning counters are the only trace left."""
        if diverged(self._warning_counts, _DIVERGENCE, pos):
            raise SimulationError(
                "MuJoCo diverged (non-finite or reset state); "
                "lower physics.timestep or check the scene"
            )


def _listed_contact_events(
    contacts: list[tuple[list[list[int]], list[float]]], owner: list[int], n_agents: int
) -> tuple[bool, bool, np.ndarray]:
    """``_contact_events`` of one world from listed contacts: (robot-human contact,
    robot-obstacle contact, sorted unique touching human-pair codes), the same flags."""
    robot_human = robot_obstacle = False
    pairs: set[int] = set()
    for geoms, dists in contacts:
        for (g1, g2), dist in zip(geoms, dists, strict=True):
            a, b = owner[g1], owner[g2]
            lo, hi = (a, b) if a < b else (b, a)
            if lo == 0:
                robot_human = robot_human or hi > 0
            elif lo > 0:
                if dist < 0:
                    pairs.add(lo * n_agents + hi)
            elif hi == 0:  # lo is NOT_AGENT: a wall or obstacle
                robot_obstacle = True
    codes = np.array(sorted(pairs), dtype=np.int64) if pairs else _NO_PAIRS
    return robot_human, robot_obstacle, codes


@dataclass(frozen=True)
class VectorEvents:
    """``PhysicsEvents`` of every world of a vector world, world index first.

    Attributes:
        trace: (n_samples + 1, n_worlds, n_agents, 2) world-local positions.
        robot_human_contact, robot_obstacle_contact: (n_worlds,) bool.
        human_pairs: per world, the sorted unique pair codes as in PhysicsEvents.
    """

    trace: np.ndarray
    robot_human_contact: np.ndarray
    robot_obstacle_contact: np.ndarray
    human_pairs: list[np.ndarray]


class VectorSimulator:
    """Steps all worlds of a VectorWorld with one ``mj_step`` per sample; the events of
    each world are those ``Simulator`` finds for it alone."""

    def __init__(self, world: VectorWorld) -> None:
        self.world = world
        self.stride = world.sample_stride
        self.n_samples = world.n_substeps // world.sample_stride
        self._n_agents = world.handles[0].n_agents
        self._warnings = np.zeros(len(_DIVERGENCE), dtype=np.int64)
        self._contacts = ContactBuffer(world.data)
        self._native = native_steps(world.model, world.data)

    def step(self, setpoints: np.ndarray) -> VectorEvents:
        """Velocity setpoints (n_worlds, n_agents, 2) in m/s for one control step."""
        w = self.world
        model, data, state = w.model, w.data, w.state
        n_worlds, a = w.n_worlds, self._n_agents
        trace = np.empty((self.n_samples + 1, n_worlds, a, 2))
        trace[0] = state.pos
        state.set_setpoints(setpoints)
        native = self._native
        if native is not None and native.usable():
            flat = trace.reshape(self.n_samples + 1, -1)
            m = native.run(self.stride, self.n_samples, state.pos.reshape(-1), flat)
            geoms, touching = native.geoms[:m], native.touching[:m]
        else:
            contacts = self._contacts
            contacts.clear()
            for k in range(self.n_samples):
                mujoco.mj_step(model, data, self.stride)
                trace[k + 1] = state.pos
                ncon = data.ncon
                if ncon:
                    contacts.add(ncon)
            m = contacts.count
            geoms, touching = contacts.geoms[:m], contacts.touching[:m]
        warnings = data.warning.number[_DIVERGENCE]
        if (warnings > self._warnings).any() or not np.isfinite(trace[-1]).all():
            raise SimulationError(
                "MuJoCo diverged (non-finite or reset state); "
                "lower physics.timestep or check the scene"
            )
        self._warnings = warnings.copy()
        robot_human, robot_obstacle, pairs = _contact_events(
            geoms, touching, w.geom_agent, w.geom_world, a, n_worlds
        )
        return VectorEvents(trace, robot_human, robot_obstacle, pairs)
