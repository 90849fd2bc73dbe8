"""Worst agent-wall overlap at any physics sample of seeded walled episodes.

The ORCA robot drives (seeds 0, 1, ...) among each crowd model in Corridor and Doorway;
every physics sample of every agent is measured against the obstacles (surface gap below
zero = overlap). The number docs/differences.md ("Wall contact margin") and README quote;
`pytest -m slow tests/test_scenes.py` asserts < 2 cm over the same 200 episodes.

    python bench/wall_overlap.py                 # 200 episodes per scene and crowd
    python bench/wall_overlap.py --episodes 20 --envs Room
"""

from __future__ import annotations

import sys

import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv
from socnav_mj.obstacles import obstacle_distances
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.recording import Recorder, run_episode

CROWDS = ("orca", "sf", "diverse")


def worst_overlap(env_name: str, crowd: str, episodes: int) -> float:
    """Deepest overlap (m, 0 if none) of any agent with any obstacle over ``episodes``."""
    env = Recorder(SocNavEnv(env_name, human_model=crowd))
    base = env.unwrapped
    step, worst = base.sim.step, [0.0]

    def watched(setpoints):
        ev = step(setpoints)
        n = base.scenario.n_humans
        pts = ev.trace[:, : n + 1].reshape(-1, 2)
        radii = np.tile(base._radii[: n + 1], len(ev.trace))
        worst[0] = min(worst[0], float((obstacle_distances(base.obstacles, pts) - radii).min()))
        return ev

    base.sim.step = watched
    for seed in range(episodes):
        run_episode(env, OrcaRobotPolicy(), seed)
    return max(0.0, -worst[0])


def main(argv: list[str] | None = None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--envs", nargs="+", default=["Corridor", "Doorway"])
    args = ap.parse_args(argv)
    if args.episodes < 1:
        print("error: --episodes must be at least 1", file=sys.stderr)
        return 2
    for name in args.envs:
        for crowd in CROWDS:
            mm = worst_overlap(name, crowd, args.episodes) * 1000
            print(f"{name:10s} {crowd:8s} worst overlap {mm:5.2f} mm", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
