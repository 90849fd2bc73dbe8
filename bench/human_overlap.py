"""Worst human-human overlap at any physics sample, and what the human margin costs.

Plays seeded episodes with a random robot (a uniformly random velocity in the v_pref
disc each control step, drawn from its own seeded generator) in every named
environment and crowd model, and records the deepest human-human overlap
(centre distance below the radii sum) at every physics sample of the trace. With
``--compare`` it plays the same episodes again with ``physics.human_margin=0`` (the
margin-0 contacts of before) and prints both worst overlaps and the env step time (the two
variants of a cell play one after the other, so drift between cells hits both alike). A
cell with no overlap at all prints 0.00 (none); otherwise the seed and time of the worst.
Commands (each on one line):

    python bench/human_overlap.py                 # every env (13) x 3 crowds x 40 episodes
    python bench/human_overlap.py --envs SimpleCircle SimpleSquare LargeCircle LargeSquare
        DenseCircle DenseSquare Corridor Doorway Room --compare     # 2026-12-16's 9 envs
    python bench/human_overlap.py --envs Corridor --crowds sf
        --set crowd.social_force.wall_distance=surface              # any env config value
"""

from __future__ import annotations

import sys
import time

import numpy as np

from socnav_mj.cli.common import one_line_errors, script_parser
from socnav_mj.config import deep_merge, parse_overrides
from socnav_mj.env import SocNavEnv
from socnav_mj.presets import ENVIRONMENTS

CROWDS = ("orca", "sf", "diverse")


def worst_human_overlap(trace: np.ndarray, radii: np.ndarray, n: int) -> float:
    """Deepest overlap in m (0 if none) of any two humans at any sample of ``trace``."""
    if n < 2:
        return 0.0
    p = trace[1:, 1 : n + 1]  # (S, n, 2)
    d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1)
    r = radii[1 : n + 1]
    gap = d - (r[:, None] + r[None, :])
    iu = np.triu_indices(n, 1)
    return float(max(0.0, -gap[:, iu[0], iu[1]].min()))


def play(
    env_name: str,
    crowd: str,
    episodes: int,
    seed: int,
    margin: float | None,
    config: dict | None = None,
) -> dict:
    """Worst overlap, collisions and seconds spent in env.step over seeded episodes."""
    updates = dict(config or {})
    if margin is not None:
        updates = deep_merge(updates, {"physics": {"human_margin": margin}})
    env = SocNavEnv(env_name, human_model=crowd, config=updates)
    worst, where, steps, spent, collisions = 0.0, None, 0, 0.0, 0
    step = env.sim.step
    traces: list[np.ndarray] = []

    def recording_step(setpoints):
        ev = step(setpoints)
        traces.append(ev.trace)
        return ev

    env.sim.step = recording_step
    for i in range(episodes):
        rng = np.random.default_rng(seed + i)
        env.reset(seed=seed + i)
        n = env.scenario.n_humans
        v_pref = env.scenario.robot_v_pref
        done = False
        while not done:
            ang, speed = rng.uniform(0, 2 * np.pi), v_pref * np.sqrt(rng.uniform())
            t = time.perf_counter()
            _, _, term, trunc, info = env.step([speed * np.cos(ang), speed * np.sin(ang)])
            spent += time.perf_counter() - t
            steps += 1
            done = term or trunc
            o = worst_human_overlap(traces.pop(), env._radii, n)
            if o > worst:
                worst, where = o, (seed + i, round(info["time"], 2))
        collisions += info["outcome"] == "collision"
    env.close()
    return {
        "worst": worst,
        "where": where,
        "steps": steps,
        "seconds": spent,
        "collisions": collisions,
    }


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--envs", nargs="+", default=list(ENVIRONMENTS))
    p.add_argument("--crowds", nargs="+", default=list(CROWDS))
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--compare", action="store_true", help="also run with human_margin=0")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an env config value for every run, as socnav-eval's --set",
    )
    args = p.parse_args(argv)
    config = parse_overrides(args.set)
    for env_name in args.envs:  # a bad env, crowd or --set fails before the table starts
        for crowd in args.crowds:
            SocNavEnv(env_name, human_model=crowd, config=config).close()
    variants = [("default", None)] + ([("margin 0", 0.0)] if args.compare else [])
    print("| env | crowd | " + " | ".join(f"worst overlap ({v}) cm" for v, _ in variants), end="")
    print(" | step ms (default / margin 0) |" if args.compare else " |")
    print("|---" * (2 + len(variants) + args.compare) + "|")
    overall = {v: 0.0 for v, _ in variants}
    time_default = time_zero = 0.0
    for env_name in args.envs:
        for crowd in args.crowds:
            res = {
                v: play(env_name, crowd, args.episodes, args.seed, m, config) for v, m in variants
            }
            cells = []
            for v, _ in variants:
                overall[v] = max(overall[v], res[v]["worst"])
                where = res[v]["where"]
                at = "none" if where is None else f"seed {where[0]}, t = {where[1]:.2f} s"
                cells.append(f"{100 * res[v]['worst']:.2f} ({at})")
            row = f"| {env_name} | {crowd} | " + " | ".join(cells)
            if args.compare:
                a = 1e3 * res["default"]["seconds"] / res["default"]["steps"]
                b = 1e3 * res["margin 0"]["seconds"] / res["margin 0"]["steps"]
                time_default += res["default"]["seconds"] / res["default"]["steps"]
                time_zero += res["margin 0"]["seconds"] / res["margin 0"]["steps"]
                row += f" | {a:.3f} / {b:.3f}"
            print(row + " |", flush=True)
    summary = ", ".join(f"{v}: {100 * w:.2f} cm" for v, w in overall.items())
    print(f"\nworst human-human overlap over all: {summary}")
    if args.compare:
        ratio = time_default / time_zero
        print(f"step time ratio default / margin 0 (mean over cells): {ratio:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
