"""How many of the study's diverse humans stand still mid-crossing (docs/generalization.md, H11).

soc-nav-training's ``CrowdSim`` builds its Social Force simulator once and keeps the first
episode's initial speeds as every agent's desired speed, so a Social Force human in a slot
that was ORCA in the first episode (initial speed 0) slows down and stands. This counts,
in the study's own simulator, the humans slower than 0.1 m/s that have not arrived, after
``--steps`` control steps of each episode (ORCA robot, humans ``multi``, SimpleCircle's
test config). It imports the study's code, so it runs in the CrowdNav venv of
eval/snt_crosseval.py (same set-up):

    PYTHONPATH=/work/snt/CrowdNav /work/crowdnav-venv/bin/python eval/snt_standing.py \\
        --episodes 60 --steps 4 20
"""

from __future__ import annotations

import configparser
import random
import sys
from pathlib import Path

from socnav_mj.cli.common import script_parser


def main() -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--repo", type=Path, default=Path("/work/snt/CrowdNav"))
    ap.add_argument("--config", default="bl-cr", help="env_multi-test_<CODE>.config")
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--steps", type=int, nargs="+", default=[4, 20], help="0.25 s each")
    ap.add_argument("--seed", type=int, default=1000)
    args = ap.parse_args()
    try:
        import numpy as np
        from crowd_sim.envs.crowd_sim import CrowdSim
        from crowd_sim.envs.policy.orca import ORCA
        from crowd_sim.envs.policy.sf import SF
        from crowd_sim.envs.utils.robot import Robot
    except ImportError as e:
        print(f"error: the study's crowd_sim is not importable ({e}); see this file's docstring")
        return 2
    cfg = configparser.RawConfigParser()
    path = args.repo / "crowd_nav" / "configs" / f"env_multi-test_{args.config}.config"
    if not cfg.read(path):
        print(f"error: no SNT config at {path}")
        return 2
    cfg.set("robot", "policy", "none")
    cfg.set("humans", "policy", "multi")
    for steps in args.steps:
        env = CrowdSim()  # a new env per count: its SF simulator starts from episode 1
        env.configure(cfg)
        robot = Robot(cfg, "robot")
        policy = ORCA()
        policy.safety_space = 0
        robot.set_policy(policy)
        env.set_robot(robot)
        policy.set_env(env)
        policy.set_phase("test")
        humans = sf = standing = 0
        for ep in range(args.episodes):
            random.seed(args.seed + ep)
            np.random.seed(args.seed + ep)
            ob = env.reset(phase="test")
            for _ in range(steps):
                ob, _, done, _ = env.step(robot.act(ob))
                if done:
                    break
            for h in env.humans:
                humans += 1
                sf += isinstance(h.policy, SF)
                standing += np.hypot(h.vx, h.vy) < 0.1 and not h.reached_destination()
        print(
            f"after {steps * env.time_step:.2f} s: {standing} of {humans} humans stand "
            f"({standing / humans:.2f}; {standing / max(sf, 1):.2f} of the {sf} Social Force ones)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
