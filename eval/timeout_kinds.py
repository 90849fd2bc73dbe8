"""Diagnostic: what a model's timeouts look like, sorted into kinds from replayed episodes.

Why: a timeout can be a robot that stops among people (docs/generalization.md H11, H14),
one that never enters the crowd and parks in the open (H10's wandering), or one that keeps
moving without arriving. They call for different fixes, so each timeout of an evaluation
JSON (``socnav-eval --json``; its outcome letters name the episodes) is replayed with
``socnav-figure``'s episode runner and sorted by what the robot did in its last 10 s:

* ``stalled among people``: it stayed within ``STALL_M`` (1 m) of one spot while its
  nearest human, surface to surface, was within ``--near`` m (default 1.0) most of the time;
* ``stalled in the open``: it stayed within 1 m of one spot with nobody that near;
* ``roaming``: it moved farther than that.

Each row also gives the share of the way to the goal the robot got at most in the episode
(``reach``: the projection on its start->goal line; 1 = at the goal), and over the last
10 s its nearest human's median surface distance and the share of the humans within
``--near`` who stood (slower than 0.1 m/s); then where it ended.

    python eval/timeout_kinds.py --json docs/results/retrain2/h12/bl_path10k_s0_densesquare.json \\
        --model docs/results/retrain2/h12/bl_path10k_s0_model.pt
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from socnav_mj.cli.common import script_parser

LAST_S = 10.0
STALL_M = 1.0  # the largest distance from its mean position over LAST_S of a stalled robot
STANDING_SPEED = 0.1  # m/s: a human slower than this stands


def kind_of(traj, near: float) -> tuple[str, float, float, float]:
    """(kind, reach, nearest surface distance's median, share of the humans within
    ``near`` that stood, slower than 0.1 m/s) of one recorded timeout, over its last 10 s."""
    steps = max(int(round(LAST_S / traj.dt)), 1)
    robot = traj.robot_pos[-steps - 1 :]
    humans = traj.human_pos[-steps - 1 :]
    gap = np.linalg.norm(humans - robot[:, None, :], axis=-1)
    gap -= traj.human_radii[None, :] + traj.robot_radius
    nearest = gap.min(axis=1) if gap.shape[1] else np.full(len(robot), np.inf)
    close = gap < near
    slow = np.linalg.norm(traj.human_vel[-steps - 1 :], axis=-1) < STANDING_SPEED
    standing = float((close & slow).sum() / close.sum()) if close.any() else float("nan")
    spread = float(np.linalg.norm(robot - robot.mean(axis=0), axis=-1).max())
    line = traj.robot_goal - traj.robot_start
    reach = float(((traj.robot_pos - traj.robot_start) @ line).max() / (line @ line))
    if spread >= STALL_M:
        kind = "roaming"
    elif np.mean(nearest < near) > 0.5:
        kind = "stalled among people"
    else:
        kind = "stalled in the open"
    return kind, reach, float(np.median(nearest)), standing


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument(
        "--json", required=True, help="a socnav-eval --json file (or a sweep eval_*.json)"
    )
    p.add_argument("--env", help="its environment label, e.g. DenseSquare/diverse (if several)")
    p.add_argument("--model", required=True, help="the model that file evaluated")
    p.add_argument("--near", type=float, default=1.0, help="m, surface to surface")
    args = p.parse_args(argv)
    from socnav_mj.evaluation import EvalTask
    from socnav_mj.policies.factory import policy_factory
    from socnav_mj.recording import run_episode

    if not args.near > 0:
        p.error(f"--near must be a distance > 0, got {args.near}")
    try:
        report = json.loads(Path(args.json).read_text())
    except (OSError, ValueError) as err:
        p.error(f"cannot read {args.json}: {err}")
    outcomes = report["outcomes"]
    label = args.env or next(iter(outcomes))
    if label not in outcomes or (args.env is None and len(outcomes) > 1):
        p.error(f"--env must be one of {sorted(outcomes)}")
    letters = outcomes[label]
    env_name, _, human_model = label.partition("/")
    task = EvalTask(env_name, human_model or None, report.get("overrides") or {})
    seeds = [report["seed"] + i for i, c in enumerate(letters) if c == "T"]
    if not seeds:
        print(f"{label}: no timeouts in {args.json}")
        return 0
    policy = policy_factory(None, args.model, None)()
    env = task.for_robot(policy.kinematics).make_env()
    kinds: Counter[str] = Counter()
    stood: list[float] = []
    print(f"{label}, {len(seeds)} timeouts of {len(letters)} episodes ({args.model})")
    print("seed  kind                    reach  nearest  standing  end (x, y)")
    for seed in seeds:
        traj = run_episode(env, policy, seed)
        if traj.outcome != "timeout":
            raise SystemExit(f"seed {seed} replayed as {traj.outcome}, not a timeout: wrong model?")
        kind, reach, nearest, standing = kind_of(traj, args.near)
        kinds[kind] += 1
        stood.append(standing)
        x, y = traj.robot_pos[-1]
        row = f"{seed}  {kind:22s}  {reach:5.2f}  {nearest:7.2f}  {standing:8.2f}"
        print(f"{row}  ({x:5.1f}, {y:5.1f})", flush=True)
    total = sum(kinds.values())
    print(", ".join(f"{k}: {n} ({n / total:.2f})" for k, n in kinds.most_common()), end="; ")
    print(f"standing share of the near humans: {np.nanmean(stood):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
