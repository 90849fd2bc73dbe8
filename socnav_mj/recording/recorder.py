"""A gymnasium wrapper that records each episode of a SocNavEnv as a Trajectory."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from socnav_mj import rollout
from socnav_mj.config import to_dict
from socnav_mj.rollout import Policy
from socnav_mj.trajectory import RECORDED, Trajectory


class Recorder(gym.Wrapper):
    """Records states, actions, rewards and events; ``trajectory`` holds the last episode.

    ``extras`` passed to ``step`` (e.g. planner values) are stacked per step.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.trajectory: Trajectory | None = None
        self._buf: dict[str, list] | None = None
        self._staged: dict[str, np.ndarray] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._seed = seed
        self.trajectory = None
        self._staged = None
        self._scans: list[np.ndarray] = []
        self._scan_reference: list[float] = []  # the beams' world angle offset per scan
        self._buf = {k: [] for k in RECORDED}
        self._pairs: list[tuple[int, np.ndarray]] = []
        self._extras: dict[str, list] = {}
        self._push_state(obs)
        self._trace = [self.env.unwrapped.robot_trace()]
        return obs, info

    def _push_state(self, obs: dict[str, np.ndarray]) -> None:
        base = self.env.unwrapped
        pos, vel = base.agent_states()
        b = self._buf
        b["robot_pos"].append(pos[0])
        b["robot_vel"].append(vel[0])
        b["human_pos"].append(pos[1:])
        b["human_vel"].append(vel[1:])
        b["standing"].append(base.standing_humans())
        if "lidar" in obs:
            self._scans.append(obs["lidar"])
            self._scan_reference.append(base.lidar_reference())

    def stage_extras(self, extras: dict[str, np.ndarray]) -> None:
        """Extras for the next ``step`` (the one loop hands them over this way)."""
        self._staged = extras

    def step(self, action: Any, extras: dict[str, np.ndarray] | None = None):
        if extras is None:
            extras, self._staged = self._staged, None
        obs, reward, terminated, truncated, info = self.env.step(action)
        b = self._buf
        base = self.env.unwrapped
        b["actions"].append(base.robot_command)
        self._trace.append(base.robot_trace()[1:])
        b["rewards"].append(reward)
        b["d_min"].append(info["d_min"])
        b["collision"].append(info["collision"])
        b["obstacle_collision"].append(info["obstacle_collision"])
        if len(info["human_pairs"]):
            self._pairs.append((len(b["rewards"]) - 1, info["human_pairs"]))
        for k, v in (extras or {}).items():
            self._extras.setdefault(k, []).append(np.asarray(v))
        self._push_state(obs)
        if terminated or truncated:
            self.trajectory = self._finish(info["outcome"])
        return obs, reward, terminated, truncated, info

    def _finish(self, outcome: str) -> Trajectory:
        base = self.env.unwrapped
        s, b = base.scenario, self._buf
        n = s.n_humans
        n_states = len(b["robot_pos"])  # states recorded (explicit: -1 cannot size an empty crowd)
        steps = [np.full(len(c), t) for t, c in self._pairs]
        return Trajectory(
            env_name=base.cfg.name,
            seed=self._seed,
            dt=base.dt,
            time_limit=base.cfg.time_limit,
            robot_radius=s.robot_radius,
            robot_v_pref=s.robot_v_pref,
            robot_start=np.array(s.robot_start),
            robot_goal=np.array(s.robot_goal),
            human_radii=np.array(s.human_radii),
            human_goals=np.array(s.human_goals),
            human_models=np.array(s.human_models),
            robot_pos=np.array(b["robot_pos"]),
            robot_vel=np.array(b["robot_vel"]),
            human_pos=np.array(b["human_pos"]).reshape(n_states, n, 2),
            human_vel=np.array(b["human_vel"]).reshape(n_states, n, 2),
            standing=np.array(b["standing"]).reshape(n_states, n),
            actions=np.array(b["actions"]),
            rewards=np.array(b["rewards"]),
            d_min=np.array(b["d_min"]),
            collision=np.array(b["collision"], dtype=bool),
            obstacle_collision=np.array(b["obstacle_collision"], dtype=bool),
            pair_steps=np.concatenate(steps) if steps else np.zeros(0, dtype=np.int64),
            pair_codes=(
                np.concatenate([c for _, c in self._pairs])
                if self._pairs
                else np.zeros(0, dtype=np.int64)
            ),
            outcome=outcome,
            robot_trace=np.concatenate(self._trace),
            trace_dt=base.trace_dt,
            extras={
                **{k: np.stack(v) for k, v in self._extras.items()},
                **(
                    {
                        "lidar": np.stack(self._scans),
                        "lidar_reference": np.array(self._scan_reference),
                    }
                    if self._scans
                    else {}
                ),
            },
            meta={
                "config": to_dict(base.cfg),
                **({"scene_xml": base.scene.to_xml()} if base.scene is not None else {}),
            },
        )


def run_episode(env: Recorder, policy: Policy, seed: int | None) -> Trajectory:
    """Run one episode of ``policy`` in a recorded env (socnav_mj.rollout's loop) and
    return its trajectory, the policy's per-decision extras included."""
    rollout.run_episode(env, policy, seed, before_step=env.stage_extras)
    return env.trajectory
