"""One RVO2 simulator per world (the vector env's layout) against one for all worlds.

Why: a shared simulator with worlds 100 m apart was the suggested design; RVO2 rounds
positions to float32 there (docs/differences.md), and this measures whether it would at
least be faster. Both layouts get the same agents (random crowd states, 6 agents a world)
and make the same per-agent calls (three setters, one getter) plus their ``doStep``s;
alternating blocks, microseconds per world.

    python bench/bench_rvo2_layout.py
    python bench/bench_rvo2_layout.py --worlds 32 --agents 21 --rounds 5
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import rvo2

from socnav_mj.cli.common import script_parser


def simulator(n_agents: int) -> rvo2.PyRVOSimulator:
    sim = rvo2.PyRVOSimulator(0.25, 10.0, 10, 5.0, 5.0, 0.3, 1.0)
    for _ in range(n_agents):
        sim.addAgent((0.0, 0.0), 10.0, 10, 5.0, 5.0, 0.31, 1.0, (0.0, 0.0))
    return sim


def solve(sim: rvo2.PyRVOSimulator, rows: list[list[float]]) -> None:
    for i, (px, py, vx, vy, ux, uy) in enumerate(rows):
        sim.setAgentPosition(i, (px, py))
        sim.setAgentVelocity(i, (vx, vy))
        sim.setAgentPrefVelocity(i, (ux, uy))
    sim.doStep()
    [sim.getAgentVelocity(i) for i in range(len(rows))]


def main() -> None:
    ap = script_parser(__doc__)
    ap.add_argument("--worlds", type=int, default=32)
    ap.add_argument("--agents", type=int, default=6, help="agents per world")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args()
    w, a = args.worlds, args.agents
    rng = np.random.default_rng(0)
    pos = rng.uniform(-4.0, 4.0, (w, a, 2))
    vel = rng.normal(0.0, 0.5, (w, a, 2))
    pref = -pos / np.linalg.norm(pos, axis=-1, keepdims=True)
    per_world = [simulator(a) for _ in range(w)]
    rows = [np.hstack([pos[k], vel[k], pref[k]]).tolist() for k in range(w)]
    shared = simulator(w * a)
    offset = np.stack([100.0 * np.arange(w), np.zeros(w)], axis=1)[:, None]
    shared_rows = np.hstack(
        [(pos + offset).reshape(-1, 2), vel.reshape(-1, 2), pref.reshape(-1, 2)]
    ).tolist()
    times: dict[str, list[float]] = {"per world": [], "shared": []}
    for _ in range(args.rounds):
        start = time.perf_counter()
        for _ in range(args.steps):
            for sim, r in zip(per_world, rows, strict=True):
                solve(sim, r)
        times["per world"].append((time.perf_counter() - start) / args.steps / w * 1e6)
        start = time.perf_counter()
        for _ in range(args.steps):
            solve(shared, shared_rows)
        times["shared"].append((time.perf_counter() - start) / args.steps / w * 1e6)
    for name, t in times.items():
        blocks = " ".join(f"{x:.1f}" for x in t)
        print(f"{name:<10} {statistics.median(t):6.1f} us per world  ({blocks})")
    ratio = [s / p for s, p in zip(times["shared"], times["per world"], strict=True)]
    print(f"shared / per world: {statistics.median(ratio):.2f}x")


if __name__ == "__main__":
    main()
