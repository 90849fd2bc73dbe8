"""The Scenario record and the helpers every crossing type's sampler shares.

A scenario is everything random about an episode's start: the robot's start
and goal, and each human's start, goal, radius, preferred speed and crowd
model. It is sampled by a pure function of the generator (no global RNG, no
simulator), so an episode is reproducible from its seed alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from socnav_mj.config import AGENT_RADIUS, ScenarioConfig
from socnav_mj.errors import ScenarioError
from socnav_mj.jit import kernel
from socnav_mj.obstacles import always_free
from socnav_mj.types import CrowdMix, HumanModel


@dataclass(frozen=True)
class Scenario:
    """Initial conditions of one episode. Positions in m (world frame), speeds in m/s.

    Attributes:
        robot_start, robot_goal: (2,).
        robot_radius, robot_v_pref: scalars.
        human_starts, human_goals: (N, 2).
        human_radii, human_v_pref: (N,).
        human_models: (N,) int8 values of ``HumanModel``.
    """

    robot_start: np.ndarray
    robot_goal: np.ndarray
    robot_radius: float
    robot_v_pref: float
    human_starts: np.ndarray
    human_goals: np.ndarray
    human_radii: np.ndarray
    human_v_pref: np.ndarray
    human_models: np.ndarray

    @property
    def n_humans(self) -> int:
        return len(self.human_radii)

    def agent_layout(self, n_agents: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The world's agent arrays for this episode: positions (n_agents, 2), radii
        (n_agents,) and which agents take part; robot first, then the humans, then unused
        slots (default radius; the world parks them)."""
        n = self.n_humans
        active = np.zeros(n_agents, dtype=bool)
        active[: n + 1] = True
        radii = np.full(n_agents, AGENT_RADIUS)
        radii[0] = self.robot_radius
        radii[1 : n + 1] = self.human_radii
        positions = np.zeros((n_agents, 2))
        positions[0] = self.robot_start
        positions[1 : n + 1] = self.human_starts
        return positions, radii, active

    def __post_init__(self) -> None:
        for name in (
            "robot_start",
            "robot_goal",
            "human_starts",
            "human_goals",
            "human_radii",
            "human_v_pref",
            "human_models",
        ):
            getattr(self, name).setflags(write=False)


def draw_attributes(rng: np.random.Generator, cfg: ScenarioConfig) -> tuple[float, float]:
    """One human's (radius, v_pref): uniform when randomized (v_pref drawn first), else
    the fixed values."""
    if cfg.randomize_attributes:
        u_v, u_r = rng.random(2).tolist()
        return uniform(*cfg.human_radius_range, u_r), uniform(*cfg.human_v_pref_range, u_v)
    return cfg.human_radius, cfg.human_v_pref


def uniform(low: float, high: float, u: float) -> float:
    """``rng.uniform(low, high)`` from the ``u = rng.random()`` it draws: numpy computes
    low + (high - low) * u in doubles (the same floats, tests/test_scenarios.py), and a
    sampler that takes its ``u`` from one ``rng.random(k)`` call saves ~1 us a draw."""
    low = float(low)
    return low + (float(high) - low) * u


def draw_models(rng: np.random.Generator, cfg: ScenarioConfig) -> np.ndarray:
    """Per-human crowd model: all ORCA, all SF, or an independent coin per human (diverse)."""
    n = cfg.n_humans
    if cfg.human_model == CrowdMix.ORCA:
        return np.full(n, HumanModel.ORCA, dtype=np.int8)
    if cfg.human_model == CrowdMix.SOCIAL_FORCE:
        return np.full(n, HumanModel.SOCIAL_FORCE, dtype=np.int8)
    sf = rng.random(n) < cfg.sf_probability
    return np.where(sf, HumanModel.SOCIAL_FORCE, HumanModel.ORCA).astype(np.int8)


Free = Callable[[np.ndarray, float], bool]
"""free(point, radius): True when a disc there keeps its clearance from every obstacle."""


@kernel
def too_close(point: np.ndarray, others: np.ndarray, min_dist: np.ndarray) -> bool:
    """True if ``point`` (2,) is closer than ``min_dist`` (K,) to any row of ``others`` (K, 2):
    libm's hypot, as numpy's (compiled, socnav_mj.jit: every placement try calls it)."""
    x, y = point[0], point[1]
    for j in range(others.shape[0]):
        if math.hypot(others[j, 0] - x, others[j, 1] - y) < min_dist[j]:
            return True
    return False


