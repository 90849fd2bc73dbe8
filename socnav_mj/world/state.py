"""The one place that reads and writes agent state in MjData.

Everything else sees plain ``(n_agents, 2)`` arrays: row 0 the robot, rows 1..
the humans, in m and m/s.
"""

from __future__ import annotations

import functools
import math

import mujoco
import numpy as np

from socnav_mj.jit import kernel
from socnav_mj.world.handles import Handles

PARK_ORIGIN = np.array([500.0, 500.0])
PARK_SPACING = 3.0
# Contact bits (obstacles are contype 2 / conaffinity 0): the robot touches humans and
# obstacles, humans touch the robot and obstacles. How two humans touch, with their own
# margin, is the builder's (HumanContacts): their conaffinity then adds HUMAN_CONTYPE
# (open scenes), or explicit MuJoCo pairs or each human's shell make their contacts.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 2
HUMAN_CONTYPE, HUMAN_CONAFFINITY = 4, 3
# A vector world's humans touch each other through shells instead of pairs (builder): a
# shell touches only shells.
SHELL_CONTYPE = SHELL_CONAFFINITY = 8


class AgentState:
    """Views of one MjData's agent blocks (MjData buffers never move, so views stay valid);
    ``ctrl`` holds the velocity setpoints, which ``set_setpoints`` turns into MuJoCo's
    input (``VelocityDrive``)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, handles: Handles) -> None:
        n = handles.n_agents
        self.model, self.data, self.handles = model, data, handles
        dofs = slice(handles.dof_start, handles.dof_start + 2 * n)
        self.pos = data.qpos[handles.qpos_start : handles.qpos_start + 2 * n].reshape(n, 2)
        self.vel = data.qvel[dofs].reshape(n, 2)
        self._drive = VelocityDrive(model, data, handles.ctrl_start, dofs, (n, 2))
        self.ctrl = self._drive.ctrl
        # each agent's compiled contact bits, restored when it takes part again
        self._contype = model.geom_contype[handles.collider_geoms].copy()
        self._conaffinity = model.geom_conaffinity[handles.collider_geoms].copy()
        self._collider_alpha = model.geom_rgba[handles.collider_geoms, 3].copy()
        self._taking_part: tuple[bytes, bytes] | None = None

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of (positions, velocities), each (n_agents, 2)."""
        return self.pos.copy(), self.vel.copy()

    def set_setpoints(self, setpoints: np.ndarray) -> None:
        """Velocity setpoints (n_agents, 2) in m/s."""
        self._drive.set(setpoints)

    def place(self, positions: np.ndarray) -> None:
        """Put the agents at ``positions`` (n_agents, 2) and update the kinematics only (no
        dynamics): a replay of recorded states for rendering."""
        self.pos[:] = positions
        mujoco.mj_kinematics(self.model, self.data)

    def reset(self, positions: np.ndarray, radii: np.ndarray, active: np.ndarray) -> None:
        """Start an episode: agents at ``positions`` (n_agents, 2), at rest.

        Inactive agents (``active`` False) are parked far outside the arena, invisible,
        with contacts disabled (and ``PARK_SPACING`` apart, beyond any human-pair margin), so
        they never interact; the model keeps its structure.
        """
        mujoco.mj_resetData(self.model, self.data)
        self._drive.zero()
        self.pos[:] = park(positions, active)
        self._taking_part = _take_part(
            self.model, self.handles, active, radii, self._bits, self._taking_part
        )
        mujoco.mj_forward(self.model, self.data)

    @property
    def _bits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._contype, self._conaffinity, self._collider_alpha


