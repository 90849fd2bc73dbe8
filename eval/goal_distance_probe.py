"""Why trained value policies time out in the large environments: a probe of the first
decision of each test episode.

For each seed the env is reset, and the planner's first action is computed for the
real observation and for edited copies of it:

* ``goal d``: the goal moved along the same line to ``d`` metres from the robot;
* ``near r``: humans farther than ``r`` metres from the robot removed.

Each cell is the mean, over seeds, of the chosen velocity's component toward the real
goal (m/s; +1 = full speed at the goal, -1 = full speed away). If the robot turns away
only when the goal is far, the goal-distance feature is out of its trained range; if it
turns away only when far humans are present, the crowd features are.

    python eval/goal_distance_probe.py --model runs/bl-sarl --env LargeCircle --seeds 20
"""

from __future__ import annotations

import sys

import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv
from socnav_mj.learning.probe import with_goal_at
from socnav_mj.policies.value_policy import load_value_policy


def toward_goal(policy, obs: dict, prediction: dict, goal_dir: np.ndarray) -> float:
    return float(policy.planner.decide(obs, prediction).action @ goal_dir)


def with_humans_within(obs: dict, prediction: dict, radius: float) -> tuple[dict, dict]:
    out = {k: v.copy() for k, v in obs.items()}
    present = np.flatnonzero(obs["humans_mask"] > 0.5)
    dist = np.hypot(*(obs["humans"][present, 0:2] - obs["robot"][0:2]).T)
    keep = present[dist < radius]
    out["humans_mask"][:] = 0.0
    out["humans_mask"][: len(keep)] = 1.0
    out["humans"][: len(keep)] = obs["humans"][keep]
    pred = dict(prediction)
    pred["positions"] = prediction["positions"][keep]
    pred["velocities"] = prediction["velocities"][keep]
    pred["mask"] = np.ones(len(keep))
    return out, pred


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--model", nargs="+", required=True, help="run directories or model files")
    p.add_argument("--env", default="LargeCircle")
    p.add_argument("--human-model", default="diverse")
    p.add_argument("--seeds", type=int, default=20, help="seeds 1000 .. 1000 + N - 1")
    p.add_argument("--goals", nargs="+", type=float, default=[4, 6, 8, 10, 12])
    p.add_argument("--near", nargs="+", type=float, default=[4, 8])
    args = p.parse_args(argv)
    env = SocNavEnv(args.env, human_model=args.human_model)
    cols = ["real"] + [f"goal {g:g} m" for g in args.goals] + [f"near {r:g} m" for r in args.near]
    print(
        f"{args.env}/{args.human_model}, first decision of seeds 1000..{999 + args.seeds}: "
        "velocity toward the goal (m/s)\n"
    )
    print("| model | start distance (m) | " + " | ".join(cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    for model in args.model:
        policy = load_value_policy(model)
        cells = {c: [] for c in cols}
        dists = []
        for seed in range(1000, 1000 + args.seeds):
            obs, _ = env.reset(seed=seed)
            pred = env.predict_humans()
            to_goal = obs["robot"][5:7] - obs["robot"][0:2]
            dists.append(float(np.linalg.norm(to_goal)))
            u = to_goal / dists[-1]
            cells["real"].append(toward_goal(policy, obs, pred, u))
            for g in args.goals:
                cells[f"goal {g:g} m"].append(toward_goal(policy, with_goal_at(obs, g), pred, u))
            for r in args.near:
                o, q = with_humans_within(obs, pred, r)
                if o["humans_mask"].sum() > 0:
                    cells[f"near {r:g} m"].append(toward_goal(policy, o, q, u))
        row = " | ".join(f"{np.mean(cells[c]):+.2f}" if cells[c] else "—" for c in cols)
        print(f"| {policy.name} | {np.mean(dists):.1f} | {row} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
