"""Social Force (Helbing & Molnar 1995), vectorized over all agents.

Follows the study's variant of Kreiss's ``socialforce`` 0.1 (SPEC section 3):
the elliptical pedestrian potential is evaluated on a *radius-adjusted*
displacement d_ij = max(eps, |p_i - p_j| - r_i - r_j) u_ij, its strength V0 is
the source agent's v_pref by default, forces from outside a 200 degree field
of view count half, and the gradient is analytic instead of a finite
difference. The output is a velocity setpoint v' = v + dt F, capped at v_pref.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from socnav_mj.config import SocialForceConfig
from socnav_mj.jit import kernel


def desired_directions(positions: np.ndarray, goals: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """Unit vectors (K, 2) toward each goal; zero for agents at their goal."""
    to_goal = goals - positions
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    ok = (dist > 1e-9) & ~reached
    out = np.zeros_like(to_goal)
    out[ok] = to_goal[ok] / dist[ok, None]
    return out


def source_steps(
    velocities: np.ndarray, directions: np.ndarray, cfg: SocialForceConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Each source's step y_j = delta |v_j| e_j (..., 2) and |y_j|^2 (...)."""
    speeds = np.hypot(velocities[..., 0], velocities[..., 1])
    y = (cfg.delta * speeds)[..., None] * directions
    return y, np.einsum("...k,...k->...", y, y)


def target_forces(
    target_pos: np.ndarray,
    target_radii: np.ndarray,
    self_index: np.ndarray,
    positions: np.ndarray,
    radii: np.ndarray,
    strengths: np.ndarray,
    steps: np.ndarray,
    steps_sq: np.ndarray,
    cfg: SocialForceConfig,
) -> np.ndarray:
    """``pedestrian_forces`` from each target's own sources: target t (position (T, 2),
    radius (T,)) feels the sources in row t of ``positions`` (T or 1, K, 2), ``radii``,
    ``strengths`` (T or 1, K) and their steps (``source_steps``); ``self_index`` (T,) is
    the target's own column (its force is zero). Rows of many worlds can be stacked: the
    arithmetic of each (target, source) pair is elementwise, row by row the same."""
    rows = np.arange(len(target_pos))
    r = target_pos[:, None, :] - positions
    dist = np.sqrt(np.einsum("ijk,ijk->ij", r, r))
    dist[rows, self_index] = 1.0
    u = r / dist[..., None]
    if cfg.contact_distance is None:
        contact = target_radii[:, None] + radii
    else:
        contact = cfg.contact_distance
    gap = np.maximum(cfg.epsilon, dist - contact)
    d = gap[..., None] * u
    dy = d - steps
    a = gap
    bb = np.sqrt(np.einsum("ijk,ijk->ij", dy, dy))
    b = 0.5 * np.sqrt(np.maximum((a + bb) ** 2 - steps_sq, 1e-18))
    potential = strengths * np.exp(-b / cfg.sigma)
    grad_b = ((a + bb) / (4.0 * b))[..., None] * (
        d / a[..., None] + dy / np.maximum(bb, 1e-12)[..., None]
    )
    f = (potential / cfg.sigma)[..., None] * grad_b
    f[rows, self_index] = 0.0
    return f


def field_of_view_weights(
    directions: np.ndarray, forces: np.ndarray, cfg: SocialForceConfig
) -> np.ndarray:
    """(T, K) weights: 1 when the source lies within the target's field of view, else
    ``out_of_view_factor``. "Within" as in Kreiss: e_i . (-f_ij) > |f_ij| cos(fov / 2)."""
    cosphi = np.cos(np.radians(cfg.fov_degrees) / 2.0)
    ahead = np.einsum("ik,ijk->ij", directions, -forces)
    norm = np.sqrt(np.einsum("ijk,ijk->ij", forces, forces))
    return np.where(ahead > norm * cosphi, 1.0, cfg.out_of_view_factor)


