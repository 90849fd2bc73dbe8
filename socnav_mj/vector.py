"""Many worlds in one MuJoCo model, stepped as one: a gymnasium ``VectorEnv``.

``SocNavVectorEnv`` runs N independent episodes of one environment. Their worlds live in
one compiled model (``socnav_mj.world.builder.build_vector_world``, at least 100 m apart:
``world_spacing``), so a
control step is one ``mj_step`` call per physics sample for all of them; events,
rewards and observations are computed for all worlds at once. Each world keeps its own
generator, crowd and ORCA simulator, so world k's episode is the single env's on the
same seed and actions (tests/test_vector.py; the only float noise is MuJoCo's contact
geometry, computed in global coordinates 100 m off the origin for worlds k > 0, and with
obstacles the order of contacts: shells and a body per obstacle here, explicit pairs and
the world body there; docs/differences.md).

Autoreset: ``next_step`` (gymnasium's default: the step after an episode ends resets
that world and returns its first observation, reward 0) or ``same_step`` (the ending
step already returns the next episode's first observation; the last one is in
``info["final_obs"]`` and its info in ``info["final_info"]``, which Stable-Baselines3
needs: socnav_mj.wrappers.SB3VecEnv).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from socnav_mj import events, observation, robot, sensing
from socnav_mj.config import EnvConfig
from socnav_mj.crowd.batch import CrowdBatch
from socnav_mj.env_setup import SceneLike, resolve_env
from socnav_mj.errors import ConfigError, InvalidActionError, SocNavError
from socnav_mj.obstacles import ObstacleSet
from socnav_mj.reward import TERMS, reward
from socnav_mj.scenarios import Scenario, sample
from socnav_mj.sim import VectorSimulator
from socnav_mj.types import CollisionTest, Kinematics, LidarFrame
from socnav_mj.world.builder import WORLD_SPACING, build_vector_world
from socnav_mj.world.rays import RayCaster, beam_angles

_OUTCOMES = np.array([None if o is None else o.value for o in events.OUTCOME_CODES], dtype=object)


class SocNavVectorEnv(VectorEnv):
    """``num_envs`` episodes of one socnav_mj environment in one MuJoCo model.

    Arguments are SocNavEnv's (``env_name``, ``config``, ``scene``, keyword shortcuts)
    plus ``num_envs``, ``autoreset_mode`` and ``spacing`` (m between worlds; default the
    larger of 100 m and ``world_spacing``, which no agent or ray can cross in an episode).
    Actions are (num_envs, 2), as the single env's; observations the single env's Dict
    with a leading num_envs axis; ``info`` holds the single env's keys as arrays
    (gymnasium's vector convention, each with a ``_key`` mask). ``reset(seed=s)`` seeds
    world i with ``s + i`` (a list seeds each). The single env's ``predict_humans`` and
    rendering are not offered here.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        env_name: str = "SimpleCircle",
        num_envs: int = 8,
        *,
        config: EnvConfig | dict[str, Any] | None = None,
        scene: SceneLike = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        spacing: float | None = None,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ConfigError(
                "the vector env does not render; record single envs (socnav-render) instead"
            )
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ConfigError(f"num_envs must be a positive integer, got {num_envs!r}")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int)
            or max_episode_steps < 1
        ):
            raise ConfigError(
                f"max_episode_steps must be a positive integer (or None), got {max_episode_steps!r}"
            )
        self.max_episode_steps = max_episode_steps
        """A step limit per world as gymnasium's TimeLimit sets it (``gymnasium.make_vec``
        passes a spec's ``max_episode_steps``): a world truncates at that many steps."""
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        cfg, self.scene = resolve_env(env_name, config, scene, options)
        self.cfg: EnvConfig = cfg
        self.obstacles = self.scene.obstacles() if self.scene else []
        self._obstacle_set = ObstacleSet(self.obstacles)
        self.num_envs = num_envs
        self.dt = cfg.physics.control_dt
        self.n_max = cfg.capacity
        arena = self.scene.spec if self.scene else None
        needed = world_spacing(cfg, self.obstacles)
        if spacing is None:
            spacing = max(WORLD_SPACING, needed)
        elif not spacing >= needed:
            raise ConfigError(
                f"spacing={spacing} m lets worlds reach each other; use at least {needed:.0f} m"
            )
        self.spacing = spacing
        self.world = build_vector_world(
            num_envs, self.n_max, cfg.physics, arena=arena, spacing=spacing
        )
        self.sim = VectorSimulator(self.world)
        self.crowd = CrowdBatch(cfg.crowd, self.dt, num_envs, self.n_max, self.obstacles)
        sensors = cfg.sensors
        rays = sensors.lidar.enabled or sensors.occlusion
        self._rays = [RayCaster(self.world, k) for k in range(num_envs)] if rays else None
        self._beams = beam_angles(sensors.lidar.beams, sensors.lidar.fov_deg)
        self.unicycle = cfg.robot.kinematics == Kinematics.UNICYCLE
        self._crowdnav_test = cfg.collision_test == CollisionTest.CROWDNAV
        single = self._single_spaces()
        self.single_observation_space, self.single_action_space = single
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        a = self.world.handles[0].n_agents
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._sensor_rngs: list[np.random.Generator | None] = [None] * num_envs
        self.scenarios: list[Scenario | None] = [None] * num_envs
        self._radii = np.zeros((num_envs, a))
        self._active = np.zeros((num_envs, a), dtype=bool)
        self._goals = np.zeros((num_envs, 2))
        self._robot_radius = np.zeros(num_envs)
        self._v_pref = np.zeros(num_envs)
        self.theta = np.zeros(num_envs)
        self.time = np.zeros(num_envs)
        self._unicycle = [(0.0, 0.0)] * num_envs
        self._needs_reset = np.zeros(num_envs, dtype=bool)
        self._started = False

    def _single_spaces(self) -> tuple[gym.spaces.Dict, gym.spaces.Box]:
        lidar = self.cfg.sensors.lidar
        obs = observation.observation_space(self.n_max, len(self.obstacles), lidar)
        v = np.float32(self.cfg.scenario.robot_v_pref)
        if self.unicycle:
            w = np.float32(self.cfg.robot.max_turn_rate)
            act = gym.spaces.Box(
                np.array([0, -w], np.float32), np.array([v, w], np.float32), dtype=np.float32
            )
        else:
            act = gym.spaces.Box(-v, v, shape=(2,), dtype=np.float32)
        return obs, act

    # ------------------------------------------------------------------ episodes

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start a new episode in every world; ``seed`` an int (world i gets seed + i), a
        list (one per world) or None (each world's generator goes on, or a fresh one)."""
        self._check_open()
        if options is not None and not isinstance(options, dict):
            raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
        if options:
            raise ConfigError(
                f"reset options are not supported by the vector env: {sorted(options)}"
            )
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"reset needs {self.num_envs} seeds, got {len(seeds)}")
        for k, s in enumerate(seeds):
            if s is not None or self._rngs[k] is None:
                self._rngs[k], _ = seeding.np_random(s)
            self._start_episode(k)
        self._needs_reset[:] = False
        self._started = True
        every = np.ones(self.num_envs, bool)
        n_humans = np.array([s.n_humans for s in self.scenarios])
        return self._observations(), {
            "time": self.time.copy(),
            "n_humans": n_humans,
            "_time": every,
            "_n_humans": every,
        }

    def _start_episode(self, k: int) -> None:
        """World k's part of SocNavEnv.reset, drawing from world k's generator."""
        rng = self._rngs[k]
        scenario = sample(rng, self.cfg.scenario, self.obstacles)
        self.scenarios[k] = scenario
        positions, self._radii[k], self._active[k] = scenario.agent_layout(self._radii.shape[1])
        self.world.state.reset_world(k, positions, self._radii[k], self._active[k])
        self.crowd.start(k, scenario)
        lidar = self.cfg.sensors.lidar
        if self._rays is not None and (lidar.noise_std > 0 or lidar.dropout > 0):
            self._sensor_rngs[k] = np.random.default_rng(int(rng.integers(2**63)))
        goal_dir = scenario.robot_goal - scenario.robot_start
        self.theta[k] = float(np.arctan2(goal_dir[1], goal_dir[0]))
        self.time[k] = 0.0
        self._unicycle[k] = (0.0, 0.0)
        self._goals[k] = scenario.robot_goal
        self._robot_radius[k] = scenario.robot_radius
        self._v_pref[k] = scenario.robot_v_pref

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every world: batched (obs, rewards, terminations, truncations, info) in
        gymnasium's VectorEnv layout, ended worlds reset per ``autoreset_mode``."""
        self._check_open()
        if not self._started:
            raise SocNavError("call reset() before step()")
        actions = self._validate_actions(actions)
        n, a = self.num_envs, self._radii.shape[1]
        pos, vel = self.world.state.pos, self.world.state.vel
        setpoints = np.zeros((n, a, 2))
        stepping = ~self._needs_reset
        shaped = bool(self.cfg.reward.goal_progress)
        progress = np.zeros(n)
        live = np.flatnonzero(stepping).tolist()
        if shaped:
            for k in live:
                progress[k] = math.hypot(*(pos[k, 0] - self._goals[k]))
        if self.unicycle:
            for k in live:
                setpoints[k, 0], self.theta[k], self._unicycle[k] = robot.velocity_command(
                    (actions[k, 0], actions[k, 1]),
                    self.scenarios[k].robot_v_pref,
                    float(self.theta[k]),
                    self._unicycle[k],
                    self.dt,
                    self.cfg.robot,
                )
        elif live:  # none live: every world only resets this step (next-step autoreset)
            acts, v_pref = actions.tolist(), self._v_pref.tolist()
            setpoints[live, 0] = [robot.holonomic_velocity(*acts[k], v_pref[k]) for k in live]
        setpoints[:, 1:] = self.crowd.setpoints(pos, vel, stepping)
        if self._crowdnav_test:  # before the step: current positions and velocities
            hits = events.crowdnav_collision(
                pos[:, 1:] - pos[:, :1], vel[:, 1:] - setpoints[:, :1],
                self._radii[:, 1:] + self._radii[:, :1], self.dt,
            )  # fmt: skip
            crowdnav_hit = (hits & self._active[:, 1:]).any(axis=1)
        ev = self.sim.step(setpoints)
        self.time[stepping] += self.dt
        d_min = events.batch_min_surface_distances(ev.trace, self._radii, self._active)
        self.crowd.mark_arrivals(pos[:, 1:], stepping)
        if not self.unicycle:  # heading along the command: libm's atan2, as the single env
            cmd = setpoints[:, 0].tolist()
            for k in live:
                vx, vy = cmd[k]
                if vx != 0.0 or vy != 0.0:
                    self.theta[k] = math.atan2(vy, vx)
        robot_pos, goals, radius = pos[:, 0].tolist(), self._goals.tolist(), self._robot_radius
        success = np.zeros(n, dtype=bool)
        for k in live:  # math.hypot, as events.reached: the same rounding at the goal's edge
            (x, y), (gx, gy) = robot_pos[k], goals[k]
            success[k] = math.hypot(x - gx, y - gy) < radius[k]
            if shaped:
                progress[k] -= math.hypot(x - gx, y - gy)
        # as the single env: a contact, or bodies that end the step overlapping
        collision = crowdnav_hit if self._crowdnav_test else ev.robot_human_contact | (d_min < 0.0)
        obstacle_hit = ev.robot_obstacle_contact | self._end_at_walls(pos[:, 0])
        hit = collision | obstacle_hit
        code = events.batch_outcome(hit, success, self.time, self.cfg.time_limit)
        timeout = code == 3
        r, terms = reward(
            hit, success, d_min, self.dt, self.cfg.reward, timeout=timeout, progress=progress
        )
        terminated = (code == 1) | (code == 2)
        truncated = timeout.copy()
        if self.max_episode_steps is not None:  # TimeLimit's: the step count, info untouched
            truncated |= ~terminated & (np.rint(self.time / self.dt) >= self.max_episode_steps)
        resetting = self._needs_reset.copy()
        r = np.where(resetting, 0.0, r)
        terminated &= ~resetting
        truncated &= ~resetting
        ended = {
            "time": self.time.copy(),
            "d_min": d_min,
            "discomfort": d_min < self.cfg.reward.discomfort_dist,
            "collision": collision,
            "obstacle_collision": obstacle_hit,
            "outcome": _OUTCOMES[code],
            "human_pairs": _object_array(ev.human_pairs),
            **{t: np.asarray(terms[t], dtype=float) for t in TERMS},
        }
        done = terminated | truncated
        final = None
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            for k in np.flatnonzero(resetting).tolist():
                self._start_episode(k)
            self._needs_reset = done
            obs = self._observations()
            fresh = resetting  # these worlds only reset this step
        else:
            obs = self._observations()
            fresh = done  # these worlds end and reset in this step
            if done.any():
                final = (_worlds(obs, done), _masked(ended, done))
                for k in np.flatnonzero(done).tolist():
                    self._start_episode(k)
                new = self._observations(done)
                for key in obs:
                    obs[key][done] = new[key]
        info = _masked(ended, ~fresh)
        if fresh.any():  # gymnasium: a world that reset reports its reset info
            info["time"] = np.where(fresh, 0.0, info["time"] if "time" in info else 0.0)
            info["_time"] = np.ones(n, dtype=bool)
            n_humans = [s.n_humans if f else 0 for s, f in zip(self.scenarios, fresh, strict=True)]
            info["n_humans"], info["_n_humans"] = np.array(n_humans), fresh.copy()
        if final is not None:
            info["final_obs"], info["final_info"] = final
            info["_final_obs"], info["_final_info"] = done.copy(), done.copy()
        return obs, r, terminated, truncated, info

    # ------------------------------------------------------------------ helpers

    def _validate_actions(self, actions: Any) -> np.ndarray:
        try:
            a = np.asarray(actions)
        except (TypeError, ValueError):
            a = np.asarray(None)
        if a.dtype.kind not in "iuf":  # strings, objects, complex, bools: not velocities
            raise InvalidActionError(
                f"actions must be ({self.num_envs}, 2) numbers, got {actions!r}"
            )
        a = a.astype(float, copy=False)
        if a.shape != (self.num_envs, 2):
            raise InvalidActionError(
                f"actions must have shape ({self.num_envs}, 2), got shape {np.shape(actions)}"
            )
        bad = ~np.isfinite(a).all(axis=1) & ~self._needs_reset
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InvalidActionError(f"action of world {k} contains NaN or inf: {a[k].tolist()}")
        return a

    def _visible(self, k: int) -> np.ndarray | None:
        """World k's perceived humans (as SocNavEnv._visible_humans)."""
        pos, n = self.world.state.pos[k], self.scenarios[k].n_humans
        rays = self._rays[k] if self._rays is not None else None
        return sensing.perceived(
            pos[0], float(self.theta[k]), pos[1 : n + 1], self.cfg.sensors, rays
        )

    def _observations(self, worlds: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every world's observation, or with ``worlds`` (bool (N,)) the flagged worlds'
        only, in world order (after resets: a noisy lidar draws from its world's generator
        once per observation, as the single env does). Each row is its world's own
        arithmetic, whatever the batch."""
        pos, vel = self.world.state.pos, self.world.state.vel
        rows = slice(None) if worlds is None else np.flatnonzero(worlds)
        which = range(self.num_envs) if worlds is None else rows.tolist()
        if worlds is not None:
            pos, vel = pos[rows], vel[rows]
        present = self._active[rows, 1:]
        visible = None
        if self.cfg.sensors.partial:
            visible = present.copy()
            for j, k in enumerate(which):
                n = self.scenarios[k].n_humans
                visible[j, :n] = self._visible(k)
        lidar = None
        cfg = self.cfg.sensors.lidar
        if self._rays is not None and cfg.enabled:
            lidar = np.full((len(which), len(self._beams)), cfg.range, dtype=np.float32)
            for j, k in enumerate(which):
                angles = self._beams
                if cfg.frame != LidarFrame.WORLD:
                    angles = angles + sensing.lidar_reference(
                        cfg.frame, pos[j, 0], self._goals[k], float(self.theta[k])
                    )
                dist = self._rays[k].cast(0, angles, cfg.height, cfg.range)[0]
                lidar[j] = observation.lidar_reading(dist, cfg, self._sensor_rngs[k])
        points = self._obstacle_set.nearest(pos[:, 0]) if self.obstacles else None
        return observation.make_observations(
            pos[:, 0],
            vel[:, 0],
            self._robot_radius[rows],
            self._goals[rows],
            self._v_pref[rows],
            self.theta[rows],
            pos[:, 1:],
            vel[:, 1:],
            self._radii[rows, 1:],
            present if visible is None else visible,
            obstacle_points=points,
            obstacle_radius=self.cfg.physics.wall_margin,
            lidar=lidar,
        )

    def _end_at_walls(self, robots: np.ndarray) -> np.ndarray:
        """(N,) robots ending the step within the obstacles' contact margin, as
        SocNavEnv._ends_at_a_wall (MuJoCo lists that contact only at the next step)."""
        walls = self.crowd.crowds[0].obstacles
        if not len(walls):
            return np.zeros(len(robots), dtype=bool)
        return walls.distances(robots) - self._radii[:, 0] < self.cfg.physics.wall_margin

    def __reduce_ex__(self, protocol: Any) -> Any:
        """Pickling and ``copy.deepcopy`` end here with one line, as SocNavEnv's do."""
        raise SocNavError(
            "a SocNavVectorEnv cannot be pickled or copied (MuJoCo's MjSpec cannot): make "
            "another in the process that needs it, or use gymnasium.make_vec(..., "
            'vectorization_mode="async") to run single envs in subprocesses'
        )

    def close_extras(self, **kwargs: Any) -> None:
        self.crowd = None

    def _check_open(self) -> None:
        if self.crowd is None:
            raise SocNavError("this vector env is closed: make a new one")


def world_spacing(cfg: EnvConfig, obstacles: list) -> float:
    """Metres between world origins so that no agent, contact or ray of one world can reach
    another: twice the farthest an agent can get from its origin within the time limit (the
    scene and scenario extent plus the fastest speed times the time limit), plus the lidar's
    range and a metre."""
    sc = cfg.scenario
    points = [sc.circle_radius + sc.human_v_pref_range[1], sc.square_width / 2]
    points += [abs(x) for x in (*sc.region_a, *sc.region_b)]
    points += [abs(x) for p in (sc.robot_start, sc.robot_goal) if p is not None for x in p]
    points += [math.hypot(*o.center) + math.hypot(*o.half) for o in obstacles]
    speed = max(sc.human_v_pref_range[1], sc.human_v_pref, sc.robot_v_pref)
    lidar = cfg.sensors.lidar.range if cfg.sensors.lidar.enabled else 0.0
    return 2.0 * (max(points) + speed * cfg.time_limit) + lidar + 1.0


_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """gymnasium's AutoresetMode (or its value) or 'next_step' / 'same_step'."""
    for name, m in _MODES.items():
        if mode in (m, m.value, name):
            return m
    if mode in (AutoresetMode.DISABLED, AutoresetMode.DISABLED.value, "disabled"):
        raise ConfigError(
            "autoreset_mode 'disabled' is not supported; use 'next_step' or 'same_step'"
        )
    raise ConfigError(f"autoreset_mode must be 'next_step' or 'same_step', got {mode!r}")


def _object_array(items: list) -> np.ndarray:
    out = np.empty(len(items), dtype=object)
    out[:] = items
    return out


def _world(batch: dict[str, np.ndarray], k: int) -> dict[str, Any]:
    """World k's entries of a batched dict (its private ``_`` masks left out): copies of
    its rows, its scalars as they are (a 1-D array's element is already a new scalar)."""
    return {
        key: v[k].copy() if v.ndim > 1 else v[k]
        for key, v in batch.items()
        if not key.startswith("_") and key not in ("final_obs", "final_info")
    }


_BLANK = {"d_min": np.inf}
"""What a step key holds for a world that reports no step (otherwise 0, False or None)."""


def _masked(batch: dict[str, np.ndarray], valid: np.ndarray) -> dict[str, np.ndarray]:
    """gymnasium's vector info: each key's array (worlds not ``valid`` blanked) and its
    ``_key`` mask (one copy of ``valid``, shared by the keys: they all hold the same)."""
    out: dict[str, np.ndarray] = {}
    if not valid.any():  # as gymnasium: a key no world reports is absent
        return out
    blank = np.flatnonzero(~valid).tolist()
    mask = valid.copy()
    for key, v in batch.items():
        if blank:
            v = v.copy()
            v[blank] = _BLANK.get(key, None if v.dtype == object else 0)
        out[key], out["_" + key] = v, mask
    return out


def _worlds(batch: dict[str, np.ndarray], done: np.ndarray) -> np.ndarray:
    """Object array (N,): ``_world(batch, k)`` where ``done[k]``, None elsewhere."""
    out = np.full(len(done), None, dtype=object)
    for k in np.flatnonzero(done).tolist():
        out[k] = _world(batch, k)
    return out
