"""Run one training episode and return what the learner stores: state features and rewards;
and the greedy validation episodes a run logs.

States are the observations the robot decided from (CrowdNav's ``last_state``);
their features are computed once per episode in one batched call.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from socnav_mj.policies.features import rotate

Decide = Callable[[dict[str, np.ndarray], dict | None], np.ndarray]


@dataclass(frozen=True)
class Episode:
    """features (T, n, 13) and masks (T, n) of the decision states; the state after the
    last step is ``final_features`` (1, n, 13); rewards (T,)."""

    features: torch.Tensor
    masks: torch.Tensor
    final_features: torch.Tensor
    final_mask: torch.Tensor
    rewards: np.ndarray
    outcome: str
    time: float

    @property
    def n_steps(self) -> int:
        return len(self.rewards)


def _features(obs_list: list[dict[str, np.ndarray]], holonomic: bool) -> tuple[torch.Tensor, ...]:
    robot = torch.as_tensor(np.stack([o["robot"] for o in obs_list]))
    humans = torch.as_tensor(np.stack([o["humans"] for o in obs_list]))
    mask = torch.as_tensor(np.stack([o["humans_mask"] for o in obs_list]) > 0.5)
    return rotate(robot, humans, holonomic=holonomic), mask


def run_episode(
    env,
    decide: Decide,
    seed: int,
    *,
    query: bool,
    holonomic: bool = True,
    scenario=None,
) -> Episode:
    """One episode with ``decide(obs, prediction)``; ``query`` passes env.predict_humans();
    ``scenario`` replaces the env's own draw."""
    base = env.unwrapped
    obs, _ = env.reset(seed=seed, options=None if scenario is None else {"scenario": scenario})
    states, rewards = [], []
    while True:
        states.append(obs)
        action = decide(obs, base.predict_humans() if query else None)
        obs, r, terminated, truncated, info = env.step(action)
        rewards.append(r)
        if terminated or truncated:
            break
    x, m = _features(states + [obs], holonomic)
    return Episode(
        x[:-1], m[:-1], x[-1:], m[-1:], np.asarray(rewards), info["outcome"], info["time"]
    )


VAL_SEED_BASE = 0  # validation case i uses seed i


def validate(env, planner, episodes: int) -> dict[str, float]:
    """Greedy episodes with seeds 0..episodes-1; rates and mean time to goal."""
    outcomes, times = [], []
    for i in range(episodes):
        ep = run_episode(
            env, lambda o, p: planner.decide(o, p).action, VAL_SEED_BASE + i, query=True
        )
        outcomes.append(ep.outcome)
        if ep.outcome == "success":
            times.append(ep.time)
    n = max(len(outcomes), 1)
    return {
        "success": outcomes.count("success") / n,
        "collision": outcomes.count("collision") / n,
        "timeout": outcomes.count("timeout") / n,
        "time_to_goal": float(np.mean(times)) if times else float("nan"),
    }
