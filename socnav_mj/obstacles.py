"""Static obstacles as planar geometry (numpy only): boxes and vertical cylinders.

Crowd models (RVO2 polygons, Social Force boundary points), scenario samplers and
metrics use these; ``socnav_mj.world.scene`` extracts them from a compiled scene.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

CYLINDER_SIDES = 16


@dataclass(frozen=True)
class Obstacle:
    """A static planar obstacle. Box: ``half`` = (hx, hy), rotated by ``yaw``; cylinder:
    ``half`` = (r, r). Lengths in m, world frame."""

    name: str
    kind: str
    center: tuple[float, float]
    half: tuple[float, float]
    yaw: float = 0.0

    def _frame(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.asarray(self.center), np.array([[c, -s], [s, c]])

    def polygon(self) -> np.ndarray:
        """Counter-clockwise vertices (M, 2): a rectangle, or a polygon circumscribing the
        cylinder (so ORCA never lets an agent cut its corners)."""
        centre, rot = self._frame()
        if self.kind == "box":
            hx, hy = self.half
            local = np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
        else:
            r = self.half[0] / math.cos(math.pi / CYLINDER_SIDES)
            a = np.arange(CYLINDER_SIDES) * 2 * math.pi / CYLINDER_SIDES
            local = r * np.stack([np.cos(a), np.sin(a)], axis=1)
        return centre + local @ rot.T

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Nearest boundary point (K, 2) of the obstacle to each of ``points`` (K, 2)."""
        centre, rot = self._frame()
        p = (np.asarray(points, float) - centre) @ rot
        if self.kind == "cylinder":
            r = self.half[0]
            n = np.linalg.norm(p, axis=1, keepdims=True)
            local = np.where(n > 1e-12, p / np.maximum(n, 1e-12), [[1.0, 0.0]]) * r
        else:
            h = np.asarray(self.half)
            local = np.clip(p, -h, h)
            inside = np.all(np.abs(p) < h, axis=1)
            if inside.any():  # push to the closest face
                gap = h - np.abs(p[inside])
                axis = np.argmin(gap, axis=1)
                q = p[inside].copy()
                rows = np.arange(len(q))
                q[rows, axis] = np.sign(q[rows, axis] + 1e-300) * h[axis]
                local[inside] = q
        return centre + local @ rot.T

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (K,) in m from ``points`` to the obstacle (negative inside)."""
        centre, rot = self._frame()
        p = (np.asarray(points, float) - centre) @ rot
        if self.kind == "cylinder":
            return np.linalg.norm(p, axis=1) - self.half[0]
        q = np.abs(p) - np.asarray(self.half)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(np.max(q, axis=1), 0.0)


def obstacle_distances(obstacles: Sequence[Obstacle], points: np.ndarray) -> np.ndarray:
    """(K,) smallest signed distance from each point to any obstacle (+inf if none)."""
    points = np.atleast_2d(points)
    if not obstacles:
        return np.full(len(points), np.inf)
    return np.min([o.distance(points) for o in obstacles], axis=0)


def nearest_points(obstacles: Sequence[Obstacle], points: np.ndarray) -> np.ndarray:
    """(K, W, 2) nearest point of each of W obstacles to each of K points."""
    points = np.atleast_2d(points)
    if not obstacles:
        return np.zeros((len(points), 0, 2))
    return np.stack([o.nearest(points) for o in obstacles], axis=1)


def always_free(point: np.ndarray, radius: float) -> bool:
    return True


def clearance_check(
    obstacles: Sequence[Obstacle], clearance: float
) -> Callable[[np.ndarray, float], bool]:
    """A predicate free(point, radius): the disc keeps ``clearance`` from every obstacle."""
    if not obstacles:
        return always_free
    obstacles = list(obstacles)

    def free(point: np.ndarray, radius: float) -> bool:
        return bool(obstacle_distances(obstacles, point)[0] > radius + clearance)

    return free
