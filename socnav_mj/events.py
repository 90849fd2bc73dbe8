"""Per-step events from the physics trace: distances, success, timeout, and the outcome."""

from __future__ import annotations

import numpy as np

from socnav_mj.types import Outcome


def segment_min_distance(rel_start: np.ndarray, rel_end: np.ndarray) -> np.ndarray:
    """Smallest |r| along straight segments from ``rel_start`` to ``rel_end`` (..., 2)."""
    d = rel_end - rel_start
    dd = np.einsum("...k,...k->...", d, d)
    t = np.clip(-np.einsum("...k,...k->...", rel_start, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    closest = rel_start + t[..., None] * d
    return np.sqrt(np.einsum("...k,...k->...", closest, closest))


def min_surface_distances(trace: np.ndarray, radii: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Per-human smallest robot-human surface distance over a control step.

    Positions are linear between substeps, so the closest approach on each
    substep segment is exact for the simulated path (as CrowdNav's kinematic
    closest-approach check is for its one segment).

    Args:
        trace: (S + 1, n_agents, 2) positions; agent 0 is the robot.
        radii: (n_agents,) radii in m.
        active: (n_agents,) bool; absent humans get +inf.

    Returns:
        (n_agents - 1,) distances in m (negative while overlapping).
    """
    rel = trace[:, 1:, :] - trace[:, :1, :]
    centre = segment_min_distance(rel[:-1], rel[1:]).min(axis=0)
    return np.where(active[1:], centre - radii[1:] - radii[0], np.inf)


def reached(position: np.ndarray, goal: np.ndarray, radius: float) -> bool:
    """Centre within ``radius`` of the goal."""
    return bool(np.hypot(*(position - goal)) < radius)


def outcome(collision: bool, success: bool, time: float, time_limit: float) -> Outcome | None:
    """Priority when several hold: collision, success, timeout (SPEC section 4)."""
    if collision:
        return Outcome.COLLISION
    if success:
        return Outcome.SUCCESS
    if time >= time_limit - 1e-9:
        return Outcome.TIMEOUT
    return None