def obstacle_forces(
    positions: np.ndarray, radii: np.ndarray, nearest: np.ndarray, cfg: SocialForceConfig
) -> np.ndarray:
    """Boundary repulsion -grad U, U = U0 exp(-|d_iB| / R), summed over obstacles.

    ``nearest`` (K, W, 2) holds each agent's nearest point on each of W obstacles;
    d_iB is measured from the agent's surface, like the pedestrian displacement.
    """
    if nearest.shape[1] == 0:
        return np.zeros_like(positions)
    r = positions[:, None, :] - nearest
    dist = np.maximum(np.hypot(r[..., 0], r[..., 1]), 1e-12)
    surface = np.maximum(dist - radii[:, None], 0.0)
    mag = cfg.wall_u0 / cfg.wall_r * np.exp(-surface / cfg.wall_r)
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

    One compiled call (socnav_mj.jit: the single env's per-step Social Force, ~40 small
    numpy calls before); the numpy form of the same arithmetic (``desired_directions``,
    ``source_steps``, ``target_forces``, ``target_setpoints``) steps many worlds at once
    in the vector env, and tests/test_fast_paths.py holds the two to the same floats.

    Args:
        targets: (T,) indices into the agent arrays of the Social Force agents.
        positions, velocities, goals: (K, 2) of every agent that exerts forces.
        radii, v_pref: (K,); reached: (K,) bool, agents standing at their goal.
        dt: control step in s.
        obstacle_nearest: optional (T, W, 2) nearest obstacle points of the targets.
    """
    strengths = v_pref if cfg.v0 is None else np.full(len(positions), cfg.v0)
    walls = _walls(positions[targets], radii[targets], obstacle_nearest, cfg)
    fixed_contact = cfg.contact_distance is not None
    return _setpoints_kernel(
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
        float(_cos_half_fov(cfg)),
        float(cfg.out_of_view_factor),
        float(cfg.tau),
    )


def _cos_half_fov(cfg: SocialForceConfig) -> float:
    """cos(fov / 2), the field-of-view test's threshold (numpy's cos and radians)."""
    return float(np.cos(np.radians(cfg.fov_degrees) / 2.0))


@kernel
def _setpoints_kernel(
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
    """``social_force_setpoints`` compiled: the numpy form's operations in its order (each
    two-term dot product x0 * y0 + x1 * y1, the sum over sources from 0.0 in source
    order, the target's own zero force included), so the floats are the same."""
    k = positions.shape[0]
    e = np.zeros((k, 2))  # desired_directions
    steps = np.empty((k, 2))  # source_steps: y_j and |y_j|^2
    steps_sq = np.empty(k)
    for j in range(k):
        gx, gy = goals[j, 0] - positions[j, 0], goals[j, 1] - positions[j, 1]
        dist = math.hypot(gx, gy)
        if dist > 1e-9 and not reached[j]:
            e[j, 0], e[j, 1] = gx / dist, gy / dist
        step = delta * math.hypot(velocities[j, 0], velocities[j, 1])
        steps[j, 0], steps[j, 1] = step * e[j, 0], step * e[j, 1]
        steps_sq[j] = steps[j, 0] * steps[j, 0] + steps[j, 1] * steps[j, 1]
    out = np.empty((len(targets), 2))
    fx, fy = np.empty(k), np.empty(k)
    for t in range(len(targets)):
        i = targets[t]
        for j in range(k):  # target_forces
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
            potential = strengths[j] * math.exp(-b / sigma)
            scale = ab / (4.0 * b)
            inv_bb = max(bb, 1e-12)
            magnitude = potential / sigma
            fx[j] = magnitude * (scale * (dx / gap + yx / inv_bb))
            fy[j] = magnitude * (scale * (dy / gap + yy / inv_bb))
        ex, ey = e[i, 0], e[i, 1]
        sum_x, sum_y = 0.0, 0.0
        for j in range(k):  # field_of_view_weights, then the weighted sum
            ahead = ex * -fx[j] + ey * -fy[j]
            norm = math.sqrt(fx[j] * fx[j] + fy[j] * fy[j])
            w = 1.0 if ahead > norm * cosphi else out_of_view
            sum_x += w * fx[j]
            sum_y += w * fy[j]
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


def _walls(
    positions: np.ndarray, radii: np.ndarray, nearest: np.ndarray | None, cfg: SocialForceConfig
) -> np.ndarray | None:
    return None if nearest is None else obstacle_forces(positions, radii, nearest, cfg)


def target_setpoints(
    f: np.ndarray,
    e: np.ndarray,
    velocities: np.ndarray,
    v_pref: np.ndarray,
    dt: float,
    cfg: SocialForceConfig,
    *,
    walls: np.ndarray | None = None,
) -> np.ndarray:
    """Setpoints (T, 2) of targets with pedestrian forces ``f`` (T, K, 2), goal directions
    ``e``, velocities (T, 2), v_pref (T,) and optional obstacle forces ``walls`` (T, 2)."""
    w = field_of_view_weights(e, f, cfg)
    drive = (v_pref[:, None] * e - velocities) / cfg.tau
    force = drive + np.einsum("ij,ijk->ik", w, f)
    if walls is not None:
        force += walls
    v_new = velocities + dt * force
    speed = np.hypot(v_new[:, 0], v_new[:, 1])
    cap = np.minimum(1.0, v_pref / np.maximum(speed, 1e-12))
    return v_new * cap[:, None]


__all__: Sequence[str] = [
    "desired_directions",
    "source_steps",
    "target_forces",
    "target_setpoints",
    "field_of_view_weights",
    "obstacle_forces",
    "social_force_setpoints",
]
