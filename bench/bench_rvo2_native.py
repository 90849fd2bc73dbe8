"""RVO2 solves through rvo2's Python calls against one compiled call (crowd/rvo2_native.py).

Both paths solve the same random crowd states with the same simulators' set-up (a
``BlockSolve`` over W worlds of A agents; the Python path is its fallback, rvo2's three
setters and one getter an agent plus ``doStep``), in alternating blocks. Prints
microseconds per world-solve, the ratio and the difference (the Python calls' own cost:
``doStep`` is in both), after checking that both paths give the same floats.

    python bench/bench_rvo2_native.py                     # 32 worlds of 6 and of 21 agents
    python bench/bench_rvo2_native.py --worlds 1 --agents 21 --rounds 9
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.config import OrcaConfig
from socnav_mj.crowd import rvo2_native
from socnav_mj.crowd.orca import BlockSolve, OrcaSolver


def block_solve(worlds: int, agents: int, native: bool) -> BlockSolve:
    solvers = []
    for _ in range(worlds):
        solver = OrcaSolver(OrcaConfig(), 0.25)
        solver.configure(np.full(agents, 0.3), np.ones(agents))
        solvers.append(solver)
    block = BlockSolve(solvers, [agents] * worlds)
    if not native:
        block._sims = None  # BlockSolve's fallback: each solver's solve_rows
    return block


def crowd_states(rng: np.random.Generator, worlds: int, agents: int, n: int) -> list[np.ndarray]:
    """n row arrays (W * A, 6): agents within a 4 m radius heading for the centre."""
    states = []
    for _ in range(n):
        pos = rng.uniform(-4.0, 4.0, (worlds * agents, 2))
        vel = rng.normal(0.0, 0.5, (worlds * agents, 2))
        pref = -pos / np.maximum(np.linalg.norm(pos, axis=1, keepdims=True), 1e-9)
        states.append(np.hstack([pos, vel, pref]))
    return states


def timed(block: BlockSolve, states: list[np.ndarray]) -> float:
    start = time.perf_counter()
    for rows in states:
        block(rows)
    return time.perf_counter() - start


def main() -> None:
    ap = script_parser(__doc__)
    ap.add_argument("--worlds", type=int, nargs="+", default=[32])
    ap.add_argument("--agents", type=int, nargs="+", default=[6, 21], help="agents per world")
    ap.add_argument("--rounds", type=int, default=7, help="alternating block pairs")
    ap.add_argument("--steps", type=int, default=200, help="solves of all worlds per block")
    args = ap.parse_args()
    if not rvo2_native.available():
        sys.exit(f"the compiled path is not available here: {rvo2_native.unavailable_reason()}")
    print("worlds  agents   Python calls   compiled   Python / compiled (median; rounds)   saved")
    for w in args.worlds:
        for a in args.agents:
            rng = np.random.default_rng(0)
            states = crowd_states(rng, w, a, args.steps)
            python, native = block_solve(w, a, False), block_solve(w, a, True)
            for rows in states[:3]:  # warm up; the same floats both ways
                if not np.array_equal(python(rows), native(rows)):
                    sys.exit("the two paths gave different velocities")
            per = 1e6 / (w * args.steps)
            py_t, nat_t = [], []
            for _ in range(args.rounds):
                py_t.append(timed(python, states) * per)
                nat_t.append(timed(native, states) * per)
            ratios = " ".join(f"{p / n:.2f}" for p, n in zip(py_t, nat_t, strict=True))
            print(
                f"{w:>6}  {a:>6}   {statistics.median(py_t):>9.1f} us"
                f"   {statistics.median(nat_t):>6.1f} us"
                f"   {statistics.median(p / n for p, n in zip(py_t, nat_t, strict=True)):.2f}x"
                f"  ({ratios})   {statistics.median(py_t) - statistics.median(nat_t):.1f} us"
            )


if __name__ == "__main__":
    main()
