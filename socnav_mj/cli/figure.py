"""``socnav-figure``: the study's figures as PNG.

    socnav-figure trajectory --replay videos/X.npz --out fig/traj.png
    socnav-figure trajectory --model runs/cd-sarl --env DenseCircle --human-model diverse \\
                             --seed 1003 --out fig/traj.png
    socnav-figure heatmap --models runs/bl-sarl runs/cd-sarl --env DenseSquare \\
                          --human-model diverse --seed 1003 --time 2.0 --out fig/values.png

``heatmap`` rolls the first model out to --time on the given seed, then asks every
model's planner for its 81 lookahead values at that very state (same observation,
same crowd prediction), so the panels compare models on identical input.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from socnav_mj.cli.common import add_goal_horizon, env_name_from_id, one_line_errors
from socnav_mj.config import parse_overrides
from socnav_mj.errors import ConfigError
from socnav_mj.files import check_writable_file, write_json_atomic
from socnav_mj.types import CrowdMix


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="socnav-figure", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="figure", required=True)
    t = sub.add_parser("trajectory", help="agent discs every second and the robot's path")
    t.add_argument("--replay", metavar="NPZ", help="a saved trajectory")
    t.add_argument("--policy")
    t.add_argument("--model", metavar="DIR")
    t.add_argument("--every", type=float, default=1.0, help="seconds between discs")
    h = sub.add_parser("heatmap", help="80 action values on a polar grid, side by side")
    h.add_argument("--models", nargs="+", required=True, metavar="DIR")
    h.add_argument("--labels", nargs="+", help="panel titles (default: the models' names)")
    h.add_argument("--time", type=float, default=0.0, help="seconds into the episode")
    for q in (t, h):
        q.add_argument("--env", default="SimpleCircle")
        q.add_argument("--human-model", choices=[m.value for m in CrowdMix])
        q.add_argument("--seed", type=int, default=1000)
        q.add_argument("--out", required=True, help="PNG path")
        q.add_argument(
            "--set",
            metavar="KEY=VALUE",
            action="append",
            default=[],
            help="override an env config value, e.g. scenario.n_humans=5",
        )
        add_goal_horizon(q)
    return p


def heatmap(args: argparse.Namespace) -> int:
    from socnav_mj.evaluation import EvalTask
    from socnav_mj.policies.value_policy import load_value_policy
    from socnav_mj.recording.figures import value_heatmap

    policies = [load_value_policy(m, goal_horizon=args.goal_horizon) for m in args.models]
    labels = args.labels or [p.name for p in policies]
    if len(labels) != len(policies):
        raise ConfigError(f"--labels needs {len(policies)} names, got {len(labels)}")
    task = EvalTask(env_name_from_id(args.env), args.human_model, parse_overrides(args.set))
    task.validate()
    env = task.make_env().unwrapped
    obs, _ = env.reset(seed=args.seed)
    steps = round(args.time / env.dt)
    lead = policies[0]
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(lead.act(obs, env.predict_humans()))
        if term or trunc:
            raise ConfigError(
                f"the episode ended before --time {args.time} s; pick an earlier time"
            )
    pred = env.predict_humans()
    panels = [
        (label, p.planner.evaluate(obs, pred)[0]) for label, p in zip(labels, policies, strict=True)
    ]
    goal = obs["robot"][5:7] - obs["robot"][0:2]
    out, cells = value_heatmap(
        panels,
        args.out,
        goal_angle=float(np.arctan2(goal[1], goal[0])),
        suptitle=f"{task.label} seed {args.seed}, t = {env.time:.2f} s",
    )
    write_json_atomic(
        str(out) + ".json",
        {
            "time": env.time,
            "seed": args.seed,
            "env": task.label,
            "cells": cells,
            "values": {lb: v.tolist() for lb, v in panels},
        },
    )
    print(f"wrote {out} ({', '.join(f'{c} cells' for c in cells)})")
    return 0


def trajectory(args: argparse.Namespace) -> int:
    from socnav_mj import trajectory as tr
    from socnav_mj.recording.figures import trajectory_figure

    if args.replay:
        traj = tr.load(args.replay)
    else:
        from socnav_mj.evaluation import EvalTask
        from socnav_mj.policies.factory import policy_factory
        from socnav_mj.recording import run_episode

        task = EvalTask(env_name_from_id(args.env), args.human_model, parse_overrides(args.set))
        task.validate()
        policy = policy_factory(args.policy, args.model, args.goal_horizon)()
        traj = run_episode(task.for_robot(policy.kinematics).make_env(), policy, args.seed)
    if args.every <= 0:
        raise ConfigError("--every must be > 0")
    print(f"wrote {trajectory_figure(traj, args.out, every_s=args.every)}")
    return 0


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    check_writable_file(args.out, "--out")
    return heatmap(args) if args.figure == "heatmap" else trajectory(args)


if __name__ == "__main__":
    sys.exit(main())
