"""``socnav-eval``: evaluate a robot policy on a suite or one environment.

Prints a Table-2-style markdown table and optionally writes the metrics as JSON:
``{"policy", "suite", "episodes", "seed", "envs": {env: metrics}, "aggregate": metrics,
"per_episode": {env: [records]}}`` (``--outcomes-only``: ``"outcomes": {env: "SSCT..."}``
instead of the records).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from socnav_mj import evaluation, presets
from socnav_mj.cli.common import (
    MODEL_HELP,
    Parser,
    add_goal_horizon,
    check_episode_seeds,
    check_kinematics,
    env_name_from_id,
    one_line_errors,
    seed_arg,
)
from socnav_mj.config import parse_overrides
from socnav_mj.errors import ConfigError
from socnav_mj.files import (
    check_writable_dir,
    check_writable_file,
    folders_undone_on_error,
    write_json_atomic,
)
from socnav_mj.policies.factory import policy_factory
from socnav_mj.types import CrowdMix


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-eval", description=__doc__.split("\n")[0])
    p.add_argument(
        "--policy",
        help="orca, or with --model the expected kind "
        "(cadrl, lstm_rl, sarl) (default: orca, or the model's own)",
    )
    p.add_argument(
        "--model",
        metavar="DIR",
        help=MODEL_HELP,
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--suite", choices=sorted(presets.SUITES), help="evaluation suite (default: diverse-4)"
    )
    where.add_argument("--env", help="one environment, e.g. socnav_mj/LargeCircle-v0")
    p.add_argument(
        "--human-model",
        choices=[m.value for m in CrowdMix],
        help="crowd model with --env (default: the env's own, orca)",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=500,
        help="episodes per environment (default: 500; the study ran 50-200)",
    )
    p.add_argument("--seed", type=seed_arg, default=1000, help="test case i uses seed SEED + i")
    p.add_argument(
        "--workers",
        type=int,
        default=evaluation.default_workers(),
        help="parallel worker processes (default: CPU count)",
    )
    p.add_argument("--json", metavar="PATH", help="write the metrics as JSON (atomically)")
    p.add_argument(
        "--outcomes-only",
        action="store_true",
        help="with --json, keep each episode only as its outcome letter (S/C/T, in seed "
        "order, under 'outcomes') instead of its full record under 'per_episode': the "
        "compact form the shipped summaries use",
    )
    p.add_argument(
        "--metrics",
        choices=["study", "social"],
        default="study",
        help="the table printed: the study's Table 2 columns, or the field's social "
        "metrics (path efficiency, irregularity, speed, acceleration, jerk, proxemic "
        "shares, time to collision, human disturbance); the JSON always has both",
    )
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override an env config value, e.g. crowd.social_force.v0=2.1",
    )
    p.add_argument(
        "--video",
        metavar="DIR",
        help="save mp4 videos (+ .npz trajectories) of every collision episode",
    )
    p.add_argument(
        "--video-every",
        type=int,
        default=0,
        metavar="N",
        help="with --video, also every N-th test case (default: collisions only)",
    )
    add_goal_horizon(p)
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # videos render headless; set before mujoco loads
    args = build_parser().parse_args(argv)
    if args.video_every < 0:
        raise ConfigError(f"--video-every must be >= 0, got {args.video_every}")
    if args.video_every and not args.video:
        raise ConfigError("--video-every needs --video DIR")
    if args.outcomes_only and not args.json:
        raise ConfigError("--outcomes-only needs --json PATH")
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    check_episode_seeds(args.seed, args.episodes)
    if args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.video is not None and not args.video:
        raise ConfigError("--video needs a directory name")
    updates = parse_overrides(args.set)
    if args.env:
        name = env_name_from_id(args.env)
        tasks = [evaluation.EvalTask(name, args.human_model, updates)]
        suite = None
    else:
        if args.human_model:
            raise ConfigError("--human-model goes with --env; suites fix their own crowd models")
        suite = args.suite or "diverse-4"
        tasks = [evaluation.EvalTask(e, m, updates) for e, m in presets.suite(suite)]
    for t in tasks:
        t.validate()
    videos = (
        evaluation.VideoPlan(args.video, args.video_every, first_seed=args.seed)
        if args.video
        else None
    )
    factory = policy_factory(args.policy, args.model, args.goal_horizon)
    policy = factory()  # fail fast on an unknown policy or a bad model, before any worker
    kinematic = [check_kinematics([policy], t) for t in tasks]
    args.policy = policy.name
    json_folder = None if args.json is None else Path(args.json).parent
    with folders_undone_on_error(json_folder, args.video):  # a refused command leaves none
        if args.json is not None:
            check_writable_file(args.json, "--json")
        if args.video is not None:
            check_writable_dir(args.video, "--video")
        for t in kinematic:  # a scene with no room for the crowd fails before the bar
            t.check_first_episode(args.seed)
    result = evaluation.evaluate(
        tasks,
        factory,
        episodes=args.episodes,
        seed=args.seed,
        workers=min(args.workers, len(tasks) * args.episodes),
        progress=not args.no_progress,
        videos=videos,
    )
    title = suite if suite else tasks[0].label
    print(
        f"\n{args.policy} on {title}: {args.episodes} "
        f"episode{'s' if args.episodes != 1 else ''} per env, seeds "
        f"{args.seed}..{args.seed + args.episodes - 1}\n"
    )
    table = evaluation.social_table if args.metrics == "social" else evaluation.markdown_table
    print(table(result, policy=args.policy))
    if args.json:
        doc = {
            "policy": args.policy,
            "suite": suite,
            "env": None if suite else tasks[0].label,
            "episodes": args.episodes,
            "seed": args.seed,
            "overrides": updates,
            "configs": result["configs"],
            "envs": result["envs"],
            "aggregate": result["aggregate"],
            "per_episode": result["episodes"],
        }
        write_json_atomic(
            args.json, evaluation.with_outcome_letters(doc) if args.outcomes_only else doc
        )
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
