"""Routes around obstacles for the crowd's humans (``crowd.routes``, on by default).

ORCA and Social Force are local models: each human heads straight for its goal, so a wall
between a human and its goal holds it there (in Doorway, where every goal is in the other
room, 65 of 120 ORCA humans never got through the door). With routes, a human whose goal
is hidden heads for the first waypoint of its shortest path around the obstacles: a
visibility graph over waypoints ``CORNER_OFFSET`` out from the obstacles' corners, its
node-to-node distances found once per layout. Its steering target lies along that
direction at the path length still to walk, so ORCA's slowdown near the goal and Social
Force's driving term see the distance left, not the waypoint's. A human who sees its goal,
and every human of an open scene, steers for the goal itself: open scenes are unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from socnav_mj.jit import kernel
from socnav_mj.obstacles import Obstacle

CORNER_OFFSET = 0.5
"""Waypoints sit this far (m) out from the obstacles' corners (mitred): room for a human
of radius up to ~0.45 m to pass the corner."""
SIGHT_CLEARANCE = 0.25
"""A line of sight keeps this far (m) from every obstacle: less than a human's radius, so
a human's centre is never inside that band, more than zero so no route grazes a wall."""


class Routes:
    """The waypoints and their distances for one obstacle layout."""

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        import shapely

        shapes = [shapely.Polygon(o.polygon()) for o in obstacles]
        sight = shapely.union_all([s.buffer(SIGHT_CLEARANCE, join_style="mitre") for s in shapes])
        corners = shapely.union_all([s.buffer(CORNER_OFFSET, join_style="mitre") for s in shapes])
        self.edges = _ring_edges(sight)
        nodes = np.unique(_ring_vertices(corners).round(9), axis=0)  # rings share vertices
        free = ~shapely.covers(sight, shapely.points(nodes)) if len(nodes) else np.zeros(0, bool)
        self.nodes = np.ascontiguousarray(nodes[free])
        self.paths = _node_paths(self.nodes, self.edges)

    def goal_distances(self, goals: np.ndarray) -> np.ndarray:
        """(N, K): each waypoint's shortest path length to each of ``goals`` (N, 2), inf
        where none (an episode's constant: the env calls this at reset)."""
        out = np.empty((len(goals), len(self.nodes)))
        _goal_distances(np.asarray(goals, float), self.nodes, self.edges, self.paths, out)
        return out

    def steer(
        self, pos: np.ndarray, goals: np.ndarray, dist: np.ndarray, active: np.ndarray
    ) -> np.ndarray:
        """Steering targets (H, 2) of humans at ``pos`` (H, 2) with ``goals`` (H, 2),
        ``dist`` their goal_distances (H, K), ``active`` (H,) bool (others keep their goal)."""
        out = np.empty_like(goals)
        steer(pos, goals, dist, active, self.nodes, self.edges, out)
        return out


def _ring_edges(region) -> np.ndarray:
    """Every boundary segment (E, 4: ax, ay, bx, by) of a (multi)polygon's rings."""
    out = []
    for ring in _rings(region):
        xy = np.asarray(ring.coords)
        out.append(np.hstack([xy[:-1], xy[1:]]))
    return np.ascontiguousarray(np.vstack(out)) if out else np.zeros((0, 4))


def _ring_vertices(region) -> np.ndarray:
    """Every vertex (K, 2) of a (multi)polygon's rings (each ring's closing point once)."""
    out = [np.asarray(ring.coords)[:-1] for ring in _rings(region)]
    return np.vstack(out) if out else np.zeros((0, 2))


def _rings(region) -> list:
    rings = []
    for part in getattr(region, "geoms", [region]):
        if part.is_empty:
            continue
        rings.append(part.exterior)
        rings.extend(part.interiors)
    return rings


