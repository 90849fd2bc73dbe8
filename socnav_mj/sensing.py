"""Which humans the robot perceives: a field of view about its heading, a range, and
occlusion by obstacles and other humans (numpy; the rays come from socnav_mj.world.rays).
"""

from __future__ import annotations

import math

import numpy as np

from socnav_mj.config import SensorsConfig
from socnav_mj.types import LidarFrame
from socnav_mj.world.rays import RayCaster


def lidar_reference(
    frame: LidarFrame, robot: np.ndarray, goal: np.ndarray, heading: float
) -> float:
    """The world angle (rad) the lidar's beam offsets are measured from (``frame``): 0, the
    robot's ``heading``, or the direction from ``robot`` (2,) to ``goal`` (2,) (the x-axis
    of CrowdNav's robot frame, which RobotFrame's rows use)."""
    if frame == LidarFrame.HEADING:
        return float(heading)
    if frame == LidarFrame.GOAL:
        return math.atan2(float(goal[1]) - float(robot[1]), float(goal[0]) - float(robot[0]))
    return 0.0


def in_view(
    robot: np.ndarray, heading: float, humans: np.ndarray, cfg: SensorsConfig
) -> np.ndarray:
    """(N,) bool: humans (N, 2) whose centre lies within the field of view about
    ``heading`` (rad) and within the range of the robot's centre (2,)."""
    rel = humans - robot
    ok = np.ones(len(humans), dtype=bool)
    if cfg.fov_deg < 360:
        off = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - heading)))
        ok &= np.abs(off) <= np.radians(cfg.fov_deg) / 2 + 1e-12
    if cfg.range is not None:
        ok &= np.hypot(rel[:, 0], rel[:, 1]) <= cfg.range
    return ok


def unoccluded(first_hit: np.ndarray, agents: np.ndarray) -> np.ndarray:
    """(N,) bool: the ray towards each human's centre first hit that human (``first_hit``:
    the agent index each ray hit, -1 for an obstacle or nothing; ``agents``: the humans'
    agent indices)."""
    return first_hit == agents


def perceived(
    robot: np.ndarray,
    heading: float,
    humans: np.ndarray,
    cfg: SensorsConfig,
    caster: RayCaster | None,
) -> np.ndarray | None:
    """(N,) bool of the humans (N, 2) the robot at ``robot`` (2,) perceives, or None when
    it perceives everyone (the default). Occlusion casts one ray per human with ``caster``
    (the robot is agent 0, the humans agents 1..N) and keeps those it hits first."""
    if not cfg.partial:
        return None
    seen = in_view(robot, heading, humans, cfg)
    if cfg.occlusion and len(humans):
        rel = humans - robot
        angles = np.arctan2(rel[:, 1], rel[:, 0])
        reach = float(np.hypot(rel[:, 0], rel[:, 1]).max()) + 1.0
        _, who = caster.cast(0, angles, cfg.lidar.height, reach)
        seen &= unoccluded(who, np.arange(1, len(humans) + 1))
    return seen
