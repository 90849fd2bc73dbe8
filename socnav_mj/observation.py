"""The env's observation: a padded Dict that every RL tool can batch (NOTES: Gymnasium 1.4).

``robot`` (9): px, py, vx, vy, radius, gx, gy, v_pref, theta.
``humans`` (n_max, 5): px, py, vx, vy, radius; zeros for absent humans.
``humans_mask`` (n_max,): 1 for present humans.
``lidar`` (beams,), with ``sensors.lidar.enabled``: ranges in m, ``range`` where nothing is hit.
World frame, m, m/s, rad; float32.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from socnav_mj.config import LidarConfig
from socnav_mj.jit import kernel

ROBOT_FIELDS = ("px", "py", "vx", "vy", "radius", "gx", "gy", "v_pref", "theta")
HUMAN_FIELDS = ("px", "py", "vx", "vy", "radius")


def observation_space(
    n_max: int, n_obstacles: int = 0, lidar: LidarConfig | None = None
) -> spaces.Dict:
    """The padded Dict space; scenes with obstacles add ``obstacles`` and its mask, an
    enabled lidar its scan."""
    inf = np.float32(np.inf)
    fields = len(HUMAN_FIELDS)
    parts = {
        "robot": spaces.Box(-inf, inf, shape=(len(ROBOT_FIELDS),), dtype=np.float32),
        "humans": spaces.Box(-inf, inf, shape=(n_max, fields), dtype=np.float32),
        "humans_mask": spaces.Box(0.0, 1.0, shape=(n_max,), dtype=np.float32),
    }
    if n_obstacles:
        parts["obstacles"] = spaces.Box(-inf, inf, shape=(n_obstacles, fields), dtype=np.float32)
        parts["obstacles_mask"] = spaces.Box(0.0, 1.0, shape=(n_obstacles,), dtype=np.float32)
    if lidar is not None and lidar.enabled:
        top = np.float32(lidar.range)
        parts["lidar"] = spaces.Box(0.0, top, shape=(lidar.beams,), dtype=np.float32)
    return spaces.Dict(parts)


def lidar_reading(
    distances: np.ndarray, cfg: LidarConfig, rng: np.random.Generator | None
) -> np.ndarray:
    """The scan the robot reads from true distances (inf: no hit): clipped to the range,
    with ``noise_std`` Gaussian noise and ``dropout`` lost returns drawn from ``rng``."""
    d = np.minimum(distances, cfg.range)
    if rng is not None and cfg.noise_std > 0:
        hit = d < cfg.range
        d = np.where(hit, np.clip(d + rng.normal(0.0, cfg.noise_std, d.shape), 0.0, cfg.range), d)
    if rng is not None and cfg.dropout > 0:
        d = np.where(rng.random(d.shape) < cfg.dropout, cfg.range, d)
    return d.astype(np.float32)


@kernel
def agent_entries(
    robot_pos: np.ndarray,
    robot_vel: np.ndarray,
    robot_radius: float,
    robot_goal: np.ndarray,
    robot_v_pref: float,
    theta: float,
    human_pos: np.ndarray,
    human_vel: np.ndarray,
    human_radii: np.ndarray,
    n_max: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``make_observation``'s robot (9,), humans (n_max, 5) and mask (n_max,) float32
    arrays, every human present, in one compiled call (socnav_mj.jit): float32 rounding as
    numpy's assignment (round to nearest), zeros for the empty slots."""
    robot = np.empty(len(ROBOT_FIELDS), dtype=np.float32)
    robot[0], robot[1] = robot_pos[0], robot_pos[1]
    robot[2], robot[3] = robot_vel[0], robot_vel[1]
    robot[4], robot[5], robot[6] = robot_radius, robot_goal[0], robot_goal[1]
    robot[7], robot[8] = robot_v_pref, theta
    humans = np.zeros((n_max, len(HUMAN_FIELDS)), dtype=np.float32)
    mask = np.zeros(n_max, dtype=np.float32)
    for i in range(len(human_radii)):
        humans[i, 0], humans[i, 1] = human_pos[i, 0], human_pos[i, 1]
        humans[i, 2], humans[i, 3] = human_vel[i, 0], human_vel[i, 1]
        humans[i, 4] = human_radii[i]
        mask[i] = 1.0
    return robot, humans, mask


