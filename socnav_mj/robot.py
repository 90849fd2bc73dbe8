"""Robot kinematics and the discrete action set of the value-based policies (SPEC section 5).

81 actions: index 0 stops, then 16 headings evenly spaced over [0, 2 pi) times 5
speeds (e^(k/5) - 1) / (e - 1) * v_pref, k = 1..5, heading-major (index
1 + 5 h + k - 1). Holonomic headings are world-frame directions; unicycle
headings are turns relative to the current heading, spread over [-pi/4, pi/4]
(CrowdNav's rotation set), and the action becomes a velocity along the new heading.
"""

from __future__ import annotations

import math

import numpy as np

from socnav_mj.config import RobotConfig
from socnav_mj.types import Kinematics

__all__ = ["Kinematics"]  # re-exported: it is the robot's, defined with the closed sets

N_HEADINGS = 16
N_SPEEDS = 5
N_ACTIONS = 1 + N_HEADINGS * N_SPEEDS


def speed_fractions() -> np.ndarray:
    """(5,) exponentially spaced fractions of v_pref: [0.129, 0.286, 0.479, 0.713, 1.0]."""
    k = np.arange(1, N_SPEEDS + 1)
    return (np.exp(k / N_SPEEDS) - 1.0) / (np.e - 1.0)


def headings(kinematics: Kinematics = Kinematics.HOLONOMIC) -> np.ndarray:
    """(16,) heading angles in rad: absolute (holonomic) or relative turns (unicycle)."""
    if Kinematics(kinematics) == Kinematics.HOLONOMIC:
        return np.linspace(0.0, 2.0 * np.pi, N_HEADINGS, endpoint=False)
    return np.linspace(-np.pi / 4, np.pi / 4, N_HEADINGS)


def action_table(v_pref: float, kinematics: Kinematics = Kinematics.HOLONOMIC) -> np.ndarray:
    """(81, 2) table of (speed, angle): row 0 stops, then heading-major."""
    speeds = speed_fractions() * v_pref
    angles = headings(kinematics)
    table = np.zeros((N_ACTIONS, 2))
    table[1:, 0] = np.tile(speeds, N_HEADINGS)
    table[1:, 1] = np.repeat(angles, N_SPEEDS)
    return table


def action_velocities(
    v_pref: float, theta: float = 0.0, kinematics: Kinematics = Kinematics.HOLONOMIC
) -> np.ndarray:
    """(81, 2) world-frame velocities in m/s of every action from heading ``theta``."""
    table = action_table(v_pref, kinematics)
    angle = table[:, 1] + (theta if Kinematics(kinematics) == Kinematics.UNICYCLE else 0.0)
    return table[:, :1] * np.stack([np.cos(angle), np.sin(angle)], axis=1)


def command(
    index: int, v_pref: float, theta: float, kinematics: Kinematics, dt: float
) -> np.ndarray:
    """The env action of discrete action ``index``: a world-frame velocity (holonomic), or
    (v, omega) with omega = the action's turn / dt (unicycle)."""
    if Kinematics(kinematics) == Kinematics.UNICYCLE:
        speed, turn = action_table(v_pref, kinematics)[index]
        return np.array([speed, turn / dt])
    return action_velocities(v_pref, theta, kinematics)[index].copy()


def unicycle_step(
    v: float,
    omega: float,
    theta: float,
    previous: tuple[float, float],
    dt: float,
    *,
    v_max: float,
    omega_max: float,
    accel: float | None = None,
    angular_accel: float | None = None,
) -> tuple[float, float, float]:
    """(v, omega, new heading) of a unicycle command after its bounds (0 <= v <= v_max,
    |omega| <= omega_max) and acceleration limits relative to ``previous`` (v, omega). The
    heading is wrapped to [-pi, pi], the range of the planner's lookahead headings (atan2),
    so a value network sees one number for one heading in training and in planning."""
    v = min(max(v, 0.0), v_max)
    omega = min(max(omega, -omega_max), omega_max)
    if accel is not None:
        v = min(max(v, previous[0] - accel * dt), previous[0] + accel * dt)
    if angular_accel is not None:
        lo, hi = previous[1] - angular_accel * dt, previous[1] + angular_accel * dt
        omega = min(max(omega, lo), hi)
    return v, omega, math.remainder(theta + omega * dt, 2.0 * math.pi)


def velocity_command(
    action: tuple[float, float],
    v_pref: float,
    theta: float,
    previous: tuple[float, float],
    dt: float,
    cfg: RobotConfig,
) -> tuple[np.ndarray, float, tuple[float, float]]:
    """(world-frame velocity setpoint (2,), new heading, new (v, omega)) of a valid env
    action: a holonomic one scaled down to v_pref (heading and (v, omega) unchanged); a
    unicycle one bounded, rate-limited and turned into a velocity along the new heading
    (``unicycle_step``)."""
    if cfg.kinematics == Kinematics.UNICYCLE:
        v, omega, theta = unicycle_step(
            *action,
            theta,
            previous,
            dt,
            v_max=v_pref,
            omega_max=cfg.max_turn_rate,
            accel=cfg.max_accel,
            angular_accel=cfg.max_angular_accel,
        )
        return np.array([v * math.cos(theta), v * math.sin(theta)]), theta, (v, omega)
    return np.array(holonomic_velocity(*action, v_pref)), theta, previous


def holonomic_velocity(vx: float, vy: float, v_pref: float) -> tuple[float, float]:
    """(vx, vy) scaled down to norm v_pref when longer (``math.hypot``: the vector env
    calls this per world so that both envs round alike)."""
    speed = math.hypot(vx, vy)
    if speed > v_pref:
        scale = v_pref / speed
        return vx * scale, vy * scale
    return vx, vy
