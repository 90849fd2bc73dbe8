"""Frozen configuration dataclasses whose defaults are the published numbers (SPEC).

Every component reads its own dataclass; ``EnvConfig`` nests them. Configs
round-trip through plain dicts (``to_dict`` / ``from_dict``) so a run's fully
resolved config can be written as JSON, and accept dotted overrides such as
``"crowd.social_force.v0=2.1"``. Unknown keys fail with the nearest valid name.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import typing
from dataclasses import dataclass, field
from typing import Any, TypeVar

from socnav_mj.errors import ConfigError, suggest
from socnav_mj.types import (
    CollisionTest,
    Crossing,
    CrowdMix,
    Kinematics,
    LidarFrame,
    StandingPlace,
    WallDistance,
)

T = TypeVar("T")


AGENT_RADIUS = 0.3
"""m: CrowdNav's agent radius, the default for the robot, fixed-size humans and the
placeholder size of agents that take no part in an episode."""


@dataclass(frozen=True)
class ScenarioConfig:
    """Where agents start and go (SPEC sections 1-2). Lengths in m, speeds in m/s."""

    crossing: Crossing = Crossing.CIRCLE
    n_humans: int = 5
    circle_radius: float = 4.0
    """R: circle radius for circle crossing; the robot starts at (0, -R), goal (0, R) in both."""
    square_width: float = 10.0
    """w: side of the square region used by square crossing."""
    human_model: CrowdMix = CrowdMix.ORCA
    sf_probability: float = 0.5
    """Per-human probability of Social Force in a diverse crowd."""
    standing_share: float = 0.0
    """Per-human probability of standing the whole episode (its goal is where it starts:
    its own start, or where ``standing_place`` puts it): people who wait or talk. Drawn
    after the placement, so the other draws of a seed are unchanged. CrowdNav's ``mixed``
    training rule has static humans, and soc-nav-training's Social Force humans stalled
    near their starts (docs/generalization.md, H11)."""
    standing_place: StandingPlace = StandingPlace.START
    """Where those humans stand (socnav_mj.types.StandingPlace): at their start, or near the
    robot's path. ``path`` draws after every other draw too."""
    randomize_attributes: bool = True
    human_radius_range: tuple[float, float] = (AGENT_RADIUS, 0.5)
    human_v_pref_range: tuple[float, float] = (0.5, 1.5)
    human_radius: float = AGENT_RADIUS
    human_v_pref: float = 1.0
    robot_radius: float = AGENT_RADIUS
    robot_v_pref: float = 1.0
    clearance: float = 0.2
    """Extra spacing between sampled starts (and goals) beyond the radii sum."""
    max_tries: int = 1000
    """Rejection-sampling tries per human before the scene is started over."""
    max_restarts: int = 20
    """Whole-scene restarts before giving up with a ScenarioError."""
    region_a: tuple[float, float, float, float] = (-6.0, -4.0, -1.0, 1.0)
    region_b: tuple[float, float, float, float] = (4.0, 6.0, -1.0, 1.0)
    """Flow crossing: (xmin, xmax, ymin, ymax) of the two ends; each human starts in one
    and heads for the other (direction drawn per human)."""
    robot_start: tuple[float, float] | None = None
    robot_goal: tuple[float, float] | None = None
    """Override the robot's (0, -R) -> (0, R); scenes may also set them with sites."""

    def validate(self) -> None:
        if self.n_humans < 0:
            raise ConfigError(f"scenario.n_humans must be >= 0, got {self.n_humans}")
        if self.n_humans > 200:
            raise ConfigError(f"scenario.n_humans={self.n_humans} is too large (at most 200)")
        for name in ("circle_radius", "square_width", "robot_radius", "robot_v_pref"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"scenario.{name} must be > 0, got {getattr(self, name)}")
        for name in ("human_radius_range", "human_v_pref_range"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ConfigError(f"scenario.{name} must satisfy 0 < low <= high, got {(lo, hi)}")
        if not 0.0 <= self.sf_probability <= 1.0:
            raise ConfigError(
                f"scenario.sf_probability must be in [0, 1], got {self.sf_probability}"
            )
        if not 0.0 <= self.standing_share <= 1.0:
            raise ConfigError(
                f"scenario.standing_share must be in [0, 1], got {self.standing_share}"
            )
        if self.max_tries < 1 or self.max_restarts < 1:
            raise ConfigError("scenario.max_tries and scenario.max_restarts must be >= 1")


@dataclass(frozen=True)
class OrcaConfig:
    """RVO2 parameters (SPEC section 3; CrowdNav's values)."""

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    time_horizon_obst: float = 2.0
    """Seconds ahead ORCA keeps clear of obstacles. SPEC's 5 s is CrowdNav's value from a
    world without obstacles (it changes nothing there); with walls, 5 s puts every wall
    within 8 m into every human's constraints, halving the step rate, while 2 s (3 m at
    1.5 m/s) is still ample to turn (docs/differences.md)."""
    radius_margin: float = 0.01
    """Added to each agent's true radius inside RVO2."""
    unit_pref_speed: bool = False
    """CrowdNav parity: preferred speed 1 m/s whatever v_pref (SPEC: v_pref)."""
    slowdown_distance: float = 1.0
    """Closer than this to its goal, the preferred velocity is the full remaining vector."""


@dataclass(frozen=True)
class SocialForceConfig:
    """Helbing-Molnar social force, the study's radius-adjusted displacement (SPEC section 3)."""

    tau: float = 0.5
    sigma: float = 0.3
    delta: float = 0.25
    v0: float | None = None
    """Repulsion strength V0 in m^2/s^2; None = the source agent's v_pref (the study's code)."""
    contact_distance: float | None = None
    """Subtracted from the centre distance of two agents; None = r_i + r_j (the paper, SPEC
    section 3); 1.0 = soc-nav-training's code (its humans keep ~0.4 m more room)."""
    fov_degrees: float = 200.0
    out_of_view_factor: float = 0.5
    wall_u0: float = 10.0
    wall_r: float = 0.2
    wall_distance: WallDistance = WallDistance.CENTRE
    """What the wall repulsion's distance is measured from (socnav_mj.types.WallDistance)."""
    epsilon: float = 1e-6

    def __post_init__(self) -> None:
        if self.contact_distance is not None and not self.contact_distance >= 0:
            raise ConfigError(
                "crowd.social_force.contact_distance must be >= 0 m (or null for r_i + r_j), "
                f"got {self.contact_distance}"
            )


@dataclass(frozen=True)
class CrowdConfig:
    """Pedestrian models and whether they react to the robot."""

    robot_visible: bool = True
    orca: OrcaConfig = field(default_factory=OrcaConfig)
    social_force: SocialForceConfig = field(default_factory=SocialForceConfig)
    routes: bool = True
    """In scenes, a human whose goal a wall hides heads for the first corner of its shortest
    way round (socnav_mj.crowd.routes); false: straight for the goal, as in open scenes."""


@dataclass(frozen=True)
class PhysicsConfig:
    """MuJoCo settings. See ``socnav_mj.world.builder`` for why these numbers.

    Velocity control with gain kv (a velocity actuator's force kv (u - v), built as
    damping plus an applied force: socnav_mj.world.state.VelocityDrive) on a body of
    mass m has time constant m/kv; ``actuator_time_constant`` fixes it for every agent
    (kv = m / tau), so all agents track setpoints alike regardless of mass.
    """

    control_dt: float = 0.25
    timestep: float = 0.025
    wall_timestep: float = 0.025
    """Physics step in scenes with obstacles (0.0125 s halves impact overlaps again, at
    twice the physics cost; the wall margin already keeps them at a millimetre)."""
    wall_margin: float = 0.05
    """MuJoCo contact margin of obstacles, in m: the solver brakes an agent heading into a
    wall from 5 cm out, so even a 1.5 m/s impact stops short of the surface (2 cm: up to
    2 cm of overlap at this step). A robot contact with an obstacle, i.e. a collision,
    therefore means "within 5 cm"; the observation gives obstacles this radius."""
    human_margin: float = 0.08
    """MuJoCo contact margin between two humans, in m (explicit contact pairs): the solver
    starts pushing two humans apart this far before they touch (they keep up to 8 cm of
    personal space from each other). Measured worst overlap at any physics sample over
    1,620 random-robot episodes: 0 cm at 0.08, 1.1 cm at 0.07, 2.2 cm at 0.05, 7.7 cm
    at 0 (bench/human_overlap.py, docs/differences.md).
    Robot-human contacts keep margin 0: a robot-human contact, i.e. a collision, still
    means the bodies touch."""
    sample_interval: float = 0.025
    """How often the trace samples positions and contacts (d_min, collisions, pairs):
    every physics step in open scenes, every other one at the wall step, so both kinds
    of scene measure at the same 0.025 s resolution (and walls cost less Python)."""
    actuator_time_constant: float = 0.02
    human_mass: float = 70.0
    robot_mass: float = 50.0
    agent_height: float = 1.7
    """Height of the visual cylinders; contact uses vertical capsules of the same radius."""

    def step_for(self, *, walls: bool) -> float:
        """The physics step of a world with or without obstacles."""
        return self.wall_timestep if walls else self.timestep

    def sample_stride(self, timestep: float) -> int:
        """Physics steps between trace samples at ``timestep`` (1 when they do not fit)."""
        n = round(self.control_dt / timestep)
        stride = max(1, round(self.sample_interval / timestep))
        return stride if n % stride == 0 else 1

    def validate(self) -> None:
        for name in ("timestep", "wall_timestep"):
            step = getattr(self, name)
            if not (self.control_dt > 0 and step > 0):
                raise ConfigError(f"physics.control_dt and physics.{name} must be > 0")
            ratio = self.control_dt / step
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ConfigError(
                    f"physics.{name}={step} must divide physics.control_dt="
                    f"{self.control_dt} (e.g. 0.025 -> 10 substeps)"
                )
        if not self.wall_margin >= 0:
            raise ConfigError(f"physics.wall_margin must be >= 0 m, got {self.wall_margin}")
        if not 0 <= self.human_margin <= 0.2:
            raise ConfigError(
                f"physics.human_margin must be in [0, 0.2] m, got {self.human_margin}"
            )
        if not self.sample_interval > 0:
            raise ConfigError(f"physics.sample_interval must be > 0, got {self.sample_interval}")
        if not self.actuator_time_constant > 0:
            raise ConfigError("physics.actuator_time_constant must be > 0")
        if self.human_mass <= 0 or self.robot_mass <= 0:
            raise ConfigError("physics masses must be > 0")


@dataclass(frozen=True)
class RewardConfig:
    """CrowdNav's reward (SPEC section 4)."""

    collision: float = -0.25
    success: float = 1.0
    discomfort_dist: float = 0.2
    discomfort_factor: float = 0.5
    goal_progress: float = 0.0
    """Reward per metre the robot comes closer to its goal in a step (a shaping term for
    RL from scratch, e.g. PPO; 0 = CrowdNav's reward, which pays only at the goal)."""


@dataclass(frozen=True)
class RobotConfig:
    """How the robot moves (its size and speed are the scenario's). Unicycle: actions
    (v, omega), v in [0, v_pref], |omega| <= ``max_turn_rate``; each control step the body
    turns by omega * dt, then moves along the new heading (CrowdNav's ActionRot)."""

    kinematics: Kinematics = Kinematics.HOLONOMIC
    max_turn_rate: float = math.pi
    """rad/s: pi/4 per 0.25 s step, the widest turn of CrowdNav's unicycle action set."""
    max_accel: float | None = None
    """m/s^2 bound on the change of v between steps (unicycle); None: none."""
    max_angular_accel: float | None = None
    """rad/s^2 bound on the change of omega between steps (unicycle); None: none."""

    def validate(self) -> None:
        if not self.max_turn_rate > 0:
            raise ConfigError(f"robot.max_turn_rate must be > 0 rad/s, got {self.max_turn_rate}")
        for name in ("max_accel", "max_angular_accel"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ConfigError(f"robot.{name} must be > 0 (or null), got {value}")


@dataclass(frozen=True)
class LidarConfig:
    """A planar range scan from the robot's centre by MuJoCo ray casting (observation key
    ``lidar``; socnav_mj.world.rays). Rays hit agents' bodies and obstacles, never the
    robot itself or agents that take no part in the episode. MuJoCo's rays do not hit a
    body from inside: in the rare deep overlap where the robot's centre lies within a
    human or an obstacle, the beams read that body's far side."""

    enabled: bool = False
    beams: int = 360
    fov_deg: float = 360.0
    """Spread of the beams about the reference direction (``frame``). A full circle has no
    duplicate beam at +-180 degrees."""
    frame: LidarFrame = LidarFrame.WORLD
    """The reference direction of the beams (socnav_mj.types.LidarFrame): world +x, the
    robot's heading, or the robot-to-goal direction."""
    range: float = 10.0
    """m; a beam that hits nothing reads this."""
    height: float = 0.5
    """m above the floor: crosses every agent's capsule and the scene walls (1 m high);
    lower obstacles are not seen."""
    noise_std: float = 0.0
    """Gaussian range noise in m (clipped to [0, range]), drawn per beam and step."""
    dropout: float = 0.0
    """Chance that a beam returns nothing (reads ``range``)."""

    def validate(self) -> None:
        if not 1 <= self.beams <= 4096:
            raise ConfigError(f"sensors.lidar.beams must be in [1, 4096], got {self.beams}")
        if not 0 < self.fov_deg <= 360:
            raise ConfigError(f"sensors.lidar.fov_deg must be in (0, 360], got {self.fov_deg}")
        if not 0 < self.range <= 100:
            raise ConfigError(f"sensors.lidar.range must be in (0, 100] m, got {self.range}")
        if not self.height > 0:
            raise ConfigError(f"sensors.lidar.height must be > 0 m, got {self.height}")
        if not self.noise_std >= 0:
            raise ConfigError(f"sensors.lidar.noise_std must be >= 0 m, got {self.noise_std}")
        if not 0 <= self.dropout < 1:
            raise ConfigError(f"sensors.lidar.dropout must be in [0, 1), got {self.dropout}")


@dataclass(frozen=True)
class SensorsConfig:
    """What the robot senses. By default CrowdNav's full observability: every human's
    state; ``fov_deg``, ``range`` and ``occlusion`` hide some (mask 0, zeros)."""

    lidar: LidarConfig = field(default_factory=LidarConfig)
    fov_deg: float = 360.0
    """Humans whose centre lies outside this cone about the robot's heading are hidden."""
    range: float | None = None
    """m between centres beyond which humans are hidden; None: no limit."""
    occlusion: bool = False
    """Hide humans whose centre is behind an obstacle or another human, seen along a ray
    from the robot's centre at the lidar's height."""

    def validate(self) -> None:
        self.lidar.validate()
        if not 0 < self.fov_deg <= 360:
            raise ConfigError(f"sensors.fov_deg must be in (0, 360], got {self.fov_deg}")
        if self.range is not None and not self.range > 0:
            raise ConfigError(f"sensors.range must be > 0 m (or null), got {self.range}")

    @property
    def partial(self) -> bool:
        """True if some humans may be hidden."""
        return self.fov_deg < 360 or self.range is not None or self.occlusion


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an environment; one of these per registered id."""

    name: str = "SimpleCircle"
    time_limit: float = 25.0
    n_max: int | None = None
    """Observation and model capacity; None = scenario.n_humans."""
    scene: str | None = None
    """MJCF scene with walls and obstacles (a path; bare names are looked up in
    socnav_mj/assets/scenes); None = the open arena."""
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    crowd: CrowdConfig = field(default_factory=CrowdConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    collision_test: CollisionTest = CollisionTest.CONTACT
    """A robot-human collision is a MuJoCo contact (default), or ``crowdnav``: CrowdNav's
    test of the humans' previous velocities against the robot's command, for numbers
    comparable with CrowdNav-family simulators (socnav_mj.types.CollisionTest)."""

    @property
    def capacity(self) -> int:
        return self.scenario.n_humans if self.n_max is None else self.n_max

    def validate(self) -> EnvConfig:
        self.scenario.validate()
        self.physics.validate()
        self.sensors.validate()
        self.robot.validate()
        if not self.time_limit > 0:
            raise ConfigError(f"time_limit must be > 0, got {self.time_limit}")
        if self.n_max is not None and self.n_max < self.scenario.n_humans:
            raise ConfigError(
                f"n_max={self.n_max} is smaller than scenario.n_humans={self.scenario.n_humans}"
            )
        return self


# ---------------------------------------------------------------------------
# dict conversion and overrides


def to_dict(cfg: Any) -> dict[str, Any]:
    """Plain JSON-able dict of a config dataclass (enums become their values)."""

    def conv(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, enum.Enum):
            return v.value
        if isinstance(v, tuple):
            return [conv(x) for x in v]
        return v

    return conv(cfg)


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{where} must be a mapping, got {value!r}")
        return from_dict(tp, value, prefix=where + ".")
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None and type(None) in args:
            return None
        others = [a for a in args if a is not type(None)]
        return _coerce(value, others[0], where)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(value)
        except ValueError:
            choices = [m.value for m in tp]
            raise ConfigError(
                f"{where}={value!r} is not valid{suggest(str(value), map(str, choices))}"
            ) from None
    if origin is tuple:
        if not isinstance(value, (list, tuple)) or len(value) != len(args):
            raise ConfigError(f"{where} must be a list of {len(args)} numbers, got {value!r}")
        return tuple(
            _coerce(v, a, f"{where}[{i}]")
            for i, (v, a) in enumerate(zip(value, args, strict=False))
        )
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
            raise ConfigError(f"{where} must be an integer, got {value!r}")
        return int(value)
    if tp is float:
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise ConfigError(f"{where} must be a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
        return value
    return value


def from_dict(cls: type[T], data: dict[str, Any], *, prefix: str = "") -> T:
    """Build ``cls`` from a (possibly partial) nested dict; unknown keys raise ConfigError."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in data.items():
        if key not in names:
            full = [prefix + n for n in names]
            raise ConfigError(f"unknown config key {prefix + key!r}{suggest(prefix + key, full)}")
        kwargs[key] = _coerce(value, hints[key], prefix + key)
    return cls(**kwargs)


def deep_merge(base: dict[str, Any], updates: dict[str, Any]) -> dict[str, Any]:
    """A new nested dict: ``base`` with ``updates`` laid over it, key by key."""
    out = dict(base)
    for k, v in updates.items():
        both = isinstance(v, dict) and isinstance(out.get(k), dict)
        out[k] = deep_merge(out[k], v) if both else v
    return out


def nest(dotted: dict[str, Any]) -> dict[str, Any]:
    """``{"crowd.robot_visible": False}`` -> ``{"crowd": {"robot_visible": False}}``."""
    nested: dict[str, Any] = {}
    for key, value in dotted.items():
        node = nested
        *parents, leaf = key.strip().split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return nested


def merge(cfg: T, updates: dict[str, Any]) -> T:
    """Return ``cfg`` with a nested dict of updates applied (validated like from_dict)."""
    return from_dict(type(cfg), deep_merge(to_dict(cfg), updates))


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """Turn ``["crowd.robot_visible=false", "time_limit=30"]`` into a nested dict.

    Values are parsed as JSON when possible (numbers, booleans, lists, null),
    else kept as strings.
    """
    flat: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"override {item!r} must look like key.subkey=value")
        key, raw = item.split("=", 1)
        try:
            flat[key] = json.loads(raw)
        except json.JSONDecodeError:
            flat[key] = raw
    return nest(flat)
