"""Run a policy over evaluation suites, across processes, and aggregate the metrics.

Test case i of an environment uses seed ``seed + i`` (CrowdNav's 1000 + i by
default), so every policy meets the same crowds. Work is split into chunks of
seeds; each worker process builds its env once per chunk. Workers use the
``spawn`` start method (safe after GL or torch initialised in the parent).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from socnav_mj import metrics
from socnav_mj.config import EnvConfig, deep_merge, to_dict
from socnav_mj.metrics import EpisodeMetrics
from socnav_mj.types import Kinematics, Outcome

PolicyFactory = Callable[[], Any]


@dataclass(frozen=True)
class EvalTask:
    """One environment of a suite: its name, human model and config updates."""

    env_name: str
    human_model: str | None = None
    updates: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.env_name if self.human_model is None else f"{self.env_name}/{self.human_model}"

    def make_env(self):
        from socnav_mj.env import SocNavEnv
        from socnav_mj.recording import Recorder

        opts = {} if self.human_model is None else {"human_model": self.human_model}
        return Recorder(SocNavEnv(self.env_name, config=self.updates, **opts))

    def resolved_config(self) -> EnvConfig:
        """The env's fully resolved config, as the env itself resolves it (validates the task)."""
        from socnav_mj.env_setup import resolve_env

        opts = {} if self.human_model is None else {"human_model": self.human_model}
        return resolve_env(self.env_name, self.updates, options=opts)[0]

    def validate(self) -> None:
        self.resolved_config()

    def check_first_episode(self, seed: int) -> None:
        """Reset this task's env once at ``seed``: a scene that leaves the crowd no room or
        covers the robot's start fails in one line before any worker, bar or output."""
        env = self.make_env()
        try:
            env.reset(seed=seed)
        finally:
            env.close()

    def for_robot(self, kinematics: Kinematics) -> EvalTask:
        """This task with the robot a policy drives (a unicycle policy, a unicycle robot)."""
        if Kinematics(kinematics) == Kinematics.HOLONOMIC:
            return self
        robot = {"robot": {"kinematics": Kinematics(kinematics).value}}
        return EvalTask(self.env_name, self.human_model, deep_merge(self.updates, robot))


@dataclass(frozen=True)
class VideoPlan:
    """Which evaluation episodes become videos: every collision, plus every ``every``-th
    test case (0 = none); each is saved as ``<env>_<policy>_seed<s>_<outcome>.mp4`` + .npz."""

    out: str
    every: int = 0
    collisions: bool = True
    first_seed: int = 1000

    def wants(self, seed: int, outcome: str) -> bool:
        periodic = self.every > 0 and (seed - self.first_seed) % self.every == 0
        return periodic or (self.collisions and outcome == Outcome.COLLISION)

    def save(self, traj, task: EvalTask, policy_name: str) -> None:
        from pathlib import Path

        from socnav_mj.recording import video as render
        from socnav_mj.trajectory import file_stem

        name = file_stem(task.env_name, policy_name, traj.seed, traj.outcome)
        traj.meta["policy"] = policy_name  # as socnav-render's recordings name it
        traj.save(Path(self.out) / f"{name}.npz")
        frames = render.replay_frames(traj, title=f"{task.label}  {policy_name}  seed {traj.seed}")
        render.write_video(frames, Path(self.out) / f"{name}.mp4")


def _run_chunk(
    task: EvalTask,
    policy_factory: PolicyFactory,
    seeds: list[int],
    on_episode: Callable[[], None] | None = None,
    videos: VideoPlan | None = None,
) -> list[EpisodeMetrics]:
    from socnav_mj.recording import run_episode

    env = task.make_env()
    policy = policy_factory()
    out = []
    discomfort = env.unwrapped.cfg.reward.discomfort_dist
    for s in seeds:
        traj = run_episode(env, policy, s)
        out.append(metrics.episode_metrics(traj, discomfort_dist=discomfort))
        if videos is not None and videos.wants(s, traj.outcome):
            videos.save(traj, task, policy.name)
        if on_episode:
            on_episode()
    env.close()
    return out


def _worker_init() -> None:
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def worker_pool(workers: int) -> cf.ProcessPoolExecutor:
    """Spawned evaluation workers with one torch thread each."""
    ctx = mp.get_context("spawn")
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init)


def _run_in(
    pool: cf.Executor,
    jobs: list[tuple[EvalTask, list[int]]],
    policy_factory: PolicyFactory,
    videos: VideoPlan | None,
    results: dict[int, list[EpisodeMetrics]],
    bar: Any,
) -> None:
    futs = {
        pool.submit(_run_chunk, t, policy_factory, s, None, videos): j
        for j, (t, s) in enumerate(jobs)
    }
    for fut in cf.as_completed(futs):
        j = futs[fut]
        results[j] = fut.result()
        bar.update(len(jobs[j][1]))