class VelocityDrive:
    """The agents' velocity setpoints ``ctrl`` (shape ``shape``, in m/s) and how they reach
    MuJoCo.

    With velocity actuators (``ctrl_start`` >= 0) ``ctrl`` is MjData's ctrl, and MuJoCo
    applies kv (u - v). Without them (socnav_mj.world.builder: the default) each slide
    joint carries the damping kv, ``ctrl`` is an array of its own, and ``set`` writes kv u
    to ``qfrc_applied``: MuJoCo then adds the same two terms, -kv v and kv u (gravity is
    vertical, slides have no Coriolis terms), bit for bit, and skips its actuator stages
    (a sixth of an ``mj_step``: bench/bench_actuation.py).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        ctrl_start: int,
        dofs: slice,
        shape: tuple[int, ...],
    ) -> None:
        self._gain: np.ndarray | None = None
        self._applied: np.ndarray | None = None
        if ctrl_start >= 0:
            n = int(np.prod(shape))
            self.ctrl = data.ctrl[ctrl_start : ctrl_start + n].reshape(shape)
            return
        self.ctrl = np.zeros(shape)
        self._gain = model.dof_damping[dofs].reshape(shape).copy()  # kv = m / tau
        if not (self._gain > 0).all():
            raise RuntimeError("an agent joint has neither an actuator nor damping; builder broke")
        self._applied = data.qfrc_applied[dofs].reshape(shape)

    def set(self, setpoints: np.ndarray) -> None:
        """New setpoints (``shape``)."""
        self.ctrl[:] = setpoints
        if self._applied is not None:
            np.multiply(self._gain, self.ctrl, out=self._applied)

    def zero(self, index: int | slice = slice(None)) -> None:
        """Setpoints 0 (and no applied force) for ``ctrl[index]``."""
        self.ctrl[index] = 0.0
        if self._applied is not None:
            self._applied[index] = 0.0


def park(positions: np.ndarray, active: np.ndarray) -> np.ndarray:
    """``positions`` (n_agents, 2) with the inactive agents moved to their parking spots."""
    return np.where(active[:, None], positions, _parking(len(active)))


@functools.cache
def _parking(n_agents: int) -> np.ndarray:
    idx = np.arange(n_agents)
    spots = PARK_ORIGIN + PARK_SPACING * np.stack([idx, np.zeros_like(idx)], axis=1)
    spots.setflags(write=False)
    return spots


def _take_part(
    model: mujoco.MjModel,
    handles: Handles,
    active: np.ndarray,
    radii: np.ndarray,
    bits: tuple[np.ndarray, np.ndarray, np.ndarray],
    held: tuple[bytes, bytes] | None,
) -> tuple[bytes, bytes]:
    """Contacts, radii and visibility of one world's agents for a new episode; ``held``
    is what the model holds from the last episode (None: unknown), and only what differs
    is written. Returns what the model holds now."""
    key = (active.tobytes(), np.asarray(radii, dtype=float).tobytes())
    if held is None or key[0] != held[0]:
        contype, conaffinity, collider_alpha = bits
        geoms = handles.collider_geoms
        model.geom_contype[geoms] = np.where(active, contype, 0)
        model.geom_conaffinity[geoms] = np.where(active, conaffinity, 0)
        # alpha 0 also makes ray casting (socnav_mj.world.rays) skip agents not taking part
        if len(handles.visual_geoms):
            model.geom_rgba[handles.visual_geoms, 3] = np.where(active, 1.0, 0.0)
        model.geom_rgba[geoms, 3] = np.where(active, collider_alpha, 0.0)
        if len(handles.shell_geoms):
            model.geom_contype[handles.shell_geoms] = np.where(active[1:], SHELL_CONTYPE, 0)
            model.geom_conaffinity[handles.shell_geoms] = np.where(active[1:], SHELL_CONAFFINITY, 0)
    if held is None or key[1] != held[1]:
        set_radii(model, handles, radii)
    return key


class VectorState:
    """Views of the agent blocks of N worlds in one MjData: ``pos`` and ``vel`` are
    (N, n_agents, 2), world k's agents in row k (socnav_mj.world.builder lays each world's
    agents out contiguously, world after world); ``ctrl`` holds the velocity setpoints,
    driven as in ``AgentState`` (``VelocityDrive``)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, handles: list[Handles]) -> None:
        n, a = len(handles), handles[0].n_agents
        q0, d0, c0 = handles[0].qpos_start, handles[0].dof_start, handles[0].ctrl_start
        actuated = c0 >= 0
        for k, h in enumerate(handles):
            if (h.qpos_start, h.dof_start, h.ctrl_start) != (
                q0 + 2 * a * k,
                d0 + 2 * a * k,
                c0 + 2 * a * k if actuated else -1,
            ):
                raise RuntimeError("the worlds' agent blocks are not contiguous; builder broke")
        self.model, self.data, self.handles = model, data, handles
        dofs = slice(d0, d0 + 2 * a * n)
        self.pos = data.qpos[q0 : q0 + 2 * a * n].reshape(n, a, 2)
        self.vel = data.qvel[dofs].reshape(n, a, 2)
        self._drive = VelocityDrive(model, data, c0, dofs, (n, a, 2))
        self.ctrl = self._drive.ctrl
        self._warmstart = data.qacc_warmstart[dofs].reshape(n, a, 2)
        geoms = handles[0].collider_geoms
        self._bits = (
            model.geom_contype[geoms].copy(),
            model.geom_conaffinity[geoms].copy(),
            model.geom_rgba[geoms, 3].copy(),
        )
        self._taking_part: list[tuple[bytes, bytes] | None] = [None] * n

    def set_setpoints(self, setpoints: np.ndarray) -> None:
        """Velocity setpoints (N, n_agents, 2) in m/s for every world."""
        self._drive.set(setpoints)

    def reset_world(
        self, k: int, positions: np.ndarray, radii: np.ndarray, active: np.ndarray
    ) -> None:
        """World k's part of ``AgentState.reset``: the other worlds are not touched.

        What ``mj_resetData`` would zero for these agents and the next ``mj_step`` reads
        (velocities, setpoints, the solver's warm start) is zeroed here; the rest of
        MjData is recomputed from the state by every step.
        """
        self.pos[k] = park(positions, active)
        self.vel[k] = 0.0
        self._drive.zero(k)
        self._warmstart[k] = 0.0
        self._taking_part[k] = _take_part(
            self.model, self.handles[k], active, radii, self._bits, self._taking_part[k]
        )


