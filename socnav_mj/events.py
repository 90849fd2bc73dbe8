"""Per-step events from the physics trace: distances, success, timeout, and the outcome."""

from __future__ import annotations

import math

import numpy as np

from socnav_mj.jit import kernel
from socnav_mj.types import Outcome


@kernel
def min_surface_distance(trace: np.ndarray, radii: np.ndarray, n_humans: int) -> float:
    """Smallest robot-human surface distance over a control step (inf without humans).

    Sampled at every physics substep. Between two samples the relative motion
    is at most (1.0 + 1.5 m/s) * 0.025 s = 6 cm, so the closest approach of
    the straight segment between them is below the sampled minimum by at most
    s^2 / (8 d) < 1 mm at contact range (d = 0.6 m): sampling is as good as
    CrowdNav's exact closest-approach check on its one 0.25 s segment.

    Compiled (socnav_mj.jit): one call instead of a handful of numpy calls on a (10, N, 2)
    array, the same floats as the numpy form (tests/test_fast_paths.py).

    Args:
        trace: (S + 1, n_agents, 2) positions; agent 0 is the robot.
        radii: (n_agents,) radii in m, the robot's first, then the humans'.
        n_humans: humans present (agents 1..n_humans); the rest are parked.

    Returns:
        The minimum over humans of (centre distance - r_human - r_robot), in m (negative
        while overlapping); each human's term is ``batch_min_surface_distances``' one.
    """
    best = math.inf
    robot = radii[0]
    for i in range(1, n_humans + 1):
        closest = math.inf  # of the squared centre distances, sample 0 (the start) left out
        for s in range(1, trace.shape[0]):
            x = trace[s, i, 0] - trace[s, 0, 0]
            y = trace[s, i, 1] - trace[s, 0, 1]
            square = x * x + y * y
            if square < closest:
                closest = square
        gap = math.sqrt(closest) - radii[i] - robot
        if gap < best:
            best = gap
    return best


@kernel
def batch_min_surface_distances(
    trace: np.ndarray, radii: np.ndarray, active: np.ndarray
) -> np.ndarray:
    """Each world's smallest robot-human surface distance over a control step.

    Args:
        trace: (S + 1, n_worlds, n_agents, 2) positions; agent 0 of each world the robot.
        radii: (n_worlds, n_agents) radii in m; active: (n_worlds, n_agents) bool.

    Returns:
        (n_worlds,) the minimum over present humans of ``min_surface_distance``'s term
        (the same floats: sample 0 left out, the smallest squared centre distance, its
        square root minus both radii), inf in a world without humans. Compiled
        (socnav_mj.jit): numpy's form took ~8 calls on strided (S, B, N, 2) views.
    """
    n_worlds, n_agents = radii.shape
    out = np.full(n_worlds, math.inf)
    for k in range(n_worlds):
        best = math.inf
        robot = radii[k, 0]
        for i in range(1, n_agents):
            if not active[k, i]:
                continue
            closest = math.inf
            for s in range(1, trace.shape[0]):
                x = trace[s, k, i, 0] - trace[s, k, 0, 0]
                y = trace[s, k, i, 1] - trace[s, k, 0, 1]
                square = x * x + y * y
                if square < closest:
                    closest = square
            gap = math.sqrt(closest) - radii[k, i] - robot
            if gap < best:
                best = gap
        out[k] = best
    return out


def reached(position: np.ndarray, goal: np.ndarray, radius: float) -> bool:
    """Centre within ``radius`` of the goal."""
    return math.hypot(position[0] - goal[0], position[1] - goal[1]) < radius


def outcome(collision: bool, success: bool, time: float, time_limit: float) -> Outcome | None:
    """Priority when several hold: collision, success, timeout (SPEC section 4)."""
    if collision:
        return Outcome.COLLISION
    if success:
        return Outcome.SUCCESS
    if time >= time_limit - 1e-9:
        return Outcome.TIMEOUT
    return None


OUTCOME_CODES = (None, Outcome.COLLISION, Outcome.SUCCESS, Outcome.TIMEOUT)
"""Index = the code ``batch_outcome`` returns."""


def batch_outcome(
    collision: np.ndarray, success: np.ndarray, time: np.ndarray, time_limit: float
) -> np.ndarray:
    """``outcome`` of many worlds (arrays (n,)) as int codes into ``OUTCOME_CODES``: a
    collision before a success before a timeout (masks written in reverse order of
    precedence; ``np.select`` costs ~5x more on 32 worlds)."""
    code = np.where(time >= time_limit - 1e-9, 3, 0)
    code[success] = 2
    code[collision] = 1
    return code


def crowdnav_collision(
    rel_pos: np.ndarray, rel_vel: np.ndarray, radii_sum: np.ndarray, dt: float
) -> np.ndarray:
    """CrowdNav's per-human collision test of one control step (``CollisionTest.CROWDNAV``).

    Args:
        rel_pos: (..., 2) human minus robot position at the step's start.
        rel_vel: (..., 2) the human's velocity at the step's start minus the robot's new
            velocity command (CrowdNav: ``human.vx - action.vx``).
        radii_sum: (...,) human plus robot radius.

    Returns:
        (...,) bool: the straight relative segment of ``dt`` comes closer than the radii.
    """
    return closest_approach(rel_pos, rel_pos + rel_vel * dt) < radii_sum


def closest_approach(rel_start: np.ndarray, rel_end: np.ndarray) -> np.ndarray:
    """Smallest |r| along straight segments from ``rel_start`` to ``rel_end`` (..., 2).

    CrowdNav's collision check for one linear step; the planner's lookahead uses it
    for predicted (straight-line) motion.
    """
    d = rel_end - rel_start
    dd = np.einsum("...k,...k->...", d, d)
    t = -np.einsum("...k,...k->...", rel_start, d) / np.where(dd > 0.0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    closest = rel_start + t[..., None] * d
    return np.sqrt(np.einsum("...k,...k->...", closest, closest))