def evaluate(
    tasks: list[EvalTask],
    policy_factory: PolicyFactory,
    *,
    episodes: int,
    seed: int = 1000,
    workers: int = 1,
    chunk: int = 25,
    progress: bool = True,
    videos: VideoPlan | None = None,
    executor: cf.Executor | None = None,
) -> dict[str, Any]:
    """Evaluate a policy on each task with seeds ``seed .. seed + episodes - 1``.

    ``policy_factory`` must be picklable when ``workers > 1`` (a module-level
    function or a ``functools.partial`` of one). ``executor``: a process pool to run the
    chunks in instead of a new one (many evaluations in a row pay its start-up once);
    ``workers`` is then ignored. Chunks and seeds, hence results, do not depend on either.

    Returns ``{"configs": {label: resolved env config}, "envs": {label: metrics},
    "aggregate": metrics, "episodes": {label: [per-episode metrics]}}``.
    """
    from tqdm import tqdm

    kinematics = policy_factory().kinematics  # a unicycle policy gets a unicycle robot
    tasks = [t.for_robot(kinematics) for t in tasks]
    for t in tasks:
        t.validate()
    seeds = list(range(seed, seed + episodes))
    jobs = [(t, seeds[i : i + chunk]) for t in tasks for i in range(0, len(seeds), chunk)]
    results: dict[int, list[EpisodeMetrics]] = {}
    bar = tqdm(
        total=len(tasks) * episodes,
        desc="evaluating",
        unit="ep",
        disable=not progress,
        dynamic_ncols=True,
    )
    try:
        if executor is not None:
            _run_in(executor, jobs, policy_factory, videos, results, bar)
        elif workers <= 1:
            for j, (t, s) in enumerate(jobs):
                bar.set_postfix_str(t.label)
                results[j] = _run_chunk(t, policy_factory, s, lambda: bar.update(1), videos)
        else:
            with worker_pool(workers) as pool:
                _run_in(pool, jobs, policy_factory, videos, results, bar)
    finally:
        bar.close()
    per_env: dict[str, list[EpisodeMetrics]] = {t.label: [] for t in tasks}
    for j, (t, _) in enumerate(jobs):
        per_env[t.label].extend(results[j])
    envs = {label: metrics.aggregate(eps) for label, eps in per_env.items()}
    return {
        "configs": {t.label: to_dict(t.resolved_config()) for t in tasks},
        "envs": envs,
        "aggregate": metrics.combine(envs),
        "episodes": {label: [e.to_dict() for e in eps] for label, eps in per_env.items()},
    }


def outcome_string(episodes: list[dict[str, Any]]) -> str:
    """Episode outcomes in seed order as letters (S success, C collision, T timeout): a
    summary stays small and a test can replay any episode against it."""
    return "".join(e["outcome"][0].upper() for e in episodes)


def with_outcome_letters(doc: dict[str, Any]) -> dict[str, Any]:
    """An evaluation JSON with its ``per_episode`` lists replaced by ``outcomes``, one
    letter string per environment (the shipped summaries' form, a few kB for thousands
    of episodes); every aggregate metric is kept."""
    out = {k: v for k, v in doc.items() if k != "per_episode"}
    episodes = doc.get("per_episode") or {}
    out["outcomes"] = {env: outcome_string(eps) for env, eps in episodes.items()}
    return out


def default_workers() -> int:
    return max(1, min(os.cpu_count() or 1, 8))


def _fmt(v: float | None, digits: int = 2) -> str:
    """A table cell: a dash for none, and 0.00 for a value that rounds to zero (not -0.00,
    which a slightly negative closest distance gave)."""
    if v is None:
        return "—"
    text = f"{v:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def markdown_table(result: dict[str, Any], *, policy: str) -> str:
    """A Table-2-style markdown table: one row per environment plus the aggregate."""
    head = (
        "| env | policy | success | collision | timeout | time (s) | discomfort | "
        "closest (m) | danger (m) | path (m) | human contacts |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    rows = list(result["envs"].items())
    if len(rows) > 1:
        rows.append(("**aggregate**", result["aggregate"]))
    for label, m in rows:

        def rate(k: str, m: dict = m) -> str:
            lo, hi = m[f"{k}_ci95"]
            return f"{m[k]:.2f} [{lo:.2f}, {hi:.2f}]"

        def spread(k: str, m: dict = m) -> str:  # one dash where undefined (no humans)
            mean, std = m[f"{k}_mean"], m.get(f"{k}_std")
            return "—" if mean is None else _fmt(mean) + ("" if std is None else f" ± {_fmt(std)}")

        lines.append(
            f"| {label} | {policy} | {rate('success')} | {rate('collision')} | {rate('timeout')} | "
            f"{spread('time_to_goal')} | {_fmt(m['discomfort_rate'])} | "
            f"{spread('closest_distance')} | {spread('danger_distance')} | "
            f"{_fmt(m['path_length_mean'])} | {_fmt(m['human_contacts_mean'])} |"
        )
    return "\n".join(lines)


SOCIAL_COLUMNS = (
    ("path efficiency", "path_efficiency_mean", 2),
    ("irregularity (rad/m)", "path_irregularity_mean", 2),
    ("speed (m/s)", "speed_mean", 2),
    ("RMS acc (m/s²)", "rms_acceleration_mean", 2),
    ("RMS jerk (m/s³)", "rms_jerk_mean", 1),
    ("intimate", "intimate_share_mean", 3),
    ("personal", "personal_share_mean", 3),
    ("min TTC (s)", "min_ttc_mean", 2),
    ("Δspeed near / far (m/s²)", ("disturbance_speed_near_mean", "disturbance_speed_far_mean"), 2),
    (
        "turn near / far (rad/s)",
        ("disturbance_heading_near_mean", "disturbance_heading_far_mean"),
        2,
    ),
)


def social_table(result: dict[str, Any], *, policy: str) -> str:
    """The field's social metrics (socnav_mj.social_metrics), one row per environment plus
    the aggregate; path efficiency over successful episodes, the others over all."""
    head = "| env | policy | " + " | ".join(c[0] for c in SOCIAL_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(SOCIAL_COLUMNS) + 2)]
    rows = list(result["envs"].items())
    if len(rows) > 1:
        rows.append(("**aggregate**", result["aggregate"]))
    for label, m in rows:
        cells = []
        for _, key, digits in SOCIAL_COLUMNS:
            if isinstance(key, tuple):
                cells.append(" / ".join(_fmt(m.get(k), digits) for k in key))
            else:
                cells.append(_fmt(m.get(key), digits))
        lines.append(f"| {label} | {policy} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
