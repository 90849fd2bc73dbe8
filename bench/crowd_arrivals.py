"""How many humans reach their goals in the walled scenes, with and without routes.

Whole episodes (seeds 2000 + i) with the robot parked at its start; per scene and crowd
model, the humans standing at their goal when the episode ends, with ``crowd.routes`` on
(the default) and off (straight for the goal). The numbers docs/differences.md quotes
("Humans route round walls").

    python bench/crowd_arrivals.py                  # 20 episodes per scene and model
    python bench/crowd_arrivals.py --episodes 5 --envs Doorway
"""

from __future__ import annotations

import sys

import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv

MODELS = ("orca", "sf")


def arrivals(env_name: str, model: str, routes: bool, episodes: int) -> tuple[int, int]:
    """(humans at their goal at the end, humans) over ``episodes`` episodes."""
    env = SocNavEnv(env_name, human_model=model, config={"crowd": {"routes": routes}})
    arrived = total = 0
    for ep in range(episodes):
        env.reset(seed=2000 + ep)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.zeros(2))
            done = terminated or truncated
        arrived += int(env.crowd.reached.sum())
        total += env.scenario.n_humans
    return arrived, total


def main(argv: list[str] | None = None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--envs", nargs="+", default=["Doorway", "Room", "Corridor"])
    args = ap.parse_args(argv)
    if args.episodes < 1:
        print("error: --episodes must be at least 1", file=sys.stderr)
        return 2
    for name in args.envs:
        for model in MODELS:
            (on, total), (off, _) = (arrivals(name, model, r, args.episodes) for r in (True, False))
            print(
                f"{name:9s} {model:4s} at their goal: routes {on}/{total}, straight {off}/{total}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
