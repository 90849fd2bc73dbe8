"""``socnav-figure``: the study's figures as PNG (or any format matplotlib saves: PDF, SVG, ...).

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

from socnav_mj.cli.common import (
    MODEL_HELP,
    Parser,
    add_goal_horizon,
    check_kinematics,
    env_name_from_id,
    finite_float,
    nonempty,
    one_line_errors,
    positive_float,
    refuse_with_replay,
    seed_arg,
)
from socnav_mj.config import parse_overrides
from socnav_mj.errors import ConfigError
from socnav_mj.files import atomic_output, check_writable_file, write_json_atomic
from socnav_mj.types import CrowdMix


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-figure", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="figure", required=True)
    t = sub.add_parser("trajectory", help="agent discs every second and the robot's path")
    t.add_argument("--replay", type=nonempty, metavar="NPZ", help="a saved trajectory")
    t.add_argument("--policy", type=nonempty)
    t.add_argument(
        "--model",
        type=nonempty,
        metavar="DIR",
        help=MODEL_HELP,
    )
    t.add_argument("--every", type=positive_float, default=1.0, help="seconds between discs")
    h = sub.add_parser("heatmap", help="80 action values on a polar grid, side by side")
    h.add_argument("--models", type=nonempty, nargs="+", required=True, metavar="DIR")
    h.add_argument(
        "--labels", type=nonempty, nargs="+", help="panel titles (default: the models' names)"
    )
    h.add_argument("--time", type=finite_float, default=0.0, help="seconds into the episode")
    for q in (t, h):
        q.add_argument("--env", type=nonempty, help="environment (default SimpleCircle)")
        q.add_argument("--human-model", choices=[m.value for m in CrowdMix])
        q.add_argument("--seed", type=seed_arg, help="the episode's seed (default 1000)")
        q.add_argument("--out", required=True, help="image path (.png, .pdf, .svg, ...)")
        q.add_argument(
            "--set",
            metavar="KEY=VALUE",
            action="append",
            default=[],
            help="override an env config value, e.g. scenario.n_humans=5",
        )
        add_goal_horizon(q)
    return p


def figure_suffixes() -> set[str]:
    """The extensions matplotlib saves by name (it picks the format from it), so a wrong one
    fails before the figure is computed; .pgf only where its TeX system is installed, since
    it needs one to measure the text."""
    import shutil

    import matplotlib
    from matplotlib.backend_bases import FigureCanvasBase

    kinds = set(FigureCanvasBase.get_supported_filetypes())
    if shutil.which(matplotlib.rcParams["pgf.texsystem"]) is None:
        kinds.discard("pgf")
    return {f".{k}" for k in kinds}


def heatmap(args: argparse.Namespace) -> int:
    from socnav_mj.evaluation import EvalTask
    from socnav_mj.policies.value_policy import load_value_policy
    from socnav_mj.recording.figures import value_heatmap
    from socnav_mj.rollout import bind_to_env

    if args.time < 0:
        raise ConfigError(f"--time must be >= 0 s, got {args.time:g}")
    if args.labels is not None and len(args.labels) != len(args.models):
        raise ConfigError(f"--labels needs {len(args.models)} names, got {len(args.labels)}")
    task = EvalTask(env_name_from_id(args.env), args.human_model, parse_overrides(args.set))
    task.validate()
    policies = [load_value_policy(m, goal_horizon=args.goal_horizon) for m in args.models]
    labels = args.labels or [p.name for p in policies]
    task = check_kinematics(policies, task)
    limit = task.resolved_config().time_limit
    if args.time > limit:
        raise ConfigError(f"--time {args.time:g} s is past the episode's {limit:g} s time limit")
    check_writable_file(args.out, "--out", figure_suffixes())
    check_writable_file(f"{args.out}.json", "--out's values file")
    env = task.make_env().unwrapped
    obs, _ = env.reset(seed=args.seed)
    steps = round(args.time / env.dt)
    for policy in policies:
        bind_to_env(policy, env)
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
    with atomic_output(args.out) as tmp:  # value_heatmap saves in place: keep the old file
        _, cells = value_heatmap(
            panels,
            tmp,
            goal_angle=float(np.arctan2(goal[1], goal[0])),
            suptitle=f"{task.label} seed {args.seed}, t = {env.time:.2f} s",
        )
    write_json_atomic(
        f"{args.out}.json",
        {
            "time": env.time,
            "seed": args.seed,
            "env": task.label,
            "cells": cells,
            "values": {lb: v.tolist() for lb, v in panels},
        },
    )
    print(f"wrote {args.out} ({', '.join(f'{c} cells' for c in cells)})")
    return 0


def trajectory(args: argparse.Namespace) -> int:
    from socnav_mj import trajectory as tr
    from socnav_mj.recording.figures import trajectory_figure

    if args.replay is not None:
        traj = tr.load(args.replay)
        check_writable_file(args.out, "--out", figure_suffixes())
    else:
        from socnav_mj.evaluation import EvalTask
        from socnav_mj.policies.factory import policy_factory
        from socnav_mj.recording import run_episode

        task = EvalTask(env_name_from_id(args.env), args.human_model, parse_overrides(args.set))
        task.validate()
        policy = policy_factory(args.policy, args.model, args.goal_horizon)()
        task = check_kinematics([policy], task)
        check_writable_file(args.out, "--out", figure_suffixes())
        traj = run_episode(task.make_env(), policy, args.seed)
    # a longer --every draws the start alone; capped, every / dt cannot overflow round()
    every = min(args.every, max(traj.duration, traj.dt))
    with atomic_output(args.out) as tmp:  # trajectory_figure saves in place: keep the old file
        trajectory_figure(traj, tmp, every_s=every)
    print(f"wrote {args.out}")
    return 0


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    episode = ("policy", "model", "env", "human_model", "seed", "goal_horizon", "set")
    refuse_with_replay(args, episode, "draws")
    args.env = args.env or "SimpleCircle"
    args.seed = 1000 if args.seed is None else args.seed
    return heatmap(args) if args.figure == "heatmap" else trajectory(args)


if __name__ == "__main__":
    sys.exit(main())
