"""The lidar's cost: env steps with a 360-beam scan against the same env without one, side by
side (target <= 0.5x an env step), and the microseconds of one scan.

20 humans (DenseSquare's crowd, diverse) inside a ring of 20 wall segments (bench_scene's
scene), same seeds and goal-seeking robot in both envs; alternating blocks, median of rounds.

    python bench/bench_lidar.py [--steps 1000] [--rounds 5] [--beams 360]
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import time  # noqa: E402

from bench_scene import ring_scene  # noqa: E402
from bench_step import env_block  # noqa: E402

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv  # noqa: E402


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--beams", type=int, default=360)
    args = p.parse_args()
    scene = ring_scene()
    crowd = {"n_humans": 20, "human_model": "diverse"}
    lidar = {"sensors": {"lidar": {"enabled": True, "beams": args.beams}}}
    plain = SocNavEnv("DenseSquare", scene=scene, **crowd)
    scanned = SocNavEnv("DenseSquare", scene=scene, config=lidar, **crowd)
    states: dict = {"plain": {}, "scanned": {}}
    per = {"plain": [], "scanned": []}
    for _ in range(args.rounds):
        for name, env in (("plain", plain), ("scanned", scanned)):
            per[name].append(env_block(env, args.steps, states[name]) / args.steps)
    step_plain, step_scan = (statistics.median(per[k]) for k in ("plain", "scanned"))
    # one scan alone, on the scanned env's current state
    scanned.reset(seed=1)
    t0, n = time.perf_counter(), 2000
    for _ in range(n):
        scanned._scan()
    scan_us = 1e6 * (time.perf_counter() - t0) / n
    extra = step_scan - step_plain
    print(f"{args.beams} beams, 20 humans, 20 walls; {args.rounds} rounds x {args.steps} steps")
    print("| env step without lidar (us) | with lidar (us) | scan alone (us) | scan / step |")
    print("|---|---|---|---|")
    print(
        f"| {1e6 * step_plain:.0f} | {1e6 * step_scan:.0f} | {scan_us:.0f} | "
        f"{extra / step_plain:.2f} (scan alone: {1e-6 * scan_us / step_plain:.2f}) |"
    )


if __name__ == "__main__":
    main()