def set_radii(model: mujoco.MjModel, handles: Handles, radii: np.ndarray) -> None:
    """Resize every agent's capsule (and shell) and visual cylinder, bounding volumes
    included.

    Radii change per episode without recompiling; MuJoCo's broad phase reads
    ``geom_rbound`` and ``geom_aabb``, so both must follow ``geom_size``. One compiled
    call (~19 -> 3 us a reset with 20 humans; the numpy form is tests/test_fast_paths.py's
    reference).
    """
    _write_radii(
        model.geom_size,
        model.geom_rbound,
        model.geom_aabb,
        handles.collider_geoms,
        handles.shell_geoms,
        handles.visual_geoms,
        np.asarray(radii, dtype=np.float64),
    )


@kernel
def _write_radii(
    size: np.ndarray,
    rbound: np.ndarray,
    aabb: np.ndarray,
    capsules: np.ndarray,
    shells: np.ndarray,
    cylinders: np.ndarray,
    radii: np.ndarray,
) -> None:
    """``set_radii``'s writes: capsule j (shell j: human j + 1) and cylinder j get radius
    ``radii[j]``; a capsule's bounds add its half length, a cylinder's are its corner."""
    for j in range(len(capsules) + len(shells)):
        g = capsules[j] if j < len(capsules) else shells[j - len(capsules)]
        r = radii[j] if j < len(capsules) else radii[j - len(capsules) + 1]
        half = size[g, 1]
        size[g, 0] = r
        rbound[g] = r + half
        aabb[g, 3] = r
        aabb[g, 4] = r
        aabb[g, 5] = r + half
    for j in range(len(cylinders)):
        g, r = cylinders[j], radii[j]
        half = size[g, 1]
        size[g, 0] = r
        rbound[g] = math.hypot(r, half)
        aabb[g, 3] = r
        aabb[g, 4] = r
        aabb[g, 5] = half
