"""Social Force (Helbing & Molnar 1995), vectorized over all agents.

Follows the study's variant of Kreiss's ``socialforce`` 0.1 (SPEC section 3):
the elliptical pedestrian potential is evaluated on a *radius-adjusted*
displacement d_ij = max(eps, |p_i - p_j| - r_i - r_j) u_ij, its strength V0 is
the source agent's v_pref by default, forces from outside a 200 degree field
of view count half, and the gradient is analytic instead of a finite
difference. The output is a velocity setpoint v' = v + dt F, capped at v_pref.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from socnav_mj.config import SocialForceConfig


def desired_directions(positions: np.ndarray, goals: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """Unit vectors (K, 2) toward each goal; zero for agents at their goal."""
    to_goal = goals - positions
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    ok = (dist > 1e-9) & ~reached
    out = np.zeros_like(to_goal)
    out[ok] = to_goal[ok] / dist[ok, None]
    return out


def pedestrian_forces(
    positions: np.ndarray,
    velocities: np.ndarray,
    radii: np.ndarray,
    directions: np.ndarray,
    strengths: np.ndarray,
    targets: np.ndarray,
    cfg: SocialForceConfig,
) -> np.ndarray:
    """Repulsive force f_ij = -grad_d V(b(d_ij)) on each target i from each source j.

    Args:
        positions, velocities, directions: (K, 2) in m, m/s, unit vectors.
        radii, strengths: (K,) in m and m^2/s^2 (V0 of each *source*).
        targets: (T,) indices of the agents the forces act on.

    Returns:
        (T, K, 2) forces in m/s^2 before field-of-view weighting; zero for i == j.
    """
    steps = source_steps(velocities, directions, cfg)
    return target_forces(
        positions[targets],
        radii[targets],
        targets,
        positions[None],
        radii[None],
        strengths[None],
        *(x[None] for x in steps),
        cfg,
    )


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

    Args:
        targets: (T,) indices into the agent arrays of the Social Force agents.
        positions, velocities, goals: (K, 2) of every agent that exerts forces.
        radii, v_pref: (K,); reached: (K,) bool, agents standing at their goal.
        dt: control step in s.
        obstacle_nearest: optional (T, W, 2) nearest obstacle points of the targets.
    """
    e = desired_directions(positions, goals, reached)
    strengths = v_pref if cfg.v0 is None else np.full(len(positions), cfg.v0)
    f = pedestrian_forces(positions, velocities, radii, e, strengths, targets, cfg)
    return target_setpoints(
        f,
        e[targets],
        velocities[targets],
        v_pref[targets],
        dt,
        cfg,
        walls=_walls(positions[targets], radii[targets], obstacle_nearest, cfg),
    )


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
    "pedestrian_forces",
    "social_force_setpoints",
]
