"""Training episodes as the learner stores them (state features and rewards), and the
greedy validation episodes a run logs; both through the one loop, socnav_mj.rollout.

States are the observations the robot decided from (CrowdNav's ``last_state``);
their features are computed once per episode in one batched call.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import torch

from socnav_mj.learning.run_config import FAR_GOAL_SCALE
from socnav_mj.policies.features import rotate
from socnav_mj.policies.planner import Planner
from socnav_mj.policies.value_policy import ValuePolicy
from socnav_mj.rollout import Policy, run_episode
from socnav_mj.scenarios import Scenario, robot_endpoints, sample
from socnav_mj.types import FarLayout, Outcome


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


def explore_episode(
    env,
    policy: Policy,
    seed: int,
    *,
    holonomic: bool = True,
    scenario: Scenario | None = None,
) -> Episode:
    """One episode of ``policy`` with its decision states as features; ``scenario``
    replaces the env's own draw."""
    ro = run_episode(env, policy, seed, scenario=scenario, keep_observations=True)
    x, m = _features(ro.observations, holonomic)
    return Episode(x[:-1], m[:-1], x[-1:], m[-1:], ro.rewards, ro.outcome, ro.time)


_MIXED = (FarLayout.ENDPOINTS, FarLayout.SCALED, FarLayout.SCALED_SPARSE)


def far_scenario(
    env, seed: int, scale: tuple[float, float], layout: FarLayout = FarLayout.ENDPOINTS
) -> Scenario | None:
    """The env's scenario drawn for a far episode (``layout``, types.FarLayout) with a
    factor drawn from ``scale``; None in a scene with obstacles, where moved ends could land
    in a wall (the env then draws its own)."""
    if env.unwrapped.obstacles:
        return None
    if layout == FarLayout.MIXED:  # its own stream: each layout's draw stays as it is alone
        layout = _MIXED[int(np.random.default_rng([seed, 2]).integers(len(_MIXED)))]
    rng = np.random.default_rng(seed)
    base = env.unwrapped.cfg.scenario
    start, goal = robot_endpoints(base)
    if layout == FarLayout.ENDPOINTS:  # the robot's ends apart, the crowd the env's own
        d0 = float(np.linalg.norm(goal - start))
        axis = (goal - start) / d0
        half = rng.uniform(d0 * scale[0], d0 * scale[1]) / 2
        mid = (start + goal) / 2
        moved = replace(
            base, robot_start=tuple(mid - half * axis), robot_goal=tuple(mid + half * axis)
        )
        return sample(rng, moved, env.unwrapped.obstacles)
    f = float(rng.uniform(scale[0], scale[1]))
    grown = replace(
        base,
        circle_radius=base.circle_radius * f,
        square_width=base.square_width * f,
        robot_start=None if base.robot_start is None else tuple(start * f),
        robot_goal=None if base.robot_goal is None else tuple(goal * f),
    )
    if layout == FarLayout.SCALED_SPARSE and base.n_humans > 1:
        grown = replace(grown, n_humans=int(rng.integers(1, base.n_humans + 1)))
    return sample(rng, grown, env.unwrapped.obstacles)


def rl_scenario(
    env,
    seed: int,
    far_share: float,
    scale: tuple[float, float] | None,
    layout: FarLayout = FarLayout.ENDPOINTS,
) -> Scenario | None:
    """RL episode ``seed``'s scenario: with probability ``far_share`` (decided from the
    seed alone, so a resumed or overlapped run draws the same) a far one as the
    demonstrations draw (``scale``, default FAR_GOAL_SCALE; ``layout``), else None (the
    env's own draw)."""
    if far_share <= 0:
        return None
    if np.random.default_rng([seed, 1]).random() >= far_share:
        return None
    return far_scenario(env, seed, scale or FAR_GOAL_SCALE, layout)


VAL_SEED_BASE = 0  # validation case i uses seed i


def validate(
    env, planner: Planner, episodes: int, on_episode: Callable[[], object] | None = None
) -> dict[str, float]:
    """Greedy episodes with seeds 0..episodes-1; rates and mean time to goal.
    ``on_episode`` runs after each (a progress bar)."""
    outcomes, times = [], []
    policy = ValuePolicy(planner.net, planner)
    for i in range(episodes):
        ep = run_episode(env, policy, VAL_SEED_BASE + i)
        if on_episode is not None:
            on_episode()
        outcomes.append(ep.outcome)
        if ep.outcome == Outcome.SUCCESS:
            times.append(ep.time)
    n = max(len(outcomes), 1)
    return {
        **{o.value: outcomes.count(o) / n for o in Outcome},
        "time_to_goal": float(np.mean(times)) if times else float("nan"),
    }
