"""Static obstacles as planar geometry (numpy only): boxes and vertical cylinders.

Crowd models (RVO2 polygons, Social Force boundary points), scenario samplers and
metrics use these; ``socnav_mj.world.scene`` extracts them from a compiled scene.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from socnav_mj.types import ObstacleKind

CYLINDER_SIDES = 16


@dataclass(frozen=True)
class Obstacle:
    """A static planar obstacle. Box: ``half`` = (hx, hy), rotated by ``yaw``; cylinder:
    ``half`` = (r, r). Lengths in m, world frame."""

    name: str
    kind: ObstacleKind
    center: tuple[float, float]
    half: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", ObstacleKind(self.kind))

    def _frame(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.asarray(self.center), np.array([[c, -s], [s, c]])

    def polygon(self) -> np.ndarray:
        """Counter-clockwise vertices (M, 2): a rectangle, or a polygon circumscribing the
        cylinder (so ORCA never lets an agent cut its corners)."""
        centre, rot = self._frame()
        if self.kind == ObstacleKind.BOX:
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
        if self.kind == ObstacleKind.CYLINDER:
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
        if self.kind == ObstacleKind.CYLINDER:
            return np.linalg.norm(p, axis=1) - self.half[0]
        q = np.abs(p) - np.asarray(self.half)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(np.max(q, axis=1), 0.0)


def obstacle_distances(
    obstacles: Sequence[Obstacle] | ObstacleSet, points: np.ndarray
) -> np.ndarray:
    """(K,) smallest signed distance from each point to any obstacle (+inf if none)."""
    obs = obstacles if isinstance(obstacles, ObstacleSet) else ObstacleSet(obstacles)
    return obs.distances(points)


def rvo_polygons(obstacles: Sequence[Obstacle], grow: float = 0.0) -> list[np.ndarray]:
    """The union of the obstacles' polygons in RVO2's convention (vertices (M, 2)):
    every outline counter-clockwise, every enclosed free region (a room ringed by walls)
    clockwise, as RVO2 wants a bounding obstacle. Walls that touch or overlap merge into
    one outline, so RVO2 builds no ORCA lines for edges hidden inside other walls: the
    same occupied region, ~1.4x cheaper for a ring of 20 walls (bench/bench_scene.py).
    ``grow`` (m) widens every polygon first (mitred corners: a box stays a box), so an
    agent that ORCA keeps off the grown outline keeps that distance from the real one."""
    if not obstacles:
        return []
    import shapely
    from shapely.geometry.polygon import orient

    shapes = [shapely.Polygon(o.polygon()) for o in obstacles]
    if grow > 0:
        shapes = [s.buffer(grow, join_style="mitre") for s in shapes]
    merged = shapely.union_all(shapes)
    merged = merged.simplify(1e-9, preserve_topology=True)  # drop collinear vertices
    out = []
    for part in getattr(merged, "geoms", [merged]):
        part = orient(part, sign=1.0)  # exterior counter-clockwise, holes clockwise
        out.append(np.asarray(part.exterior.coords)[:-1])
        out.extend(np.asarray(ring.coords)[:-1] for ring in part.interiors)
    return out


def always_free(point: np.ndarray, radius: float) -> bool:
    return True


class ObstacleSet:
    """All obstacles of a layout as arrays, for vectorized nearest points and distances.

    Boxes and cylinders are handled in two batches; results keep the order of
    ``obstacles``. Shapes: points (K, 2) -> nearest (K, W, 2), distances (K,).
    """

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        self.obstacles = list(obstacles)
        kinds = [o.kind for o in self.obstacles]
        self.box = np.array([i for i, k in enumerate(kinds) if k == ObstacleKind.BOX], int)
        self.cyl = np.array([i for i, k in enumerate(kinds) if k == ObstacleKind.CYLINDER], int)
        self.centre = np.array([o.center for o in self.obstacles], float).reshape(-1, 2)
        self.half = np.array([o.half for o in self.obstacles], float).reshape(-1, 2)
        yaw = np.array([o.yaw for o in self.obstacles], float)
        # per-kind copies, so a query does no fancy indexing (this runs every env step)
        b = self.box
        self._bc, self._bh = self.centre[b], self.half[b]
        self._cos, self._sin = np.cos(yaw[b]), np.sin(yaw[b])
        self._cc, self._cr = self.centre[self.cyl], self.half[self.cyl, 0]
        # boxes as complex numbers: a rotation is one multiplication
        self._zc = self._bc[:, 0] + 1j * self._bc[:, 1]
        self._zrot = self._cos + 1j * self._sin
        self._zrot_inv = self._zrot.conj()
        self._hx, self._hy = self._bh[:, 0].copy(), self._bh[:, 1].copy()
        self._neg_hx, self._neg_hy = -self._hx, -self._hy
        self._boxes_only = len(b) == len(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def kernel_arrays(self) -> tuple[np.ndarray, ...]:
        """The boxes' centres, half sizes, cos and sin of yaw and the cylinders' centres
        and radii, contiguous, for compiled code (socnav_mj.scenarios.placement)."""
        parts = (self._bc, self._bh, self._cos, self._sin, self._cc, self._cr)
        return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in parts)

    def _box_local(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K, B) x and y of every point in every box's own frame."""
        rx = points[:, None, 0] - self._bc[None, :, 0]
        ry = points[:, None, 1] - self._bc[None, :, 1]
        return rx * self._cos + ry * self._sin, ry * self._cos - rx * self._sin

    def nearest(self, points: np.ndarray) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, float))
        out = np.empty((len(points), len(self), 2))
        if len(self.box):
            z = (points[:, 0] + 1j * points[:, 1])[:, None]
            local = (z - self._zc) * self._zrot_inv  # (K, B) in each box's frame
            px, py = local.real, local.imag
            hx, hy = self._hx, self._hy
            lx = np.minimum(np.maximum(px, self._neg_hx), hx)
            ly = np.minimum(np.maximum(py, self._neg_hy), hy)
            inside = (lx == px) & (ly == py)  # clipping moved nothing: on or inside the box
            if inside.any():  # a point inside goes to the closest face
                to_x = (hx - np.abs(px)) <= (hy - np.abs(py))
                lx = np.where(inside & to_x, np.copysign(hx, px), lx)
                ly = np.where(inside & ~to_x, np.copysign(hy, py), ly)
            world = self._zc + (lx + 1j * ly) * self._zrot
            if self._boxes_only:  # a room of walls: write in place
                out.view(np.complex128)[..., 0] = world
            else:
                out[:, self.box, 0], out[:, self.box, 1] = world.real, world.imag
        if len(self.cyl):
            rel = points[:, None, :] - self._cc[None]
            n = np.linalg.norm(rel, axis=-1, keepdims=True)
            unit = np.where(n > 1e-12, rel / np.maximum(n, 1e-12), np.array([1.0, 0.0]))
            out[:, self.cyl] = self._cc[None] + unit * self._cr[None, :, None]
        return out

    def distances(self, points: np.ndarray) -> np.ndarray:
        """(K,) smallest signed distance to any obstacle (negative inside; +inf if none)."""
        points = np.atleast_2d(np.asarray(points, float))
        best = np.full(len(points), np.inf)
        if len(self.box):
            px, py = self._box_local(points)
            qx, qy = np.abs(px) - self._bh[:, 0], np.abs(py) - self._bh[:, 1]
            d = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
            d += np.minimum(np.maximum(qx, qy), 0.0)
            best = np.minimum(best, d.min(axis=1))
        if len(self.cyl):
            rel = points[:, None, :] - self._cc[None]
            d = np.hypot(rel[..., 0], rel[..., 1]) - self._cr[None]
            best = np.minimum(best, d.min(axis=1))
        return best