def _node_paths(nodes: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(K, K) shortest path lengths over the waypoints' visibility graph (Floyd-Warshall)."""
    k = len(nodes)
    paths = np.full((k, k), np.inf)
    _sight_lengths(nodes, edges, paths)
    for m in range(k):
        paths = np.minimum(paths, paths[:, m : m + 1] + paths[m : m + 1, :])
    return paths


@kernel
def clear(px: float, py: float, qx: float, qy: float, edges: np.ndarray) -> bool:
    """Whether the segment p-q meets no boundary segment of the sight region. Touching
    counts as meeting (a line through an outline's corner goes through the obstacle as
    often as past it, by rounding): p and q themselves lie outside the region, so a touch
    is always between them."""
    for e in range(edges.shape[0]):
        ax, ay, bx, by = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        d1 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        d2 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
        if d1 * d2 > 0.0:
            continue
        d3 = (qx - px) * (ay - py) - (qy - py) * (ax - px)
        d4 = (qx - px) * (by - py) - (qy - py) * (bx - px)
        if d3 * d4 > 0.0:
            continue
        if d1 == 0.0 and d2 == 0.0:  # on one line: they meet only where they overlap
            if max(min(px, qx), min(ax, bx)) > min(max(px, qx), max(ax, bx)):
                continue
            if max(min(py, qy), min(ay, by)) > min(max(py, qy), max(ay, by)):
                continue
        return False
    return True


@kernel
def _sight_lengths(nodes: np.ndarray, edges: np.ndarray, paths: np.ndarray) -> None:
    """paths[a, b]: the straight length between waypoints a and b that see each other."""
    k = nodes.shape[0]
    for a in range(k):
        paths[a, a] = 0.0
        for b in range(a + 1, k):
            if clear(nodes[a, 0], nodes[a, 1], nodes[b, 0], nodes[b, 1], edges):
                d = math.hypot(nodes[a, 0] - nodes[b, 0], nodes[a, 1] - nodes[b, 1])
                paths[a, b] = d
                paths[b, a] = d


@kernel
def _goal_distances(
    goals: np.ndarray, nodes: np.ndarray, edges: np.ndarray, paths: np.ndarray, out: np.ndarray
) -> None:
    """out[i, k]: waypoint k's shortest path to goal i (via the waypoints that see it)."""
    n, k = goals.shape[0], nodes.shape[0]
    for i in range(n):
        for a in range(k):
            out[i, a] = np.inf
        for m in range(k):
            gx, gy = goals[i, 0], goals[i, 1]
            if not clear(nodes[m, 0], nodes[m, 1], gx, gy, edges):
                continue
            last = math.hypot(nodes[m, 0] - gx, nodes[m, 1] - gy)
            for a in range(k):
                via = paths[a, m] + last
                if via < out[i, a]:
                    out[i, a] = via


@kernel
def steer(
    pos: np.ndarray,
    goals: np.ndarray,
    dist: np.ndarray,
    active: np.ndarray,
    nodes: np.ndarray,
    edges: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[i]: goal i where it is in sight (or human i inactive, or no route found), else
    a point towards the first waypoint of the shortest route at the route's length."""
    for i in range(pos.shape[0]):
        px, py, gx, gy = pos[i, 0], pos[i, 1], goals[i, 0], goals[i, 1]
        out[i, 0], out[i, 1] = gx, gy
        if not active[i] or clear(px, py, gx, gy, edges):
            continue
        # the shortest route's first waypoint: the nearest (by route length) one in sight,
        # so sight lines are tested in that order and only until one is clear
        k_all = nodes.shape[0]
        hops = np.empty(k_all)
        lengths = np.empty(k_all)
        for k in range(k_all):
            hops[k] = math.hypot(nodes[k, 0] - px, nodes[k, 1] - py)
            lengths[k] = hops[k] + dist[i, k]
        best, first, hop = np.inf, -1, 0.0
        for k in np.argsort(lengths, kind="mergesort"):
            if not lengths[k] < np.inf:
                break
            if clear(px, py, nodes[k, 0], nodes[k, 1], edges):
                best, first, hop = lengths[k], k, hops[k]
                break
        if first >= 0 and hop > 1e-9:
            scale = best / hop
            out[i, 0] = px + (nodes[first, 0] - px) * scale
            out[i, 1] = py + (nodes[first, 1] - py) * scale
