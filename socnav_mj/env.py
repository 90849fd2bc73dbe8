"""The gymnasium environment: wires the layers in a fixed order, no domain math inside.

scenario -> world state -> crowd setpoints + robot action -> physics ->
events / reward / observation. See ``socnav_mj.registration`` for the ids.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from socnav_mj import events, observation, robot, sensing
from socnav_mj.config import EnvConfig
from socnav_mj.crowd import Crowd
from socnav_mj.env_setup import SceneLike, resolve_env
from socnav_mj.errors import ConfigError, InvalidActionError, SocNavError, suggest
from socnav_mj.obstacles import ObstacleSet
from socnav_mj.reward import reward
from socnav_mj.scenarios import Scenario, sample
from socnav_mj.sim import Simulator
from socnav_mj.types import CollisionTest, Kinematics, LidarFrame, Outcome
from socnav_mj.world import build_world
from socnav_mj.world.rays import RayCaster, beam_angles


class SocNavEnv(gym.Env):
    """Robot navigation through a physical crowd (SPEC sections 1-4).

    Action: ``Box(2)``, the robot's world-frame velocity in m/s; norms above
    v_pref are scaled down; non-finite values raise InvalidActionError. With
    ``robot.kinematics = "unicycle"``: (v, omega), see ``socnav_mj.config.RobotConfig``.
    Observation: see ``socnav_mj.observation``.
    Info every step: ``time``, ``d_min``, ``discomfort``, ``collision``,
    ``obstacle_collision``, ``outcome``, ``human_pairs`` and the reward terms.
    Collision and success terminate; the time limit truncates. A robot contact with an
    obstacle is a collision too (``info["obstacle_collision"]``; ``info["collision"]`` is
    for humans only).

    ``scene`` (a path, a bare name from socnav_mj/assets/scenes, a Scene or an MjSpec)
    adds walls and obstacles; the observation then gains ``obstacles`` (W, 5): the
    nearest point of each obstacle to the robot, in the humans' layout (px, py, 0, 0, r)
    with r = ``physics.wall_margin``, and ``obstacles_mask`` (W,).

    ``reset(options={"scenario": Scenario})`` replays a given scenario instead of
    sampling one (its human count must not exceed ``n_max``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        env_name: str = "SimpleCircle",
        *,
        config: EnvConfig | dict[str, Any] | None = None,
        render_mode: str | None = None,
        scene: SceneLike = None,
        **options: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode={render_mode!r} is not supported (use 'rgb_array')")
        cfg, self.scene = resolve_env(env_name, config, scene, options)
        self.obstacles = self.scene.obstacles() if self.scene else []
        self._obstacle_set = ObstacleSet(self.obstacles)
        self.cfg: EnvConfig = cfg
        self.render_mode = render_mode
        self.dt = self.cfg.physics.control_dt
        self.n_max = self.cfg.capacity
        arena = self.scene.spec if self.scene else None
        self.world = build_world(self.n_max, self.cfg.physics, arena=arena)
        self.sim = Simulator(self.world)
        self.crowd = Crowd(self.cfg.crowd, self.dt, self.obstacles)
        lidar = self.cfg.sensors.lidar
        self.observation_space = observation.observation_space(
            self.n_max, len(self.obstacles), lidar
        )
        sensors = self.cfg.sensors
        self._rays = RayCaster(self.world) if lidar.enabled or sensors.occlusion else None
        self._beams = beam_angles(lidar.beams, lidar.fov_deg)
        self._sensor_rng: np.random.Generator | None = None
        self._visible: np.ndarray | None = None
        v = np.float32(self.cfg.scenario.robot_v_pref)
        self.unicycle = self.cfg.robot.kinematics == Kinematics.UNICYCLE
        self._crowdnav_test = self.cfg.collision_test == CollisionTest.CROWDNAV
        if self.unicycle:  # (v, omega); values outside are clipped to these bounds
            w = np.float32(self.cfg.robot.max_turn_rate)
            self.action_space = gym.spaces.Box(
                np.array([0, -w], np.float32), np.array([v, w], np.float32), dtype=np.float32
            )
        else:  # components bounded by v_pref; larger vectors are scaled down to v_pref
            self.action_space = gym.spaces.Box(-v, v, shape=(2,), dtype=np.float32)
        self._unicycle = (0.0, 0.0)
        self._shaped = bool(self.cfg.reward.goal_progress)
        self._partial = self.cfg.sensors.partial
        self.scenario: Scenario | None = None
        self._renderer = None
        self._framed = None  # the scenario the renderer's view was framed for
        self._done = True
        self._command = np.zeros(2)

    # ------------------------------------------------------------------ episode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """A new episode: (observation, info). ``options={"scenario": Scenario}`` replays
        a given scenario instead of drawing one from the seed."""
        scenario = _scenario_option(options)
        super().reset(seed=seed)
        if scenario is None:
            scenario = sample(self.np_random, self.cfg.scenario, self.obstacles)
        elif scenario.n_humans > self.n_max:
            raise ConfigError(f"scenario has {scenario.n_humans} humans but n_max={self.n_max}")
        self.scenario = scenario
        n = scenario.n_humans
        positions, self._radii, self._active = scenario.agent_layout(self.world.handles.n_agents)
        self.world.state.reset(positions, self._radii, self._active)
        self.crowd.start(scenario)
        lidar = self.cfg.sensors.lidar
        if self._rays is not None and (lidar.noise_std > 0 or lidar.dropout > 0):
            # the sensor's own stream, drawn from the episode's generator after the scenario
            self._sensor_rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        goal_dir = scenario.robot_goal - scenario.robot_start
        self.theta = float(np.arctan2(goal_dir[1], goal_dir[0]))
        self.time = 0.0
        self._pending: np.ndarray | None = None
        self._command = np.zeros(2)
        self._unicycle = (0.0, 0.0)
        self._trace = scenario.robot_start[None, None].astype(float)  # the robot's start
        self._goal_xy = scenario.robot_goal.tolist()
        self._done = False
        return self._observation(), {"time": 0.0, "n_humans": n}

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One control step (its physics substeps): (obs, reward, terminated, truncated,
        info); the action is a world-frame velocity (holonomic) or (v, omega) (unicycle)."""
        if self._done:
            raise SocNavError("the episode has ended (or never started): call env.reset() first")
        v = self._velocity_command(self._validate_action(action))
        self._command = v
        goal = self.scenario.robot_goal
        shaped = self._shaped  # the default reward needs no distances
        before = math.hypot(*(self.world.state.pos[0] - goal)) if shaped else 0.0
        human_sp = self._pending if self._pending is not None else self._crowd_setpoints()
        self._pending = None
        n = self.scenario.n_humans
        setpoints = np.zeros((self.world.handles.n_agents, 2))
        setpoints[0] = v
        setpoints[1 : n + 1] = human_sp
        crowdnav_hit = self._crowdnav_collision(v) if self._crowdnav_test else False
        ev = self.sim.step(setpoints)
        self._trace = ev.trace  # a fresh array every step: kept, not copied
        self.time += self.dt
        vx, vy = v.tolist()
        if not self.unicycle and (vx != 0.0 or vy != 0.0):
            # libm's atan2: numpy's float64 arctan2 is the same except on AVX-512 CPUs, where
            # numpy has its own SIMD loop (1 ulp apart at times); the vector env uses libm's too
            self.theta = math.atan2(vy, vx)

        pos = self.world.state.pos
        d_min = events.min_surface_distance(ev.trace, self._radii, n)
        self.crowd.mark_arrivals(pos[1 : n + 1])
        # a contact at any substep, or bodies that end the step overlapping: MuJoCo would
        # list that contact only at the next step's first substep
        collision = crowdnav_hit if self._crowdnav_test else ev.robot_human_contact or d_min < 0.0
        obstacle_hit = ev.robot_obstacle_contact or self._ends_at_a_wall(pos[0])
        hit = collision or obstacle_hit
        success = events.reached(pos[0].tolist(), self._goal_xy, self.scenario.robot_radius)
        outcome = events.outcome(hit, success, self.time, self.cfg.time_limit)
        r, terms = reward(
            hit,
            success,
            d_min,
            self.dt,
            self.cfg.reward,
            timeout=outcome is Outcome.TIMEOUT,
            progress=before - math.hypot(*(pos[0] - goal)) if shaped else 0.0,
        )
        terminated = outcome in (Outcome.COLLISION, Outcome.SUCCESS)
        truncated = outcome is Outcome.TIMEOUT
        self._done = terminated or truncated
        info = {
            "time": self.time,
            "d_min": d_min,
            "discomfort": d_min < self.cfg.reward.discomfort_dist,
            "collision": collision,
            "obstacle_collision": obstacle_hit,
            "outcome": None if outcome is None else outcome.value,
            "human_pairs": ev.human_pairs,
            **{k: float(t) for k, t in terms.items()},
        }
        return self._observation(), float(r), terminated, truncated, info

    def _ends_at_a_wall(self, robot: np.ndarray) -> bool:
        """Whether the robot ends the step within the obstacles' contact margin: a contact
        MuJoCo lists only at the next step's first substep (as for humans, d_min < 0)."""
        if not self.obstacles:
            return False
        gap = self._obstacle_set.distances(robot)[0] - self._radii[0]
        return bool(gap < self.cfg.physics.wall_margin)

    def _crowdnav_collision(self, command: np.ndarray) -> bool:
        """CrowdNav's test before the step (CollisionTest.CROWDNAV): the humans at their
        current velocities against the robot at its new command."""
        n = self.scenario.n_humans
        pos, vel = self.world.state.pos, self.world.state.vel
        radii = self._radii[1 : n + 1] + self._radii[0]
        hits = events.crowdnav_collision(
            pos[1 : n + 1] - pos[0], vel[1 : n + 1] - command, radii, self.dt
        )
        return bool(hits.any())

    # ------------------------------------------------------------------ crowd queries

    def _crowd_setpoints(self) -> np.ndarray:
        state = self.world.state
        return self.crowd.world_setpoints(state.pos, state.vel)

    def predict_humans(self) -> dict[str, np.ndarray]:
        """Humans' next positions and velocities as the crowd models set them now.

        Side-effect free for the episode: the same setpoints drive the next
        ``step`` (they are computed once and reused), so a planner that queries
        the env sees exactly what will be commanded. Returns padded
        ``positions`` and ``velocities`` (n_max, 2) and ``mask`` (n_max,), which, like
        the observation's, covers only the humans the robot perceives.
        """
        if self._done:
            raise SocNavError("predict_humans() needs a running episode: call env.reset() first")
        if self._pending is None:
            self._pending = self._crowd_setpoints()
        n = self.scenario.n_humans
        vel = np.zeros((self.n_max, 2))
        vel[:n] = self._pending
        pos = np.zeros((self.n_max, 2))
        pos[:n] = self.world.state.pos[1 : n + 1] + self._pending * self.dt
        mask = np.zeros(self.n_max)
        mask[:n] = 1.0
        if self._visible is not None:  # what the robot does not perceive, it cannot query
            mask[:n] = self._visible
            pos[:n][~self._visible] = vel[:n][~self._visible] = 0.0
        return {"positions": pos, "velocities": vel, "mask": mask}

    def agent_states(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of (positions, velocities), each (N + 1, 2): the robot in row 0, then
        this episode's humans (recorders and tools read state here, not in MjData)."""
        n = self.scenario.n_humans
        pos, vel = self.world.state.snapshot()
        return pos[: n + 1], vel[: n + 1]

    def robot_trace(self) -> np.ndarray:
        """The robot's positions (S + 1, 2) at every physics sample of the last step, its
        start included (sampled every ``trace_dt`` s)."""
        return self._trace[:, 0].copy()

    @property
    def trace_dt(self) -> float:
        """Seconds between the samples of ``robot_trace``."""
        return self.dt / self.sim.n_samples

    @property
    def robot_command(self) -> np.ndarray:
        """The robot's velocity setpoint (vx, vy) of the last step, clipped to v_pref."""
        return self._command.copy()

    def standing_humans(self) -> np.ndarray:
        """(N,) bool: humans that reached their goal and now stand still."""
        return self.crowd.standing()

    # ------------------------------------------------------------------ helpers

    def _validate_action(self, action: Any) -> tuple[float, float]:
        what = "(v, omega) in m/s and rad/s" if self.unicycle else "(vx, vy) in m/s"
        try:
            a = np.asarray(action)
        except (TypeError, ValueError):
            a = np.asarray(None)
        if a.dtype.kind not in "iuf":  # strings, objects, complex, bools: not a velocity
            raise InvalidActionError(f"action must be 2 numbers {what}, got {action!r}")
        if a.shape != (2,):
            raise InvalidActionError(
                f"action must have shape (2,) ({what}), got shape {np.shape(action)}"
            )
        x, y = a.astype(float).tolist()
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InvalidActionError(f"action contains NaN or inf: {[x, y]}")
        return x, y

    def _velocity_command(self, action: tuple[float, float]) -> np.ndarray:
        """The robot's world-frame velocity setpoint for a valid action
        (socnav_mj.robot.velocity_command)."""
        v, self.theta, self._unicycle = robot.velocity_command(
            action, self.scenario.robot_v_pref, self.theta, self._unicycle, self.dt, self.cfg.robot
        )
        return v

    def _visible_humans(self) -> np.ndarray | None:
        """(N,) bool of the humans the robot perceives now; None: all (the default)."""
        if not self._partial:
            return None
        pos, n = self.world.state.pos, self.scenario.n_humans
        return sensing.perceived(pos[0], self.theta, pos[1 : n + 1], self.cfg.sensors, self._rays)

    def _observation(self) -> dict[str, np.ndarray]:
        s, n = self.scenario, self.scenario.n_humans
        pos, vel = self.world.state.pos, self.world.state.vel
        self._visible = self._visible_humans()
        return observation.make_observation(
            pos[0],
            vel[0],
            s.robot_radius,
            s.robot_goal,
            s.robot_v_pref,
            self.theta,
            pos[1 : n + 1],
            vel[1 : n + 1],
            s.human_radii,
            self.n_max,
            obstacle_points=self._obstacle_points(pos[0]),
            obstacle_radius=self.cfg.physics.wall_margin,
            lidar=self._scan(),
            visible=self._visible,
        )

    def _scan(self) -> np.ndarray | None:
        """The lidar's reading now (None without a lidar); beam angles about
        ``lidar_reference()``."""
        lidar = self.cfg.sensors.lidar
        if self._rays is None or not lidar.enabled:
            return None
        angles = self._beams
        if lidar.frame != LidarFrame.WORLD:
            angles = angles + self.lidar_reference()
        dist, _ = self._rays.cast(0, angles, lidar.height, lidar.range)
        return observation.lidar_reading(dist, lidar, self._sensor_rng)

    def lidar_reference(self) -> float:
        """The world angle (rad) of the lidar's zero beam offset now (``sensors.lidar.frame``:
        0 for ``world``); recordings keep it so a video draws the beams where they were."""
        robot = self.world.state.pos[0]
        return sensing.lidar_reference(
            self.cfg.sensors.lidar.frame, robot, self.scenario.robot_goal, self.theta
        )

    def _obstacle_points(self, robot_pos: np.ndarray) -> np.ndarray | None:
        """Nearest point (W, 2) of each obstacle to the robot, or None in an open scene."""
        if not self.obstacles:
            return None
        return self._obstacle_set.nearest(robot_pos[None])[0]

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self.scenario is None:
            raise SocNavError("render() needs an episode: call env.reset() first")
        from socnav_mj.world.render import FrameState, SceneRenderer, scenario_extent

        s, n = self.scenario, self.scenario.n_humans
        if self._renderer is None:
            self._renderer = SceneRenderer(self.world)
        if self._framed is not s:  # once an episode: the view frames its starts and goals
            self._renderer.extent = scenario_extent(
                s.human_starts, s.human_goals, [s.robot_start, s.robot_goal], self.obstacles
            )
            self._framed = s
        pos = self.world.state.pos
        state = FrameState(
            pos[0].copy(),
            pos[1 : n + 1].copy(),
            s.human_models,
            self.crowd.standing(),
            self.time,
            pos[None, 0],
            pos[None, 1 : n + 1],
        )
        return self._renderer.render(state, goal=s.robot_goal, radii=s.human_radii)

    def __reduce_ex__(self, protocol: Any) -> Any:
        """Pickling and ``copy.deepcopy`` end here with one line instead of a TypeError
        from deep inside (MuJoCo's MjSpec cannot be pickled)."""
        raise SocNavError(
            "a SocNavEnv cannot be pickled or copied (MuJoCo's MjSpec cannot): make another "
            "with gymnasium.make(env.spec) and reset it with the same seed"
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer, self._framed = None, None


RESET_OPTIONS = ("scenario",)
"""The keys ``SocNavEnv.reset(options=...)`` understands."""


def _scenario_option(options: Any) -> Scenario | None:
    """The scenario to replay from reset's ``options``, None to sample one; anything but a
    dict of known keys is a one-line error (a typo would otherwise be a silent no-op)."""
    if options is None:
        return None
    if not isinstance(options, dict):
        raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = [k for k in options if k not in RESET_OPTIONS]
    if unknown:
        raise ConfigError(
            f"unknown reset option {unknown[0]!r}{suggest(unknown[0], RESET_OPTIONS)}"
        )
    scenario = options.get("scenario")
    if scenario is not None and not isinstance(scenario, Scenario):
        raise ConfigError(
            f"reset option 'scenario' must be a socnav_mj.scenarios.Scenario, "
            f"got {type(scenario).__name__}"
        )
    return scenario
