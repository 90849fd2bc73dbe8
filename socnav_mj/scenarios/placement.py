"""Compiled placement: the samplers' try-and-reject loops in one call each (issue 17).

A reset places every human by drawing candidate points until one keeps its clearance
from the points already taken and, in a scene with obstacles, from every obstacle; a
furnished room takes thousands of tries, which as Python loops cost more than the
episode's steps. Here each loop is one numba call (socnav_mj.jit) that draws from the
same generator (numba's ``random()`` is NumPy's), in the same order, with the same
products, sums and libm ``cos``, ``sin`` and ``hypot``: the same scenario and generator
state as the samplers' Python loops, which still place around any other ``free``
predicate (tests/test_scenarios.py holds the two to each other).

The clearance test lives here too (``clearance_check``, ``_min_distance``), beside the
kernels that call it: numba's disk cache checks only a kernel's own source file.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from socnav_mj.jit import kernel
from socnav_mj.obstacles import Obstacle, ObstacleSet, always_free

_EMPTY = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros((0, 2)), np.zeros(0)
NO_REGIONS = np.zeros((2, 4))
"""``pairs_placement``'s regions for a square crossing (unused there)."""


class Clearance:
    """free(point, radius): the disc keeps ``clearance`` from every obstacle (one compiled
    call, ``_min_distance``: ObstacleSet.distances' floats). ``arrays`` are the obstacles
    in the form the placement kernels take."""

    def __init__(self, obstacles: Sequence[Obstacle], clearance: float) -> None:
        self.arrays = ObstacleSet(obstacles).kernel_arrays()
        self.clearance = float(clearance)

    def __call__(self, point: np.ndarray, radius: float) -> bool:
        x, y = float(point[0]), float(point[1])
        return _min_distance(x, y, *self.arrays) > radius + self.clearance


def clearance_check(
    obstacles: Sequence[Obstacle], clearance: float
) -> Callable[[np.ndarray, float], bool]:
    """The samplers' ``free`` predicate: ``always_free`` without obstacles, else a
    ``Clearance`` (~60 us a point as ObstacleSet's numpy form, ~1 us compiled)."""
    return Clearance(obstacles, clearance) if len(obstacles) else always_free


def obstacle_args(free: Callable[[np.ndarray, float], bool]) -> tuple | None:
    """What the placement kernels take after the sampler's own arguments for ``free``:
    the obstacle arrays and the clearance (none for ``always_free``); None for any other
    predicate, which the samplers' Python loops call."""
    if free is always_free:
        return _EMPTY, 0.0
    if isinstance(free, Clearance):
        return free.arrays, free.clearance
    return None


@kernel
def _min_distance(
    x: float,
    y: float,
    box_centre: np.ndarray,
    box_half: np.ndarray,
    box_cos: np.ndarray,
    box_sin: np.ndarray,
    cyl_centre: np.ndarray,
    cyl_radius: np.ndarray,
) -> float:
    """``ObstacleSet.distances`` of one point, the same operations in the same order
    (the boxes' cos and sin are numpy's, passed in; libm's hypot, as numpy's); +inf
    without obstacles."""
    best = math.inf
    for j in range(box_centre.shape[0]):
        rx, ry = x - box_centre[j, 0], y - box_centre[j, 1]
        px = rx * box_cos[j] + ry * box_sin[j]
        py = ry * box_cos[j] - rx * box_sin[j]
        qx, qy = abs(px) - box_half[j, 0], abs(py) - box_half[j, 1]
        d = math.hypot(max(qx, 0.0), max(qy, 0.0))
        d += min(max(qx, qy), 0.0)
        best = min(best, d)
    for j in range(cyl_centre.shape[0]):
        best = min(best, math.hypot(x - cyl_centre[j, 0], y - cyl_centre[j, 1]) - cyl_radius[j])
    return best


@kernel
def _attributes(rng: np.random.Generator, randomize: bool, attributes: np.ndarray) -> tuple:
    """``draw_attributes``: (radius, v_pref), drawn (v_pref's draw first) or fixed;
    ``attributes``: r_lo, r_hi, v_lo, v_hi, r_fixed, v_fixed."""
    if randomize:
        u_v, u_r = rng.random(), rng.random()
        r_lo, r_hi, v_lo, v_hi = attributes[0], attributes[1], attributes[2], attributes[3]
        return r_lo + (r_hi - r_lo) * u_r, v_lo + (v_hi - v_lo) * u_v
    return attributes[4], attributes[5]


@kernel
def _clear(
    x: float, y: float, points: np.ndarray, radii: np.ndarray, count: int, radius: float,
    clearance: float,
) -> bool:  # fmt: skip
    """Not ``too_close``: (x, y) keeps radius + radii[j] + clearance from each of the first
    ``count`` points (libm's hypot, as numpy's)."""
    for j in range(count):
        if math.hypot(points[j, 0] - x, points[j, 1] - y) < radius + radii[j] + clearance:
            return False
    return True


