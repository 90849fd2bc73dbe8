"""Ray casting in a World with ``mujoco.mj_multiRay``: the lidar's scan and lines of sight.

Rays start at one agent's centre at a given height and hit the other agents' bodies and
the scene's obstacles: the caster's own body is excluded, agents that take no part in the
episode are transparent (alpha 0, which MuJoCo's ray casting skips) and the floor is
parallel to every ray. Geom poses are brought up to date with ``mj_kinematics`` first
(after ``mj_step`` they lag the positions by one physics step); that touches no state.
"""

from __future__ import annotations

import mujoco
import numpy as np

from socnav_mj.world.builder import VectorWorld, World


def beam_angles(beams: int, fov_deg: float) -> np.ndarray:
    """(beams,) offsets in rad about the reference direction: a full circle from -pi in
    equal steps (no duplicate at +pi), a narrower fan from -fov/2 to +fov/2 inclusive."""
    if fov_deg >= 360.0:
        return -np.pi + 2.0 * np.pi * np.arange(beams) / beams
    half = np.radians(fov_deg) / 2.0
    return np.linspace(-half, half, beams) if beams > 1 else np.zeros(1)


class RayCaster:
    """Casts fans of horizontal rays from an agent of one world (world ``index`` of a
    VectorWorld, whose rays start from its origin and hit only its own agents)."""

    def __init__(self, world: World | VectorWorld, index: int = 0) -> None:
        self.model, self.data = world.model, world.data
        if isinstance(world, VectorWorld):
            self.handles, self.positions = world.handles[index], world.state.pos[index]
            self.origin = world.origins[index]
        else:
            self.handles, self.positions = world.handles, world.state.pos
            self.origin = np.zeros(2)
        h = self.handles
        self._owner = np.full(world.model.ngeom, -1, dtype=np.int64)
        self._owner[h.collider_geoms] = np.arange(h.n_agents)
        if len(h.visual_geoms):
            self._owner[h.visual_geoms] = np.arange(h.n_agents)
        self._buffers: dict[int, tuple[np.ndarray, ...]] = {}

    def _buffers_for(self, n: int) -> tuple[np.ndarray, ...]:
        if n not in self._buffers:
            self._buffers[n] = (
                np.zeros(3 * n),
                np.zeros(n, dtype=np.int32),
                np.zeros(n),
            )
        return self._buffers[n]

    def cast(
        self, agent: int, angles: np.ndarray, height: float, cutoff: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distances (n,) in m along world-frame ``angles`` (n,) from agent ``agent``'s
        centre (inf where nothing lies within ``cutoff``) and the agent index each ray hit
        (-1 for an obstacle or nothing)."""
        n = len(angles)
        vec, geom, dist = self._buffers_for(n)
        vec3 = vec.reshape(n, 3)
        vec3[:, 0], vec3[:, 1], vec3[:, 2] = np.cos(angles), np.sin(angles), 0.0
        mujoco.mj_kinematics(self.model, self.data)
        x, y = self.positions[agent]
        if self.origin.any():  # a vector world's world k > 0 (world 0 adds nothing)
            x, y = x + self.origin[0], y + self.origin[1]
        origin = np.array([x, y, height])
        body = int(self.handles.body_ids[agent])
        mujoco.mj_multiRay(
            self.model, self.data, origin, vec, None, 1, body, geom, dist, None, n, cutoff
        )
        hit = (geom >= 0) & (dist <= cutoff)  # MuJoCo's cutoff only skips far geoms early
        out = np.where(hit, dist, np.inf)
        who = np.where(hit, self._owner[np.maximum(geom, 0)], -1)
        return out, who
