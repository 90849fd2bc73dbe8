"""Robot-frame observations and actions for standard RL libraries (Stable-Baselines3 &c.).

``RobotFrame`` turns the env's world-frame Dict into CrowdNav's robot-centric joint state
(socnav_mj.policies.features: the frame's x-axis points from the robot to its goal) and
takes actions in that frame, scaled to [-1, 1]:

* ``robot`` (6,): dg, v_pref, theta, radius, vx, vy of the robot;
* ``humans`` ((n_max + W) * 7,): px, py, vx, vy, radius, centre distance, radius sum of
  each perceived human (then each obstacle's nearest point, standing still), zeros
  elsewhere, row after row (1-D, as SB3's MultiInputPolicy wants its entries);
* ``humans_mask`` (n_max + W,), and ``lidar`` (beams,) when the env has one (cast in the
  goal frame: ``sensors.lidar.frame=goal``, which RobotFrame requires);
* with ``flatten=True`` all of them concatenated into one Box, for an ``MlpPolicy``
  (gymnasium's order: keys sorted; ``gym.spaces.unflatten(wrapper.dict_space, obs)``).

An action (ax, ay) in [-1, 1]^2 is the velocity v_pref * (ax, ay) in the robot frame; the
env scales norms above v_pref down. Nothing is normalised beyond that (CrowdNav's
features are not).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch

from socnav_mj.errors import ConfigError
from socnav_mj.policies.features import N_FEATURES, N_SELF, rotate
from socnav_mj.types import Kinematics, LidarFrame

N_OTHER = N_FEATURES - N_SELF


def env_slots(inner: gym.spaces.Dict) -> int:
    """Human (plus obstacle) rows of an env's observation space."""
    return inner["humans"].shape[0] + (
        inner["obstacles"].shape[0] if "obstacles" in inner.spaces else 0
    )


def robot_frame_space(inner: gym.spaces.Dict, slots: int | None = None) -> gym.spaces.Dict:
    """The robot-frame Dict space of an env's observation space, with ``slots`` rows
    (default: the env's own)."""
    slots = env_slots(inner) if slots is None else slots
    inf = np.float32(np.inf)
    parts = {
        "robot": gym.spaces.Box(-inf, inf, (N_SELF,), np.float32),
        "humans": gym.spaces.Box(-inf, inf, (slots * N_OTHER,), np.float32),
        "humans_mask": gym.spaces.Box(0.0, 1.0, (slots,), np.float32),
    }
    if "lidar" in inner.spaces:
        parts["lidar"] = inner["lidar"]
    return gym.spaces.Dict(parts)


def to_robot_frame(
    obs: dict[str, np.ndarray], slots: int | None = None
) -> tuple[dict[str, np.ndarray], Frame]:
    """A world-frame observation in the robot frame, and the frame (for actions). Rows are
    the perceived humans and obstacle points nearest first, then zero padding, cut or
    padded to ``slots`` rows (default: all of the env's), so a model sees one order
    whatever the env's slot order and crowd size."""
    robot = obs["robot"].astype(np.float64)
    humans, mask = obs["humans"], obs["humans_mask"]
    if "obstacles" in obs:
        humans = np.concatenate([humans, obs["obstacles"]])
        mask = np.concatenate([mask, obs["obstacles_mask"]])
    rows = np.vstack([np.zeros((1, 5)), humans])  # row 0 carries the robot's own part
    with torch.no_grad():
        x = rotate(torch.as_tensor(robot[None]), torch.as_tensor(rows[None]))[0].numpy()
    rot = np.arctan2(robot[6] - robot[1], robot[5] - robot[0])
    present = mask > 0.5
    other = x[1:, N_SELF:]
    order = np.argsort(np.where(present, other[:, 5], np.inf), kind="stable")
    slots = len(mask) if slots is None else slots
    keep = order[:slots]
    rows_out = np.zeros((slots, N_OTHER), dtype=np.float32)
    seen = np.zeros(slots, dtype=np.float32)
    k = min(slots, int(present.sum()))
    rows_out[:k] = other[keep[:k]]
    seen[:k] = 1.0
    out = {
        "robot": x[0, :N_SELF].astype(np.float32),
        "humans": rows_out.ravel(),
        "humans_mask": seen,
    }
    if "lidar" in obs:
        out["lidar"] = obs["lidar"]
    return out, Frame(float(np.cos(rot)), float(np.sin(rot)), float(robot[7]))


