"""The field's social-navigation metrics of one episode, from a recorded trajectory (numpy).

Definitions follow the evaluation guidelines of Francis et al. 2023 ("Principles and
Guidelines for Evaluating Social Robot Navigation Algorithms", their metric table) and
SocNavBench (Biswas et al. 2022); where those leave a choice open, it is stated here.

* path efficiency: straight-line distance from the start to where the path ended / path
  length (1 = a straight run); reported over successful episodes, which end within the
  robot's radius of the goal (so the start-goal distance would exceed 1 on a straight run).
* path irregularity (rad/m): total absolute turning of the robot's direction of motion
  per metre of path (steps shorter than 1 mm carry no direction).
* speed: mean robot speed over the episode's control steps, m/s.
* RMS acceleration (m/s^2) and jerk (m/s^3): from the physics-rate position trace;
  velocity by finite differences, smoothed with a centred moving average of
  ``SMOOTH_S`` seconds before each further difference (the actuators change velocity in
  ~0.1 s; unsmoothed second differences of a 0.025 s trace are dominated by those edges).
* intimate / personal space: share of control steps in which some human's surface came
  closer than 0.45 m / 1.2 m (Hall's proxemic zones, as Francis et al. use them).
* minimum time to collision (s): over every recorded state and human, the first time the
  two discs would touch if both kept their current velocities (inf if never).
* human disturbance: mean absolute speed change (m/s^2) and heading rate (rad/s) of humans
  within ``NEAR`` m of the robot (centre distance) versus those farther away, per step.
"""

from __future__ import annotations

import numpy as np

INTIMATE = 0.45
PERSONAL = 1.2
NEAR = 2.0
SMOOTH_S = 0.1
MIN_STEP = 1e-3


def path_efficiency(robot_pos: np.ndarray) -> float:
    """||end - start|| / path length of the positions (T + 1, 2); nan for no motion."""
    length = float(np.hypot(*np.diff(robot_pos, axis=0).T).sum())
    chord = float(np.hypot(*(robot_pos[-1] - robot_pos[0])))
    return chord / length if length > 0 else float("nan")


def path_irregularity(robot_pos: np.ndarray) -> float:
    """Total absolute turning (rad) of the direction of motion per metre of path."""
    steps = np.diff(robot_pos, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    moving = steps[lengths >= MIN_STEP]
    total = float(lengths.sum())
    if len(moving) < 2 or total == 0:
        return 0.0
    heading = np.arctan2(moving[:, 1], moving[:, 0])
    turns = np.angle(np.exp(1j * np.diff(heading)))
    return float(np.abs(turns).sum()) / total


def mean_speed(robot_vel: np.ndarray) -> float:
    """Mean of |v| over the recorded states after the start (T,)."""
    v = np.asarray(robot_vel)[1:]
    return float(np.hypot(v[:, 0], v[:, 1]).mean()) if len(v) else 0.0


def _smooth(x: np.ndarray, k: int) -> np.ndarray:
    if k <= 1 or len(x) < k:
        return x
    kernel = np.ones(k) / k
    return np.stack([np.convolve(x[:, i], kernel, mode="valid") for i in range(x.shape[1])], 1)


def rms_acceleration_jerk(trace: np.ndarray, dt: float) -> tuple[float, float]:
    """RMS |a| and |j| of a position trace (S, 2) sampled every ``dt`` s."""
    if len(trace) < 4 or dt <= 0:
        return 0.0, 0.0
    k = max(1, round(SMOOTH_S / dt))
    v = _smooth(np.diff(trace, axis=0) / dt, k)
    a = _smooth(np.diff(v, axis=0) / dt, k)
    j = np.diff(a, axis=0) / dt
    rms = [float(np.sqrt((np.hypot(x[:, 0], x[:, 1]) ** 2).mean())) if len(x) else 0.0
           for x in (a, j)]  # fmt: skip
    return rms[0], rms[1]


def space_shares(d_min: np.ndarray) -> tuple[float, float]:
    """Shares of steps whose closest human surface distance was inside the intimate and
    the personal zone."""
    d = np.asarray(d_min, dtype=float)
    if len(d) == 0:
        return 0.0, 0.0
    return float((d < INTIMATE).mean()), float((d < PERSONAL).mean())


def time_to_collision(
    rel_pos: np.ndarray, rel_vel: np.ndarray, radius_sum: np.ndarray
) -> np.ndarray:
    """First time >= 0 at which discs at relative positions (..., 2) moving at relative
    velocities (..., 2) touch (0 if they overlap already, inf if never)."""
    a = (rel_vel**2).sum(-1)
    b = 2.0 * (rel_pos * rel_vel).sum(-1)
    c = (rel_pos**2).sum(-1) - radius_sum**2
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    t = np.where((disc >= 0) & (a > 0) & (t >= 0), t, np.inf)
    return np.where(c <= 0, 0.0, t)


def min_time_to_collision(
    robot_pos: np.ndarray,
    robot_vel: np.ndarray,
    robot_radius: float,
    human_pos: np.ndarray,
    human_vel: np.ndarray,
    human_radii: np.ndarray,
) -> float:
    """Smallest constant-velocity time to collision over states (T + 1) and humans (N)."""
    if human_pos.shape[1] == 0:
        return float("inf")
    rel = human_pos - robot_pos[:, None]
    vel = human_vel - robot_vel[:, None]
    return float(time_to_collision(rel, vel, np.asarray(human_radii) + robot_radius).min())


def human_disturbance(
    robot_pos: np.ndarray, human_pos: np.ndarray, human_vel: np.ndarray, dt: float
) -> tuple[float, float, float, float]:
    """(speed change near, far, heading rate near, far): per human and step, |d|v|| / dt
    and the turning rate of its velocity (humans slower than 1 cm/s carry no heading),
    averaged over humans within ``NEAR`` m of the robot at the step's start and over the
    others; nan where no human was in that group."""
    if human_pos.shape[1] == 0 or len(human_pos) < 2:
        return (float("nan"),) * 4
    speed = np.hypot(human_vel[..., 0], human_vel[..., 1])
    dspeed = np.abs(np.diff(speed, axis=0)) / dt
    heading = np.arctan2(human_vel[..., 1], human_vel[..., 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading, axis=0)))) / dt
    moving = (speed[:-1] > 0.01) & (speed[1:] > 0.01)
    dist = np.hypot(*(human_pos[:-1] - robot_pos[:-1, None]).transpose(2, 0, 1))
    near = dist < NEAR

    def mean(x: np.ndarray, sel: np.ndarray) -> float:
        return float(x[sel].mean()) if sel.any() else float("nan")

    return (
        mean(dspeed, near),
        mean(dspeed, ~near),
        mean(turn, near & moving),
        mean(turn, ~near & moving),
    )
