"""Env step cost with 20 wall segments against the open scene, side by side (target <= 1.5).

The walled scene rings the SimpleCircle arena with 20 wall segments (a 20-gon of
radius 7 m, inside the humans' reach of ORCA's obstacle horizon), so MuJoCo, RVO2
and Social Force all handle them every step. Same seeds, same goal-seeking robot;
alternating blocks, median of rounds.

    python bench/bench_scene.py [--models orca diverse] [--steps 2000]

A second table times one RVO2 doStep (6 agents inside the ring) with the walls given
one rectangle each vs as their union (what the crowd uses), at both obstacle horizons.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import numpy as np  # noqa: E402
import rvo2  # noqa: E402
from bench_step import env_block  # noqa: E402

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv  # noqa: E402
from socnav_mj.obstacles import rvo_polygons  # noqa: E402
from socnav_mj.world.scene import Scene  # noqa: E402

FLOOR = '<mujoco><worldbody><geom name="floor" type="plane" size="30 30 0.1"/></worldbody></mujoco>'


def ring_scene(n_walls: int = 20, radius: float = 7.0) -> Scene:
    scene = Scene.from_string(FLOOR)
    pts = [
        (radius * math.cos(2 * math.pi * k / n_walls), radius * math.sin(2 * math.pi * k / n_walls))
        for k in range(n_walls + 1)
    ]
    for k in range(n_walls):
        scene.add_wall(f"wall{k}", pts[k], pts[k + 1])
    return scene


def rvo2_step_us(polygons: list, horizon: float, steps: int = 2000) -> float:
    """Median doStep time of 6 agents at random places inside the ring, in us."""
    rng = np.random.default_rng(0)
    sim = rvo2.PyRVOSimulator(0.25, 10, 10, 5, horizon, 0.3, 1.0)
    for k in range(6):
        sim.addAgent((0.0, 0.0), 10, 10, 5, horizon, 0.4, 1.5, (0.0, 0.0))
        sim.setAgentPrefVelocity(k, (1.0, 0.3))
    for poly in polygons:
        sim.addObstacle([(float(x), float(y)) for x, y in poly])
    sim.processObstacles()
    times = []
    for _ in range(steps):
        for k in range(6):
            sim.setAgentPosition(k, tuple(rng.uniform(-4, 4, 2)))
        t = time.perf_counter()
        sim.doStep()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e6


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--models", nargs="+", default=["orca", "diverse"])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args()
    print("| env | humans | open steps/s | 20 walls steps/s | ratio (target <= 1.5) |")
    print("|---|---|---|---|---|")
    for model in args.models:
        open_env = SocNavEnv("SimpleCircle", human_model=model)
        walled = SocNavEnv("SimpleCircle", human_model=model, scene=ring_scene())
        assert len(walled.obstacles) == 20
        so, sw = {}, {}
        env_block(open_env, 200, so)
        env_block(walled, 200, sw)
        ro, rw = [], []
        for _ in range(args.rounds):
            ro.append(args.steps / env_block(open_env, args.steps, so))
            rw.append(args.steps / env_block(walled, args.steps, sw))
        o, w = statistics.median(ro), statistics.median(rw)
        print(f"| SimpleCircle/{model} | 5 | {o:,.0f} | {w:,.0f} | {o / w:.2f} |", flush=True)
    walls = ring_scene().obstacles()
    print("\n| RVO2 doStep, 6 agents | horizon 5 s (us) | horizon 2 s (us) |")
    print("|---|---|---|")
    for label, polys in (
        ("one rectangle per wall", [o.polygon() for o in walls]),
        ("union (what the crowd uses)", rvo_polygons(walls)),
    ):
        print(f"| {label} | {rvo2_step_us(polys, 5.0):.0f} | {rvo2_step_us(polys, 2.0):.0f} |")


if __name__ == "__main__":
    main()