@kernel
def _free(x: float, y: float, room: float, obstacles: tuple) -> bool:
    """``Clearance``'s test: (x, y) lies farther than ``room`` from every obstacle."""
    if obstacles[0].shape[0] + obstacles[4].shape[0] == 0:
        return True
    return _min_distance(x, y, *obstacles) > room


@kernel
def circle_placement(
    rng: np.random.Generator,
    n: int,
    circle_radius: float,
    common: tuple,
    obstacles: tuple,
    obstacle_clearance: float,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """socnav_mj.scenarios.circle.sample's loop: per human its attributes, then tries of
    three draws each until a start and its antipode (the goal) keep their clearance from
    the points taken and from the obstacles. Returns (index of the human that could not
    be placed or -1, starts, radii, v_pref); goals are -starts. ``common``: base.placement_args."""
    randomize, attributes, robot_start, robot_goal, robot_radius, clearance, max_tries = common
    starts, radii, v_pref = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    taken, taken_r = np.zeros((2 * n + 2, 2)), np.zeros(2 * n + 2)
    taken[0], taken[1] = robot_start, robot_goal
    taken_r[0], taken_r[1] = robot_radius, robot_radius
    for i in range(n):
        radius, speed = _attributes(rng, randomize, attributes)
        radii[i], v_pref[i] = radius, speed
        m = 2 * i + 2  # points taken so far
        room = radius + obstacle_clearance
        placed = False
        for _ in range(max_tries):
            u0, u1, u2 = rng.random(), rng.random(), rng.random()
            angle = u0 * 2.0 * math.pi
            x = circle_radius * math.cos(angle) + (u1 - 0.5) * speed
            y = circle_radius * math.sin(angle) + (u2 - 0.5) * speed
            if (
                _clear(x, y, taken, taken_r, m, radius, clearance)
                and _free(x, y, room, obstacles)
                and _free(-x, -y, room, obstacles)
            ):
                placed = True
                break
        if not placed:
            return i, starts, radii, v_pref
        starts[i, 0], starts[i, 1] = x, y
        taken[m, 0], taken[m, 1], taken[m + 1, 0], taken[m + 1, 1] = x, y, -x, -y
        taken_r[m], taken_r[m + 1] = radius, radius
    return -1, starts, radii, v_pref


@kernel
def pairs_placement(
    rng: np.random.Generator,
    n: int,
    square_width: float,
    regions: np.ndarray,
    common: tuple,
    obstacles: tuple,
    obstacle_clearance: float,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """socnav_mj.scenarios.base.place_start_goal_pairs with square.sample's endpoints
    (``square_width`` > 0) or flow.sample's (``regions`` (2, 4): A's and B's x0, x1, y0,
    y1): per human its attributes, its side or direction, then start and goal tries, each
    clear of the points placed at that end and of the obstacles. Returns (index of the
    human that could not be placed or -1, starts, goals, radii, v_pref). ``common``:
    base.placement_args."""
    randomize, attributes, robot_start, robot_goal, robot_radius, clearance, max_tries = common
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    points = np.zeros((2, n + 1, 2))  # placed starts, placed goals: the robot's first
    owner_r = np.zeros(n + 1)
    points[0, 0], points[1, 0], owner_r[0] = robot_start, robot_goal, robot_radius
    square, w = square_width > 0.0, square_width
    for i in range(n):
        radius, speed = _attributes(rng, randomize, attributes)
        radii[i], v_pref[i] = radius, speed
        room = radius + obstacle_clearance
        # square: a side for the start (the goal's is the other); flow: A -> B or B -> A
        coin = rng.random()
        side = 1.0 if coin > 0.5 else -1.0
        first = 0 if coin < 0.5 else 1
        for end in range(2):  # the start, then the goal
            sign = side if end == 0 else -side
            box = regions[first if end == 0 else 1 - first]
            placed = False
            for _ in range(max_tries):
                u0, u1 = rng.random(), rng.random()
                if square:
                    x, y = u0 * w * 0.5 * sign, (u1 - 0.5) * w
                else:  # base.uniform: low + (high - low) * u
                    x, y = box[0] + (box[1] - box[0]) * u0, box[2] + (box[3] - box[2]) * u1
                if _clear(x, y, points[end], owner_r, i + 1, radius, clearance) and _free(
                    x, y, room, obstacles
                ):
                    placed = True
                    break
            if not placed:
                return i, starts, goals, radii, v_pref
            points[end, i + 1, 0], points[end, i + 1, 1] = x, y
        starts[i], goals[i] = points[0, i + 1], points[1, i + 1]
        owner_r[i + 1] = radius
    return -1, starts, goals, radii, v_pref
