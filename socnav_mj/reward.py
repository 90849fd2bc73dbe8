"""CrowdNav's reward (SPEC section 4), one batched function for the env and the planner.

collision -0.25 (ends), success +1 (ends), else if d_min < 0.2 m:
(d_min - 0.2) * 0.5 * dt, else 0; a timeout step earns 0 (CrowdNav checks
timeout before discomfort). No time penalty: the discount does that work.
"""

from __future__ import annotations

import numpy as np

from socnav_mj.config import RewardConfig

TERMS = ("reward_collision", "reward_success", "reward_discomfort")


def reward(
    collision: np.ndarray | bool,
    success: np.ndarray | bool,
    d_min: np.ndarray | float,
    dt: float,
    cfg: RewardConfig,
    *,
    timeout: np.ndarray | bool = False,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Reward and its terms for any batch shape; the total is the sum of the terms.

    Args:
        collision, success, timeout: bool arrays (or scalars) of the step's events.
        d_min: smallest robot-human surface distance during the step, m.
        dt: control step, s.
    """
    collision = np.asarray(collision, dtype=bool)
    success = np.asarray(success, dtype=bool) & ~collision
    d_min = np.asarray(d_min, dtype=float)
    quiet = ~collision & ~success & ~np.asarray(timeout, dtype=bool)
    close = quiet & (d_min < cfg.discomfort_dist)
    terms = {
        "reward_collision": np.where(collision, cfg.collision, 0.0),
        "reward_success": np.where(success, cfg.success, 0.0),
        "reward_discomfort": np.where(
            close, (np.minimum(d_min, cfg.discomfort_dist) - cfg.discomfort_dist)
            * cfg.discomfort_factor * dt, 0.0),
    }
    total = terms["reward_collision"] + terms["reward_success"] + terms["reward_discomfort"]
    return total, terms
