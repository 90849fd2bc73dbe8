"""Robot-frame observations and actions for standard RL libraries (Stable-Baselines3 &c.).

``RobotFrame`` turns the env's world-frame Dict into CrowdNav's robot-centric joint state
(socnav_mj.policies.features: the frame's x-axis points from the robot to its goal) and
takes actions in that frame, scaled to [-1, 1]:

* ``robot`` (6,): dg, v_pref, theta, radius, vx, vy of the robot;
* ``humans`` ((n_max + W) * 7,): px, py, vx, vy, radius, centre distance, radius sum of
  each perceived human (then each obstacle's nearest point, standing still), zeros
  elsewhere, row after row (1-D, as SB3's MultiInputPolicy wants its entries);
* ``humans_mask`` (n_max + W,), and ``lidar`` (beams,) when the env has one;
* with ``flatten=True`` all of them concatenated into one Box, for an ``MlpPolicy``
  (gymnasium's order: keys sorted; ``gym.spaces.unflatten(wrapper.dict_space, obs)``).

An action (ax, ay) in [-1, 1]^2 is the velocity v_pref * (ax, ay) in the robot frame; the
env scales norms above v_pref down. Nothing is normalised beyond that (CrowdNav's
features are not).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from socnav_mj.policies.features import N_FEATURES, N_SELF, rotate

N_OTHER = N_FEATURES - N_SELF


class RobotFrame(gym.Wrapper):
    """A SocNavEnv seen and driven from the robot's goal-aligned frame."""

    def __init__(self, env: gym.Env, *, flatten: bool = False) -> None:
        super().__init__(env)
        inner = env.observation_space
        slots = inner["humans"].shape[0] + (
            inner["obstacles"].shape[0] if "obstacles" in inner.spaces else 0
        )
        inf = np.float32(np.inf)
        parts = {
            "robot": gym.spaces.Box(-inf, inf, (N_SELF,), np.float32),
            "humans": gym.spaces.Box(-inf, inf, (slots * N_OTHER,), np.float32),
            "humans_mask": gym.spaces.Box(0.0, 1.0, (slots,), np.float32),
        }
        if "lidar" in inner.spaces:
            parts["lidar"] = inner["lidar"]
        self.flatten = flatten
        self.dict_space = gym.spaces.Dict(parts)
        """The Dict before flattening (``gym.spaces.unflatten(dict_space, obs)``)."""
        self.observation_space = (
            gym.spaces.flatten_space(self.dict_space) if flatten else self.dict_space
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._frame = (1.0, 0.0, 1.0)  # cos, sin of the goal direction, v_pref

    def _convert(self, obs: dict[str, np.ndarray]) -> Any:
        robot = obs["robot"].astype(np.float64)
        humans, mask = obs["humans"], obs["humans_mask"]
        if "obstacles" in obs:
            humans = np.concatenate([humans, obs["obstacles"]])
            mask = np.concatenate([mask, obs["obstacles_mask"]])
        rows = np.vstack([np.zeros((1, 5)), humans])  # row 0 carries the robot's own part
        with torch.no_grad():
            x = rotate(torch.as_tensor(robot[None]), torch.as_tensor(rows[None]))[0].numpy()
        rot = np.arctan2(robot[6] - robot[1], robot[5] - robot[0])
        self._frame = (np.cos(rot), np.sin(rot), float(robot[7]))
        present = mask > 0.5
        out = {
            "robot": x[0, :N_SELF].astype(np.float32),
            "humans": np.where(present[:, None], x[1:, N_SELF:], 0.0).astype(np.float32).ravel(),
            "humans_mask": mask.astype(np.float32),
        }
        if "lidar" in obs:
            out["lidar"] = obs["lidar"]
        return gym.spaces.flatten(self.dict_space, out) if self.flatten else out

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        return self._convert(obs), info

    def step(self, action: Any):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise gym.error.InvalidAction(f"action must have shape (2,), got {a.shape}")
        c, s, v_pref = self._frame
        world = v_pref * np.array([a[0] * c - a[1] * s, a[0] * s + a[1] * c])
        obs, reward, terminated, truncated, info = self.env.step(world)
        return self._convert(obs), reward, terminated, truncated, info
