"""Goal-distance probe: how a value network rates, and acts on, goals beyond its training range.

The training scenarios put the goal 8 m from the robot's start; the test environments put
it up to 12 m away. A model that extrapolates badly values far-goal states oddly and
drives away from the goal there. The probe holds fixed start states (seeded resets of a
LargeCircle crowd, seeds no training or test episode uses), moves the goal along the same
line to each distance, and records per distance

* ``value_<d>``: the mean state value V(s) of the start states (the robot at rest);
* ``toward_<d>``: the mean component, toward the goal, of the planner's greedy first
  velocity (m/s; +v_pref = straight at the goal, negative = away).

and, from a second set of start states with a sparse crowd (SparseSquare: 2 humans, the
goal 12 m away; docs/generalization.md, H10), ``value_sparse`` and ``toward_sparse`` at the
env's own goal.

The trainer logs one row every ``train.probe_interval`` RL episodes (probe.csv), so a
run shows when and how turning away appears.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socnav_mj.policies.planner import Planner

PROBE_GOALS = (8.0, 10.0, 12.0, 14.0)
PROBE_SEED_BASE = 5000  # training uses 2000 + k, tests 1000 + i


def with_goal_at(obs: dict[str, np.ndarray], dist: float) -> dict[str, np.ndarray]:
    """A copy of ``obs`` with the goal moved along the robot-goal line to ``dist`` m."""
    out = {k: v.copy() for k, v in obs.items()}
    pos, goal = obs["robot"][0:2], obs["robot"][5:7]
    out["robot"][5:7] = pos + (goal - pos) / np.linalg.norm(goal - pos) * dist
    return out


@dataclass
class GoalDistanceProbe:
    """Fixed start states; ``measure(planner)`` gives one probe row."""

    states: list[tuple[dict, dict]]
    goals: tuple[float, ...] = PROBE_GOALS
    sparse_states: list[tuple[dict, dict]] | None = None

    @classmethod
    def make(
        cls,
        env_name: str = "LargeCircle",
        human_model: str = "diverse",
        n_states: int = 20,
        goals: tuple[float, ...] = PROBE_GOALS,
    ) -> GoalDistanceProbe:
        states = _start_states(env_name, human_model, n_states)
        sparse = _start_states(SPARSE_ENV, human_model, n_states)
        return cls(states, tuple(goals), sparse)

    def measure(self, planner: Planner) -> dict[str, float]:
        row: dict[str, float] = {}
        for d in self.goals:
            moved = [(with_goal_at(obs, d), pred) for obs, pred in self.states]
            row[f"value_{d:g}"], row[f"toward_{d:g}"] = _value_and_toward(planner, moved)
        if self.sparse_states:
            row["value_sparse"], row["toward_sparse"] = _value_and_toward(
                planner, self.sparse_states
            )
        return row


SPARSE_ENV = "SparseSquare"


def _start_states(env_name: str, human_model: str, n: int) -> list[tuple[dict, dict]]:
    from socnav_mj.env import SocNavEnv

    env = SocNavEnv(env_name, human_model=human_model)
    states = []
    for i in range(n):
        obs, _ = env.reset(seed=PROBE_SEED_BASE + i)
        states.append((obs, env.predict_humans()))
    env.close()
    return states


def _value_and_toward(planner: Planner, states: list[tuple[dict, dict]]) -> tuple[float, float]:
    """Mean V(s) and mean goal-ward component of the greedy first velocity over ``states``."""
    values, toward = [], []
    for obs, pred in states:
        values.append(planner.state_value(obs))
        direction = obs["robot"][5:7] - obs["robot"][0:2]
        action = planner.decide(obs, pred).action
        toward.append(float(action @ direction / np.linalg.norm(direction)))
    return float(np.mean(values)), float(np.mean(toward))
