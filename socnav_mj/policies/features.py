"""The 13-feature robot-centric joint state of CrowdNav (SPEC section 5), batched in torch.

The frame's x-axis points from the robot to its goal; nothing is normalised.
One row per (robot, human) pair:

    0 dg      distance robot -> goal           7 py       human y (relative, rotated)
    1 v_pref  robot preferred speed            8 vx_h     human vx (rotated)
    2 theta   heading (0 when holonomic)       9 vy_h     human vy (rotated)
    3 radius  robot radius                    10 r_h      human radius
    4 vx      robot vx (rotated)              11 da       centre distance robot-human
    5 vy      robot vy (rotated)              12 r_sum    radius sum
    6 px      human x (relative, rotated)

Columns 0-5 are the robot's own state (SARL and LSTM-RL read them from row 0).
"""

from __future__ import annotations

import torch

FEATURES = (
    "dg",
    "v_pref",
    "theta",
    "radius",
    "vx",
    "vy",
    "px",
    "py",
    "vx_h",
    "vy_h",
    "r_h",
    "da",
    "r_sum",
)
N_FEATURES = len(FEATURES)
N_SELF = 6
COL = {name: i for i, name in enumerate(FEATURES)}


def rotate(robot: torch.Tensor, humans: torch.Tensor, *, holonomic: bool = True) -> torch.Tensor:
    """Joint-state features.

    Args:
        robot: (B, 9) px, py, vx, vy, radius, gx, gy, v_pref, theta (the env's layout).
        humans: (B, N, 5) px, py, vx, vy, radius.

    Returns:
        (B, N, 13) features; rows of absent humans are meaningless (mask them).
    """
    px, py, vx, vy, r, gx, gy, v_pref, theta = robot.unbind(-1)
    dx, dy = gx - px, gy - py
    rot = torch.atan2(dy, dx)
    c, s = torch.cos(rot), torch.sin(rot)
    dg = torch.hypot(dx, dy)
    heading = torch.zeros_like(theta) if holonomic else theta - rot
    own = torch.stack([dg, v_pref, heading, r, vx * c + vy * s, vy * c - vx * s], dim=-1)
    c, s = c[:, None], s[:, None]
    hx, hy = humans[..., 0] - px[:, None], humans[..., 1] - py[:, None]
    hvx, hvy, hr = humans[..., 2], humans[..., 3], humans[..., 4]
    other = torch.stack(
        [
            hx * c + hy * s,
            hy * c - hx * s,
            hvx * c + hvy * s,
            hvy * c - hvx * s,
            hr,
            torch.hypot(hx, hy),
            hr + r[:, None],
        ],
        dim=-1,
    )
    return torch.cat([own[:, None, :].expand(-1, humans.shape[1], -1), other], dim=-1)
