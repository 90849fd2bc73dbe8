"""Circle crossing (CrowdNav): humans start near a circle of radius R and head for the antipode."""

from __future__ import annotations

import math

import numpy as np

from socnav_mj.config import ScenarioConfig
from socnav_mj.jit import kernel
from socnav_mj.obstacles import always_free
from socnav_mj.scenarios.base import (
    Free,
    Scenario,
    assemble,
    draw_attributes,
    open_placement_args,
    placement_error,
    robot_endpoints,
    too_close,
)


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Each start = R(cos t, sin t) + U(-0.5, 0.5) * v_pref per axis; goal = -start.

    A start is rejected when closer than r_h + r_other + clearance to any earlier
    agent's start or goal, the robot's included (SPEC section 2). An open scene is placed
    by one compiled call (``_open_placement``): the same draws, floats and generator state
    as the loop below, which places around obstacles (tests/test_scenarios.py).
    """
    n = cfg.n_humans
    if free is always_free:
        failed, starts, radii, v_pref = _open_placement(
            rng, n, float(cfg.circle_radius), *open_placement_args(cfg)
        )
        if failed >= 0:
            raise placement_error(cfg, failed)
        return assemble(rng, cfg, starts, -starts, radii, v_pref)
    robot_start, robot_goal = robot_endpoints(cfg)
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    # Points already taken (starts and goals of placed agents) and their owners' radii.
    taken, taken_r = np.zeros((2 * n + 2, 2)), np.zeros(2 * n + 2)
    taken[0], taken[1] = robot_start, robot_goal
    taken_r[:2] = cfg.robot_radius
    for i in range(n):
        radii[i], v_pref[i] = draw_attributes(rng, cfg)
        m = 2 * i + 2  # points taken so far
        min_dist = radii[i] + taken_r[:m] + cfg.clearance
        speed = float(v_pref[i])
        for _ in range(cfg.max_tries):
            # the angle's draw, then the noise's: one stream, one call. Python floats:
            # the same IEEE products and sums, libm's cos and sin (numpy's float64 ones)
            u0, u1, u2 = rng.random(3).tolist()
            angle = u0 * 2.0 * math.pi
            p = np.array(
                [
                    cfg.circle_radius * math.cos(angle) + (u1 - 0.5) * speed,
                    cfg.circle_radius * math.sin(angle) + (u2 - 0.5) * speed,
                ]
            )
            if not too_close(p, taken[:m], min_dist) and (
                free is always_free or (free(p, radii[i]) and free(-p, radii[i]))
            ):
                break
        else:
            raise placement_error(cfg, i)
        starts[i], goals[i] = p, -p
        taken[m], taken[m + 1] = p, -p
        taken_r[m : m + 2] = radii[i]
    return assemble(rng, cfg, starts, goals, radii, v_pref)


@kernel
def _open_placement(
    rng: np.random.Generator,
    n: int,
    circle_radius: float,
    randomize: bool,
    r_lo: float,
    r_hi: float,
    v_lo: float,
    v_hi: float,
    r_fixed: float,
    v_fixed: float,
    robot_start: np.ndarray,
    robot_goal: np.ndarray,
    robot_radius: float,
    clearance: float,
    max_tries: int,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``sample``'s loop in an open scene, compiled (socnav_mj.jit; numba draws from the
    same generator, its ``random()`` NumPy's; libm's cos, sin and hypot): per human its
    attributes (``draw_attributes``), then tries of three draws each. Returns (index of
    the human that could not be placed or -1, starts, radii, v_pref); goals are -starts."""
    starts, radii, v_pref = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    taken, taken_r = np.zeros((2 * n + 2, 2)), np.zeros(2 * n + 2)
    taken[0], taken[1] = robot_start, robot_goal
    taken_r[0], taken_r[1] = robot_radius, robot_radius
    for i in range(n):
        if randomize:
            u_v, u_r = rng.random(), rng.random()
            radius, speed = r_lo + (r_hi - r_lo) * u_r, v_lo + (v_hi - v_lo) * u_v
        else:
            radius, speed = r_fixed, v_fixed
        radii[i], v_pref[i] = radius, speed
        m = 2 * i + 2  # points taken so far
        placed = False
        for _ in range(max_tries):
            u0, u1, u2 = rng.random(), rng.random(), rng.random()
            angle = u0 * 2.0 * math.pi
            x = circle_radius * math.cos(angle) + (u1 - 0.5) * speed
            y = circle_radius * math.sin(angle) + (u2 - 0.5) * speed
            clear = True
            for j in range(m):
                dx, dy = taken[j, 0] - x, taken[j, 1] - y
                if math.hypot(dx, dy) < radius + taken_r[j] + clearance:
                    clear = False
                    break
            if clear:
                placed = True
                break
        if not placed:
            return i, starts, radii, v_pref
        starts[i, 0], starts[i, 1] = x, y
        taken[m, 0], taken[m, 1], taken[m + 1, 0], taken[m + 1, 1] = x, y, -x, -y
        taken_r[m], taken_r[m + 1] = radius, radius
    return -1, starts, radii, v_pref