def assemble(
    rng: np.random.Generator,
    cfg: ScenarioConfig,
    starts: np.ndarray,
    goals: np.ndarray,
    radii: np.ndarray,
    v_pref: np.ndarray,
) -> Scenario:
    """The Scenario of placed humans, with the robot's fixed endpoints and drawn crowd models."""
    robot_start, robot_goal = robot_endpoints(cfg)
    return Scenario(
        robot_start=robot_start,
        robot_goal=robot_goal,
        robot_radius=cfg.robot_radius,
        robot_v_pref=cfg.robot_v_pref,
        human_starts=starts,
        human_goals=goals,
        human_radii=radii,
        human_v_pref=v_pref,
        human_models=draw_models(rng, cfg),
    )


def placement_args(cfg: ScenarioConfig) -> tuple:
    """What every compiled placement (socnav_mj.scenarios.placement) takes as ``common``:
    the attribute draws (``draw_attributes``: whether randomized, then r_lo, r_hi, v_lo,
    v_hi, the fixed radius and v_pref), the robot's endpoints and radius, the clearance
    and the tries, as plain floats and arrays for numba."""
    robot_start, robot_goal = robot_endpoints(cfg)
    (r_lo, r_hi), (v_lo, v_hi) = cfg.human_radius_range, cfg.human_v_pref_range
    attributes = np.array([r_lo, r_hi, v_lo, v_hi, cfg.human_radius, cfg.human_v_pref], float)
    return (
        cfg.randomize_attributes,
        attributes,
        robot_start,
        robot_goal,
        float(cfg.robot_radius),
        float(cfg.clearance),
        cfg.max_tries,
    )


def place_start_goal_pairs(
    rng: np.random.Generator,
    cfg: ScenarioConfig,
    free: Free,
    endpoints: Callable[[np.random.Generator], tuple[Callable[[], np.ndarray], ...]],
) -> Scenario:
    """Crossings whose starts keep r_h + r_other + clearance from earlier starts (the
    robot's included) and goals from earlier goals (square and flow, SPEC section 2).

    ``endpoints(rng)`` is called once per human, after its attributes are drawn, and
    returns (draw_start, draw_goal): samplers of one candidate point each.
    """
    robot_start, robot_goal = robot_endpoints(cfg)
    n = cfg.n_humans
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii, v_pref = np.zeros(n), np.zeros(n)
    # placed points, the robot's first (row 0), and their owners' radii
    start_pts, goal_pts, owner_r = np.zeros((n + 1, 2)), np.zeros((n + 1, 2)), np.zeros(n + 1)
    start_pts[0], goal_pts[0], owner_r[0] = robot_start, robot_goal, cfg.robot_radius
    max_tries, clearance, open_scene = cfg.max_tries, cfg.clearance, free is always_free
    for i in range(n):
        radius, speed = draw_attributes(rng, cfg)
        radii[i], v_pref[i] = radius, speed
        draw_start, draw_goal = endpoints(rng)
        min_dist = radius + owner_r[: i + 1] + clearance
        for draw, points, out in (
            (draw_start, start_pts[: i + 1], starts),
            (draw_goal, goal_pts[: i + 1], goals),
        ):
            for _ in range(max_tries):
                p = draw()
                if not too_close(p, points, min_dist) and (open_scene or free(p, radius)):
                    break
            else:
                raise placement_error(cfg, i)
            out[i] = p
        start_pts[i + 1], goal_pts[i + 1], owner_r[i + 1] = starts[i], goals[i], radius
    return assemble(rng, cfg, starts, goals, radii, v_pref)


def placement_error(cfg: ScenarioConfig, index: int) -> ScenarioError:
    return ScenarioError(
        f"could not place human {index + 1} of {cfg.n_humans} ({cfg.max_tries} tries, "
        f"{cfg.max_restarts} restarts; "
        f"{cfg.crossing.value} crossing, R={cfg.circle_radius} m, w={cfg.square_width} m): "
        "use fewer humans, a larger area or smaller radii (in a scene: or fewer obstacles "
        "in the crowd's area)"
    )


def robot_endpoints(cfg: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """Robot start (0, -R) and goal (0, +R), the same in every scenario (SPEC section 1),
    unless the config (or a scene's sites) sets them."""
    r = cfg.circle_radius
    start = np.array([0.0, -r]) if cfg.robot_start is None else np.array(cfg.robot_start, float)
    goal = np.array([0.0, r]) if cfg.robot_goal is None else np.array(cfg.robot_goal, float)
    return start, goal