def _require_goal_frame_env(env: Any, what: str) -> None:
    """Goal-frame actions are (vx, vy): a unicycle env would read them as (v, omega). And
    every entry must be in the goal frame: a lidar cast about another direction would pass
    through with no way to tell how it lies relative to the rows beside it."""
    cfg = getattr(env, "cfg", None)
    if cfg is None:
        return
    if cfg.robot.kinematics != Kinematics.HOLONOMIC:
        raise ConfigError(
            f"{what} drives holonomic robots (goal-frame (vx, vy) actions); this env's robot "
            f"is {cfg.robot.kinematics}: its (v, omega) actions are already the robot's own"
        )
    lidar = cfg.sensors.lidar
    if lidar.enabled and lidar.frame != LidarFrame.GOAL:
        raise ConfigError(
            f"{what} shows the robot's goal frame, but this env's lidar is cast about "
            f"{'world +x' if lidar.frame == LidarFrame.WORLD else 'the heading'}: set "
            "sensors.lidar.frame=goal so the scan turns with the rows"
        )


class Frame(NamedTuple):
    """The goal-aligned frame of one observation: its x-axis (cos, sin) and v_pref."""

    cos: float
    sin: float
    v_pref: float

    def to_world(self, action: np.ndarray) -> np.ndarray:
        """A robot-frame action in [-1, 1]^2 as a world-frame velocity in m/s."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise gym.error.InvalidAction(f"action must have shape (2,), got {a.shape}")
        return self.v_pref * np.array(
            [a[0] * self.cos - a[1] * self.sin, a[0] * self.sin + a[1] * self.cos]
        )


class RobotFrame(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A SocNavEnv seen and driven from the robot's goal-aligned frame (holonomic robots:
    its actions are goal-frame velocities)."""

    def __init__(self, env: gym.Env, *, flatten: bool = False, slots: int | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, flatten=flatten, slots=slots)
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Dict) or not {"robot", "humans"} <= set(space.spaces):
            raise ConfigError(
                "RobotFrame reads the env's own Dict observations (robot, humans, ...): apply it "
                "before observation wrappers such as FlattenObservation "
                f"(got {type(space).__name__})"
            )
        _require_goal_frame_env(env.unwrapped, "RobotFrame")
        self.flatten = flatten
        if slots is not None and (
            isinstance(slots, bool) or not isinstance(slots, (int, np.integer)) or slots < 0
        ):
            raise ConfigError(f"RobotFrame slots must be an integer >= 0, got {slots!r}")
        self.slots = env_slots(env.observation_space) if slots is None else int(slots)
        self.dict_space = robot_frame_space(env.observation_space, self.slots)
        """The Dict before flattening (``gym.spaces.unflatten(dict_space, obs)``)."""
        self.observation_space = (
            gym.spaces.flatten_space(self.dict_space) if flatten else self.dict_space
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._frame = Frame(1.0, 0.0, 1.0)

    def _convert(self, obs: dict[str, np.ndarray]) -> Any:
        out, self._frame = to_robot_frame(obs, self.slots)
        return gym.spaces.flatten(self.dict_space, out) if self.flatten else out

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        return self._convert(obs), info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(self._frame.to_world(action))
        return self._convert(obs), reward, terminated, truncated, info


class SB3Policy:
    """A Stable-Baselines3 model trained on ``RobotFrame`` as a socnav_mj Policy, so
    socnav_mj.evaluation, recording and videos run it like any other (deterministic)."""

    needs_prediction = False
    kinematics = Kinematics.HOLONOMIC

    def __init__(self, model: Any, dict_space: gym.spaces.Dict, *, flatten: bool, name: str):
        self.model, self.dict_space, self.flatten, self.name = model, dict_space, flatten, name
        self.slots = dict_space["humans_mask"].shape[0]

    @classmethod
    def load(cls, path: str, *, slots: int, name: str | None = None) -> SB3Policy:
        """A PPO model zip trained on ``RobotFrame(..., slots=slots)`` without a lidar
        (train/sb3_ppo.py); it then runs in any env, seeing its ``slots`` nearest humans."""
        from stable_baselines3 import PPO

        torch.set_num_threads(1)
        model = PPO.load(path, device="cpu")
        inf = np.float32(np.inf)
        space = gym.spaces.Dict(
            {
                "robot": gym.spaces.Box(-inf, inf, (N_SELF,), np.float32),
                "humans": gym.spaces.Box(-inf, inf, (slots * N_OTHER,), np.float32),
                "humans_mask": gym.spaces.Box(0.0, 1.0, (slots,), np.float32),
            }
        )
        flatten = isinstance(model.observation_space, gym.spaces.Box)
        want = gym.spaces.flatten_space(space) if flatten else space
        if model.observation_space.shape != want.shape and flatten:
            from socnav_mj.policies.checkpoint import CheckpointError

            n = int(np.prod(model.observation_space.shape))
            raise CheckpointError(
                f"{path}: the model was trained with {(n - N_SELF) // (N_OTHER + 1)} slots "
                f"({n} inputs), not {slots}"
            )
        return cls(model, space, flatten=flatten, name=name or "ppo")

    def reset(self) -> None:
        """Nothing to forget: the model acts on each observation alone."""

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        """Nothing to do: obstacles reach the model through the observation."""

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        """The model's deterministic action, as a world-frame velocity (m/s)."""
        x, frame = to_robot_frame(obs, self.slots)
        x.pop("lidar", None)
        if self.flatten:
            x = gym.spaces.flatten(self.dict_space, x)
        action, _ = self.model.predict(x, deterministic=True)
        return frame.to_world(np.clip(action, -1.0, 1.0))

    def last_extras(self) -> dict[str, Any]:
        """Nothing per decision to record (no values or attention)."""
        return {}


def sb3_vec_env(venv: Any, *, robot_frame: bool = False, flatten: bool = False) -> Any:
    """A ``socnav_mj.vector.SocNavVectorEnv`` as a Stable-Baselines3 ``VecEnv``.

    SB3's contract: ``step_wait`` returns (obs, rewards, dones, infos) with one info dict
    per world; an ended world's next observation is already the new episode's, its last
    one in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` set on a
    timeout. ``robot_frame=True`` shows and drives every world as ``RobotFrame`` does
    (``flatten`` as there). Needs the ``sb3`` extra (stable-baselines3).
    """
    from socnav_mj.errors import ConfigError

    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        raise ConfigError(
            "sb3_vec_env needs Stable-Baselines3: pip install 'socnav_mj[sb3]'"
        ) from None
    if venv.autoreset_mode != gym.vector.AutoresetMode.SAME_STEP:
        raise ConfigError("sb3_vec_env needs a vector env made with autoreset_mode='same_step'")
    if robot_frame:
        _require_goal_frame_env(venv, "sb3_vec_env(robot_frame=True)")
    global _SB3VecEnv
    if _SB3VecEnv is None:
        _SB3VecEnv = _define_sb3_vec_env(VecEnv)
    return _SB3VecEnv(venv, robot_frame, flatten)


_SB3VecEnv: Any = None


def _define_sb3_vec_env(base: type) -> type:
    """The adapter class, defined on first use so that SB3 stays an optional import."""

    class SB3VecEnv(base):
        def __init__(self, venv: Any, robot_frame: bool, flatten: bool) -> None:
            self.venv, self.robot_frame, self.flatten = venv, robot_frame, flatten
            single = venv.single_observation_space
            if robot_frame:
                self.slots = env_slots(single)
                self.dict_space = robot_frame_space(single, self.slots)
                obs_space = (
                    gym.spaces.flatten_space(self.dict_space) if flatten else self.dict_space
                )
                act_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
            else:
                obs_space, act_space = single, venv.single_action_space
            super().__init__(venv.num_envs, obs_space, act_space)
            self._frames: list[Frame] = [Frame(1.0, 0.0, 1.0)] * venv.num_envs
            self._actions: np.ndarray | None = None

        def _world_obs(self, obs: dict[str, np.ndarray], k: int) -> Any:
            one = {key: v[k] for key, v in obs.items()}
            if not self.robot_frame:
                return one
            out, self._frames[k] = to_robot_frame(one, self.slots)
            return gym.spaces.flatten(self.dict_space, out) if self.flatten else out

        def _batch(self, obs: dict[str, np.ndarray]) -> Any:
            if not self.robot_frame:
                return obs
            rows = [self._world_obs(obs, k) for k in range(self.num_envs)]
            if self.flatten:
                return np.stack(rows)
            return {key: np.stack([r[key] for r in rows]) for key in rows[0]}

        def _terminal(self, final: dict[str, np.ndarray]) -> Any:
            if not self.robot_frame:
                return final
            out, _ = to_robot_frame(final, self.slots)
            return gym.spaces.flatten(self.dict_space, out) if self.flatten else out

        def reset(self) -> Any:
            seeds = [s for s in self._seeds] if any(s is not None for s in self._seeds) else None
            options = self._options[0] if any(self._options) else None  # refused if given
            obs, _ = self.venv.reset(seed=seeds, options=options)
            self._reset_seeds()
            self._reset_options()
            return self._batch(obs)

        def step_async(self, actions: np.ndarray) -> None:
            a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)
            if self.robot_frame:
                a = np.stack(
                    [
                        f.to_world(np.clip(x, -1.0, 1.0))
                        for f, x in zip(self._frames, a, strict=True)
                    ]
                )
            self._actions = a

        def step_wait(self) -> Any:
            obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
            dones = terminated | truncated
            infos: list[dict[str, Any]] = []
            for k in range(self.num_envs):
                done = bool(dones[k])
                src = info["final_info"] if done else info  # gymnasium's masked arrays
                d = {
                    key: v[k]
                    for key, v in src.items()
                    if not key.startswith("_")
                    and key not in ("final_obs", "final_info")
                    and src["_" + key][k]
                }
                if done:
                    d["terminal_observation"] = self._terminal(info["final_obs"][k])
                    d["TimeLimit.truncated"] = bool(truncated[k] and not terminated[k])
                infos.append(d)
            return self._batch(obs), rewards.astype(np.float32), dones, infos

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            """World k's entry of a per-world attribute (an array or list of num_envs
            items, e.g. ``theta``, ``scenarios``); the vector env's own one otherwise."""
            value = getattr(self.venv, attr_name)
            rows = self._indices(indices)
            if self._per_world(value):
                return [value[k] for k in rows]
            return [value] * len(rows)

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            current = getattr(self.venv, attr_name, None)
            rows = self._indices(indices)
            if self._per_world(current):
                for k in rows:
                    current[k] = value
            elif rows == list(range(self.num_envs)):
                setattr(self.venv, attr_name, value)
            else:
                raise ConfigError(
                    f"{attr_name!r} is the vector env's, not per world: set it for all worlds"
                )

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kw: Any):
            """The vector env's method, once, for all worlds (the worlds are one env:
            calling it for some of them only is refused rather than applied to all)."""
            if self._indices(indices) != list(range(self.num_envs)):
                raise ConfigError(
                    f"env_method({method_name!r}) acts on all worlds of the vector env at "
                    "once; call it without indices"
                )
            return [getattr(self.venv, method_name)(*args, **kw)] * self.num_envs

        def _per_world(self, value: Any) -> bool:
            return isinstance(value, (list, np.ndarray)) and len(value) == self.num_envs

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False] * len(self._indices(indices))

        def _indices(self, indices: Any) -> list[int]:
            if indices is None:
                return list(range(self.num_envs))
            return [indices] if isinstance(indices, int) else list(indices)

    return SB3VecEnv
