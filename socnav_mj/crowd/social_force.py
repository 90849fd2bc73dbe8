"""Social Force (Helbing & Molnar 1995), compiled over all agents of one or many worlds.

Follows the study's variant of Kreiss's ``socialforce`` 0.1 (SPEC section 3):
the elliptical pedestrian potential is evaluated on a *radius-adjusted*
displacement d_ij = max(eps, |p_i - p_j| - r_i - r_j) u_ij, its strength V0 is
the source agent's v_pref by default, forces from outside a 200 degree field
of view count half, and the gradient is analytic instead of a finite
difference. The output is a velocity setpoint v' = v + dt F, capped at v_pref.

One compiled kernel (socnav_mj.jit) serves the single env (one world) and the vector env
(every world in one call). It does the operations of the numpy form it replaced in that
form's order (tests/test_fast_paths.py keeps the numpy form as the reference and holds the
kernel to its floats).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from socnav_mj.config import SocialForceConfig
from socnav_mj.jit import kernel
from socnav_mj.types import WallDistance


def obstacle_forces(
    positions: np.ndarray, radii: np.ndarray, nearest: np.ndarray, cfg: SocialForceConfig
) -> np.ndarray:
    """Boundary repulsion -grad U, U = U0 exp(-|d_iB| / R), summed over obstacles.

    ``nearest`` (K, W, 2) holds each agent's nearest point on each of W obstacles;
    d_iB is measured from the agent's centre (Helbing-Molnar), or with
    ``cfg.wall_distance`` surface from its surface, like the pedestrian displacement.
    """
    if nearest.shape[1] == 0:
        return np.zeros_like(positions)
    r = positions[:, None, :] - nearest
    dist = np.maximum(np.hypot(r[..., 0], r[..., 1]), 1e-12)
    if cfg.wall_distance == WallDistance.SURFACE:
        dist_b = np.maximum(dist - radii[:, None], 0.0)
    else:
        dist_b = dist
    mag = cfg.wall_u0 / cfg.wall_r * np.exp(-dist_b / cfg.wall_r)
    return np.sum(mag[..., None] * r / dist[..., None], axis=1)


def social_force_setpoints(
    targets: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    radii: np.ndarray,
    goals: np.ndarray,
    v_pref: np.ndarray,
    reached: np.ndarray,
    dt: float,
    cfg: SocialForceConfig,
    *,
    obstacle_nearest: np.ndarray | None = None,
) -> np.ndarray:
    """Velocity setpoints (T, 2) for the target agents, feeling every agent in the arrays.

    Args:
        targets: (T,) indices into the agent arrays of the Social Force agents.
        positions, velocities, goals: (K, 2) of every agent that exerts forces.
        radii, v_pref: (K,); reached: (K,) bool, agents standing at their goal.
        dt: control step in s.
        obstacle_nearest: optional (T, W, 2) nearest obstacle points of the targets.
    """
    targets = np.asarray(targets, dtype=np.int64)
    walls = None
    if obstacle_nearest is not None:
        walls = obstacle_forces(positions[targets], radii[targets], obstacle_nearest, cfg)
    return worlds_setpoints(
        np.array([0, len(positions)]),
        np.array([0, len(targets)]),
        targets,
        positions,
        velocities,
        radii,
        goals,
        v_pref,
        reached,
        dt,
        cfg,
        walls=walls,
    )


def worlds_setpoints(
    agent_start: np.ndarray,
    target_start: np.ndarray,
    targets: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    radii: np.ndarray,
    goals: np.ndarray,
    v_pref: np.ndarray,
    reached: np.ndarray,
    dt: float,
    cfg: SocialForceConfig,
    *,
    walls: np.ndarray | None = None,
) -> np.ndarray:
    """``social_force_setpoints`` of W worlds in one call, their agents concatenated:
    world w's agents are rows ``agent_start[w]:agent_start[w + 1]`` of the agent arrays and
    its targets ``targets[target_start[w]:target_start[w + 1]]``, indices within the world.
    Agents feel only their own world. ``walls`` (T, 2): optional obstacle forces
    (``obstacle_forces``) of the targets. Returns (T, 2), the targets in order."""
    strengths = v_pref if cfg.v0 is None else np.full(len(positions), cfg.v0)
    fixed_contact = cfg.contact_distance is not None
    return _setpoints_kernel(
        np.asarray(agent_start, dtype=np.int64),
        np.asarray(target_start, dtype=np.int64),
        np.asarray(targets, dtype=np.int64),
        positions,
        velocities,
        radii,
        goals,
        v_pref,
        strengths,
        reached,
        np.zeros((len(targets), 2)) if walls is None else walls,
        walls is not None,
        float(dt),
        float(cfg.delta),
        float(cfg.epsilon),
        float(cfg.sigma),
        fixed_contact,
        float(cfg.contact_distance) if fixed_contact else 0.0,
        float(np.cos(np.radians(cfg.fov_degrees) / 2.0)),
        float(cfg.out_of_view_factor),
        float(cfg.tau),
    )


@kernel
def _setpoints_kernel(
    agent_start: np.ndarray,
    target_start: np.ndarray,
    targets: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    radii: np.ndarray,
    goals: np.ndarray,
    v_pref: np.ndarray,
    strengths: np.ndarray,
    reached: np.ndarray,
    walls: np.ndarray,
    has_walls: bool,
    dt: float,
    delta: float,
    epsilon: float,
    sigma: float,
    fixed_contact: bool,
    contact_distance: float,
    cosphi: float,
    out_of_view: float,
    tau: float,
) -> np.ndarray:
    """``worlds_setpoints`` compiled. Per world: each agent's goal direction e_j and step
    y_j = delta |v_j| e_j; per target i and source j the radius-adjusted displacement, the
    potential's analytic gradient and the field-of-view weight; the sum over sources from
    0.0 in source order (the target's own zero force included); v' = v + dt F capped at
    v_pref. Each two-term dot product is x0 * y0 + x1 * y1, as the numpy form's."""
    k_all = positions.shape[0]
    e = np.zeros((k_all, 2))
    steps = np.empty((k_all, 2))
    steps_sq = np.empty(k_all)
    for j in range(k_all):
        gx, gy = goals[j, 0] - positions[j, 0], goals[j, 1] - positions[j, 1]
        dist = math.hypot(gx, gy)
        if dist > 1e-9 and not reached[j]:
            e[j, 0], e[j, 1] = gx / dist, gy / dist
        step = delta * math.hypot(velocities[j, 0], velocities[j, 1])
        steps[j, 0], steps[j, 1] = step * e[j, 0], step * e[j, 1]
        steps_sq[j] = steps[j, 0] * steps[j, 0] + steps[j, 1] * steps[j, 1]
    out = np.empty((len(targets), 2))
    fx, fy = np.empty(k_all), np.empty(k_all)
    for w in range(len(agent_start) - 1):
        first, last = agent_start[w], agent_start[w + 1]
        for t in range(target_start[w], target_start[w + 1]):
            i = first + targets[t]
            for j in range(first, last):  # the force of source j on target i
                if j == i:
                    fx[j], fy[j] = 0.0, 0.0
                    continue
                rx, ry = positions[i, 0] - positions[j, 0], positions[i, 1] - positions[j, 1]
                dist = math.sqrt(rx * rx + ry * ry)
                ux, uy = rx / dist, ry / dist
                contact = contact_distance if fixed_contact else radii[i] + radii[j]
                gap = max(epsilon, dist - contact)
                dx, dy = gap * ux, gap * uy
                yx, yy = dx - steps[j, 0], dy - steps[j, 1]
                bb = math.sqrt(yx * yx + yy * yy)
                ab = gap + bb
                b = 0.5 * math.sqrt(max(ab * ab - steps_sq[j], 1e-18))
                magnitude = strengths[j] * math.exp(-b / sigma) / sigma
                scale = ab / (4.0 * b)
                floor_bb = max(bb, 1e-12)
                fx[j] = magnitude * (scale * (dx / gap + yx / floor_bb))
                fy[j] = magnitude * (scale * (dy / gap + yy / floor_bb))
            ex, ey = e[i, 0], e[i, 1]
            sum_x, sum_y = 0.0, 0.0
            for j in range(first, last):  # within the field of view: 1, else out_of_view
                ahead = ex * -fx[j] + ey * -fy[j]
                norm = math.sqrt(fx[j] * fx[j] + fy[j] * fy[j])
                weight = 1.0 if ahead > norm * cosphi else out_of_view
                sum_x += weight * fx[j]
                sum_y += weight * fy[j]
            vx, vy = velocities[i, 0], velocities[i, 1]
            force_x = (v_pref[i] * ex - vx) / tau + sum_x
            force_y = (v_pref[i] * ey - vy) / tau + sum_y
            if has_walls:
                force_x += walls[t, 0]
                force_y += walls[t, 1]
            nx, ny = vx + dt * force_x, vy + dt * force_y
            cap = min(1.0, v_pref[i] / max(math.hypot(nx, ny), 1e-12))
            out[t, 0], out[t, 1] = nx * cap, ny * cap
    return out


__all__: Sequence[str] = ["obstacle_forces", "social_force_setpoints", "worlds_setpoints"]
