"""Evaluation metrics from recorded trajectories (SPEC section 7), numpy only.

Per episode: outcome, time, discomfort steps, closest distance, danger
distances, path length, human-human contacts. Over episodes: rates with
Wilson 95 % intervals, time to goal over successes, discomfort rate over all
steps, closest distance mean +- std, danger distance pooled over discomfort steps.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from socnav_mj import social_metrics as sm
from socnav_mj.types import Outcome

if TYPE_CHECKING:  # metrics read trajectories but sit below the recording layer
    from socnav_mj.trajectory import Trajectory

RATES = ("success", "collision", "timeout")


@dataclass(frozen=True)
class EpisodeMetrics:
    """Numbers of one episode (lengths in m, times in s).

    ``discomfort_steps`` counts steps with d_min < discomfort distance that did
    not end the episode (CrowdNav's "Danger" events: the collision step is
    counted as a collision, not as discomfort). ``danger_sum`` and ``danger_sum_sq``
    are the sums of d_min and d_min^2 over those steps (pooled over episodes they give
    the danger distance's mean and std). ``closest_distance`` is the smallest robot-human
    surface distance of the whole episode (negative when bodies overlapped).
    ``human_contacts`` counts contact onsets between human pairs.
    """

    outcome: str
    time: float
    n_steps: int
    discomfort_steps: int
    danger_sum: float
    closest_distance: float
    path_length: float
    human_contacts: int
    seed: int | None = None
    obstacle_hit: bool = False
    """The episode ended by touching an obstacle (not a human)."""
    danger_sum_sq: float = 0.0
    # the field's social metrics (socnav_mj.social_metrics has each definition)
    path_efficiency: float = float("nan")
    path_irregularity: float = 0.0
    speed: float = 0.0
    rms_acceleration: float = float("nan")
    rms_jerk: float = float("nan")
    intimate_share: float = 0.0
    personal_share: float = 0.0
    min_ttc: float = float("inf")
    disturbance_speed_near: float = float("nan")
    disturbance_speed_far: float = float("nan")
    disturbance_heading_near: float = float("nan")
    disturbance_heading_far: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def contact_onsets(pair_steps: np.ndarray, pair_codes: np.ndarray) -> int:
    """Number of (pair, step) contacts whose pair was not touching in the previous step."""
    if len(pair_codes) == 0:
        return 0
    touching = set(zip(pair_steps.tolist(), pair_codes.tolist(), strict=False))
    return sum((s - 1, c) not in touching for s, c in touching)


def episode_metrics(traj: Trajectory, *, discomfort_dist: float = 0.2) -> EpisodeMetrics:
    d = np.asarray(traj.d_min, dtype=float)
    quiet = np.ones(len(d), dtype=bool)
    quiet[-1:] = False  # the final step is a success, collision or timeout event
    danger = quiet & (d < discomfort_dist)
    steps = np.diff(traj.robot_pos, axis=0)
    finite = d[np.isfinite(d)]
    intimate, personal = sm.space_shares(d)
    if len(traj.robot_trace) > 1:
        rms_a, rms_j = sm.rms_acceleration_jerk(traj.robot_trace, traj.trace_dt)
    else:  # trajectories recorded before the physics-rate trace
        rms_a = rms_j = float("nan")
    near_v, far_v, near_h, far_h = sm.human_disturbance(
        traj.robot_pos, traj.human_pos, traj.human_vel, traj.dt
    )
    return EpisodeMetrics(
        outcome=traj.outcome,
        time=traj.duration,
        n_steps=traj.n_steps,
        discomfort_steps=int(danger.sum()),
        danger_sum=float(d[danger].sum()),
        danger_sum_sq=float(np.square(d[danger]).sum()),
        closest_distance=float(finite.min()) if len(finite) else float("inf"),
        path_length=float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
        human_contacts=contact_onsets(traj.pair_steps, traj.pair_codes),
        seed=traj.seed,
        obstacle_hit=bool(
            traj.outcome == Outcome.COLLISION
            and len(traj.obstacle_collision)
            and traj.obstacle_collision[-1]
            and not traj.collision[-1]
        ),
        path_efficiency=sm.path_efficiency(traj.robot_pos),
        path_irregularity=sm.path_irregularity(traj.robot_pos),
        speed=sm.mean_speed(traj.robot_vel),
        rms_acceleration=rms_a,
        rms_jerk=rms_j,
        intimate_share=intimate,
        personal_share=personal,
        min_ttc=sm.min_time_to_collision(
            traj.robot_pos,
            traj.robot_vel,
            traj.robot_radius,
            traj.human_pos,
            traj.human_vel,
            traj.human_radii,
        ),
        disturbance_speed_near=near_v,
        disturbance_speed_far=far_v,
        disturbance_heading_near=near_h,
        disturbance_heading_far=far_h,
    )


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval for a binomial rate; (0, 1) when n == 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def mean_std(values: list[float | None], *, ddof: int = 0) -> tuple[float | None, float | None]:
    """(mean, std) of the values that are not None; (None, None) if none are. ``ddof`` 0
    for a spread over episodes (the study's time +- std), 1 for a sample of seeds (0 when
    there is only one)."""
    kept = [v for v in values if v is not None]
    if not kept:
        return None, None
    a = np.asarray(kept, dtype=float)
    return float(a.mean()), float(a.std(ddof=ddof)) if len(a) > ddof else 0.0


def aggregate(episodes: list[EpisodeMetrics]) -> dict[str, Any]:
    """Metrics over a set of episodes of one environment."""
    n = len(episodes)
    out: dict[str, Any] = {"episodes": n}
    for rate in RATES:
        k = sum(e.outcome == rate for e in episodes)
        out[rate] = k / n if n else 0.0
        out[f"{rate}_ci95"] = list(wilson_interval(k, n))
    hits = sum(e.obstacle_hit for e in episodes)
    out["collision_obstacle"] = hits / n if n else 0.0
    out["collision_human"] = out["collision"] - out["collision_obstacle"]
    out["time_to_goal_mean"], out["time_to_goal_std"] = mean_std(
        [e.time for e in episodes if e.outcome == Outcome.SUCCESS]
    )
    total_steps = sum(e.n_steps for e in episodes)
    n_danger = sum(e.discomfort_steps for e in episodes)
    out["discomfort_rate"] = n_danger / total_steps if total_steps else 0.0
    closest = [e.closest_distance for e in episodes if math.isfinite(e.closest_distance)]
    out["closest_distance_mean"], out["closest_distance_std"] = mean_std(closest)
    out["danger_distance_mean"] = out["danger_distance_std"] = None
    if n_danger:  # over the pooled discomfort steps (the study's "closest distance" +- std)
        mean = sum(e.danger_sum for e in episodes) / n_danger
        var = sum(e.danger_sum_sq for e in episodes) / n_danger - mean * mean
        out["danger_distance_mean"], out["danger_distance_std"] = mean, math.sqrt(max(var, 0.0))
    out["path_length_mean"], _ = mean_std([e.path_length for e in episodes])
    out["human_contacts_mean"], _ = mean_std([float(e.human_contacts) for e in episodes])
    ok = [e for e in episodes if e.outcome == Outcome.SUCCESS]
    out["path_efficiency_mean"] = _finite_mean([e.path_efficiency for e in ok])
    for key in SOCIAL_MEANS:
        out[f"{key}_mean"] = _finite_mean([getattr(e, key) for e in episodes])
    return out


SOCIAL_MEANS = (
    "path_irregularity",
    "speed",
    "rms_acceleration",
    "rms_jerk",
    "intimate_share",
    "personal_share",
    "min_ttc",
    "disturbance_speed_near",
    "disturbance_speed_far",
    "disturbance_heading_near",
    "disturbance_heading_far",
)
"""Episode fields averaged over every episode (their finite values) by ``aggregate``;
path efficiency is averaged over successful episodes only."""


def _finite_mean(values: list[float]) -> float | None:
    kept = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(kept)) if kept else None


def combine(per_env: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Suite aggregate: the plain mean of the environments' rates and means (SPEC section 7).

    Rate intervals are Wilson intervals of the pooled counts (equal to the plain
    mean when every environment ran the same number of episodes).
    """
    envs = list(per_env.values())
    out: dict[str, Any] = {"episodes": sum(e["episodes"] for e in envs)}
    for key in envs[0]:
        if key == "episodes" or key.endswith("_ci95"):
            continue
        vals = [e[key] for e in envs if e[key] is not None]
        out[key] = float(np.mean(vals)) if vals else None
    for rate in RATES:
        k = round(sum(e[rate] * e["episodes"] for e in envs))
        out[f"{rate}_ci95"] = list(wilson_interval(k, out["episodes"]))
    return out