def make_observation(
    robot_pos: np.ndarray,
    robot_vel: np.ndarray,
    robot_radius: float,
    robot_goal: np.ndarray,
    robot_v_pref: float,
    theta: float,
    human_pos: np.ndarray,
    human_vel: np.ndarray,
    human_radii: np.ndarray,
    n_max: int,
    *,
    obstacle_points: np.ndarray | None = None,
    obstacle_radius: float = 0.0,
    lidar: np.ndarray | None = None,
    visible: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Fresh arrays every call. Humans (N, 2) / (N,) for the N present humans, N <= n_max;
    ``visible`` (N,) bool hides some of them (mask 0, zeros; socnav_mj.sensing);
    ``obstacle_points`` (W, 2) become static entries (px, py, 0, 0, obstacle_radius): the
    wall's contact margin, within which a robot collides."""
    n = len(human_radii)
    robot, humans, mask = agent_entries(
        robot_pos, robot_vel, robot_radius, robot_goal, robot_v_pref, theta,
        human_pos, human_vel, human_radii, n_max,
    )  # fmt: skip
    if visible is not None:
        mask[:n] = visible
        humans[:n][~visible] = 0.0
    out = {"robot": robot, "humans": humans, "humans_mask": mask}
    if obstacle_points is not None:
        obstacles = np.zeros((len(obstacle_points), len(HUMAN_FIELDS)), dtype=np.float32)
        obstacles[:, 0:2] = obstacle_points
        obstacles[:, 4] = obstacle_radius
        out["obstacles"] = obstacles
        out["obstacles_mask"] = np.ones(len(obstacle_points), dtype=np.float32)
    if lidar is not None:
        out["lidar"] = lidar
    return out


def make_observations(
    robot_pos: np.ndarray,
    robot_vel: np.ndarray,
    robot_radius: np.ndarray,
    robot_goal: np.ndarray,
    robot_v_pref: np.ndarray,
    theta: np.ndarray,
    human_pos: np.ndarray,
    human_vel: np.ndarray,
    human_radii: np.ndarray,
    perceived: np.ndarray,
    *,
    obstacle_points: np.ndarray | None = None,
    obstacle_radius: float = 0.0,
    lidar: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """``make_observation`` of B worlds at once, each entry with a leading B axis: the
    same float32 values world by world. Humans are (B, n_max, ...) slots; ``perceived``
    (B, n_max) bool marks the present (and perceived) ones, the others read zeros."""
    b, n_max = perceived.shape
    robot = np.empty((b, len(ROBOT_FIELDS)), dtype=np.float32)
    robot[:, 0:2] = robot_pos
    robot[:, 2:4] = robot_vel
    robot[:, 4] = robot_radius
    robot[:, 5:7] = robot_goal
    robot[:, 7] = robot_v_pref
    robot[:, 8] = theta
    humans = np.zeros((b, n_max, len(HUMAN_FIELDS)), dtype=np.float32)
    humans[:, :, 0:2] = human_pos
    humans[:, :, 2:4] = human_vel
    humans[:, :, 4] = human_radii
    humans[~perceived] = 0.0
    out = {"robot": robot, "humans": humans, "humans_mask": perceived.astype(np.float32)}
    if obstacle_points is not None:
        w = obstacle_points.shape[1]
        obstacles = np.zeros((b, w, len(HUMAN_FIELDS)), dtype=np.float32)
        obstacles[:, :, 0:2] = obstacle_points
        obstacles[:, :, 4] = obstacle_radius
        out["obstacles"] = obstacles
        out["obstacles_mask"] = np.ones((b, w), dtype=np.float32)
    if lidar is not None:
        out["lidar"] = lidar
    return out
