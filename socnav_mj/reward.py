"""CrowdNav's reward (SPEC section 4), one batched function for the env and the planner.

collision -0.25 (ends), success +1 (ends), else if d_min < 0.2 m:
(d_min - 0.2) * 0.5 * dt, else 0; a timeout step earns 0 (CrowdNav checks
timeout before discomfort). No time penalty: the discount does that work.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from socnav_mj.config import RewardConfig

TERMS = ("reward_collision", "reward_success", "reward_discomfort", "reward_progress")


def reward(
    collision: np.ndarray | bool,
    success: np.ndarray | bool,
    d_min: np.ndarray | float,
    dt: float,
    cfg: RewardConfig,
    *,
    timeout: np.ndarray | bool = False,
    progress: np.ndarray | float = 0.0,
) -> tuple[Any, dict[str, Any]]:
    """Reward and its terms for any batch shape; the total is the sum of the terms.

    Args:
        collision, success, timeout: bool arrays (or scalars) of the step's events.
        d_min: smallest robot-human surface distance during the step, m.
        dt: control step, s.
        progress: how much closer to its goal the robot came in the step, m (paid at
            ``cfg.goal_progress`` per metre; the term is 0 with the default weight 0).

    Plain Python scalars take a scalar path (the env's per-step call, ~10x
    cheaper than 0-d numpy); a test holds both paths to the same numbers.
    """
    if (
        type(collision) is bool
        and type(success) is bool
        and type(timeout) is bool
        and isinstance(d_min, (float, int))
        and isinstance(progress, (float, int))
    ):
        r_col = cfg.collision if collision else 0.0
        r_suc = cfg.success if success and not collision else 0.0
        quiet = not (collision or success or timeout)
        r_dis = (
            (d_min - cfg.discomfort_dist) * cfg.discomfort_factor * dt
            if quiet and d_min < cfg.discomfort_dist
            else 0.0
        )
        r_pro = cfg.goal_progress * progress if cfg.goal_progress else 0.0
        terms_s = {
            "reward_collision": r_col,
            "reward_success": r_suc,
            "reward_discomfort": r_dis,
            "reward_progress": r_pro,
        }
        total_s = r_col + r_suc + r_dis
        return (total_s + r_pro if cfg.goal_progress else total_s), terms_s
    collision = np.asarray(collision, dtype=bool)
    success = np.asarray(success, dtype=bool) & ~collision
    d_min = np.asarray(d_min, dtype=float)
    quiet = ~collision & ~success & ~np.asarray(timeout, dtype=bool)
    close = quiet & (d_min < cfg.discomfort_dist)
    terms = {
        "reward_collision": np.where(collision, cfg.collision, 0.0),
        "reward_success": np.where(success, cfg.success, 0.0),
        "reward_discomfort": np.where(
            close, (d_min - cfg.discomfort_dist) * cfg.discomfort_factor * dt, 0.0
        ),
    }
    total = terms["reward_collision"] + terms["reward_success"] + terms["reward_discomfort"]
    terms["reward_progress"] = (
        cfg.goal_progress * np.asarray(progress, dtype=float) * np.ones_like(total)
    )
    if cfg.goal_progress:  # the default adds nothing, not even a rounding
        total = total + terms["reward_progress"]
    return total, terms
