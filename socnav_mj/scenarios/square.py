"""Square crossing (CrowdNav): humans cross a w x w square from one side to the other."""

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
    open_placement_args,
    place_start_goal_pairs,
    placement_error,
)


def sample(rng: np.random.Generator, cfg: ScenarioConfig, free: Free = always_free) -> Scenario:
    """Side s = +-1; start x = U(0,1)(w/2)s, y = U(-1/2,1/2)w; goal on the other side.

    Starts keep r_h + r_other + clearance from earlier starts (robot's included),
    goals from earlier goals (SPEC section 2). An open scene is placed by one compiled
    call (``_open_placement``), a scene with obstacles by ``place_start_goal_pairs``: the
    same draws, floats and generator state (tests/test_scenarios.py).
    """
    w = cfg.square_width
    if free is always_free:
        failed, starts, goals, radii, v_pref = _open_placement(
            rng, cfg.n_humans, float(w), *open_placement_args(cfg)
        )
        if failed >= 0:
            raise placement_error(cfg, failed)
        return assemble(rng, cfg, starts, goals, radii, v_pref)

    def endpoints(rng: np.random.Generator):
        side = 1.0 if rng.random() > 0.5 else -1.0

        def on(sign: float):
            def draw() -> np.ndarray:
                u0, u1 = rng.random(2).tolist()  # the two rng.random() calls, in one
                return np.array([u0 * w * 0.5 * sign, (u1 - 0.5) * w])

            return draw

        return on(side), on(-side)

    return place_start_goal_pairs(rng, cfg, free, endpoints)


@kernel
def _open_placement(
    rng: np.random.Generator,
    n: int,
    w: float,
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
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``place_start_goal_pairs`` with ``sample``'s endpoints in an open scene, compiled
    (socnav_mj.jit; numba draws from the same generator, its ``random()`` NumPy's): per
    human its attributes (``draw_attributes``), its side, then start and goal tries, each
    the same products, sums and libm ``hypot`` comparisons as ``too_close``. Returns
    (index of the human that could not be placed or -1, starts, goals, radii, v_pref)."""
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    points = np.zeros((2, n + 1, 2))  # placed starts, placed goals: the robot's first
    owner_r = np.zeros(n + 1)
    points[0, 0], points[1, 0], owner_r[0] = robot_start, robot_goal, robot_radius
    for i in range(n):
        if randomize:
            u_v, u_r = rng.random(), rng.random()
            radius, speed = r_lo + (r_hi - r_lo) * u_r, v_lo + (v_hi - v_lo) * u_v
        else:
            radius, speed = r_fixed, v_fixed
        radii[i], v_pref[i] = radius, speed
        side = 1.0 if rng.random() > 0.5 else -1.0
        for end in range(2):  # the start on this side, then the goal on the other
            sign = side if end == 0 else -side
            placed = False
            for _ in range(max_tries):
                u0, u1 = rng.random(), rng.random()
                x, y = u0 * w * 0.5 * sign, (u1 - 0.5) * w
                clear = True
                for j in range(i + 1):
                    dx, dy = points[end, j, 0] - x, points[end, j, 1] - y
                    if math.hypot(dx, dy) < radius + owner_r[j] + clearance:
                        clear = False
                        break
                if clear:
                    placed = True
                    break
            if not placed:
                return i, starts, goals, radii, v_pref
            points[end, i + 1, 0], points[end, i + 1, 1] = x, y
        starts[i], goals[i] = points[0, i + 1], points[1, i + 1]
        owner_r[i + 1] = radius
    return -1, starts, goals, radii, v_pref
