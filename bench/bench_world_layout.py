"""Vector worlds in a row (the default) against a square grid, side by side.

Builds the same vector world twice (socnav_mj.world.builder.build_vector_world with
``grid=True``: worlds on a square grid, the earlier layout; and the default row along
x), puts both in the same walked state (bench_shells.walked_state), checks that both find
the same contacts, and times ``mj_collision`` and ``mj_step`` over control steps restarted
from that state, in alternating blocks. MuJoCo's broadphase sorts bodies along the main
axis of the geoms' spread and compares every pair overlapping along it: on a grid a
column of worlds overlaps, in a row none does. Prints microseconds per physics step and
the grid / row ratio (> 1: the row is faster).

    python bench/bench_world_layout.py                      # DenseSquare and SimpleCircle, N = 32
    python bench/bench_world_layout.py --envs SimpleCircle --n 8 32 --blocks 9
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import STATE, per_step_us, walked_state  # noqa: E402

from socnav_mj.env_setup import resolve_env  # noqa: E402
from socnav_mj.world.builder import build_vector_world  # noqa: E402


def compare(env_name: str, n: int, blocks: int, reps: int) -> None:
    cfg, scene = resolve_env(env_name)
    kw = {"arena": scene.spec} if scene is not None else {}
    worlds = {
        "grid": build_vector_world(n, cfg.capacity, cfg.physics, grid=True, **kw),
        "row": build_vector_world(n, cfg.capacity, cfg.physics, **kw),
    }
    walked_state(list(worlds.values()), env_name, seed=0)
    states = {}
    for name, w in worlds.items():
        mujoco.mj_forward(w.model, w.data)
        states[name] = np.empty(mujoco.mj_stateSize(w.model, STATE))
        mujoco.mj_getState(w.model, w.data, states[name], STATE)
    grid, row = worlds["grid"], worlds["row"]
    dist = [np.sort(w.data.contact.dist[: w.data.ncon]) for w in (grid, row)]
    same = grid.data.ncon == row.data.ncon and np.allclose(dist[0], dist[1], atol=1e-9)
    print(
        f"{env_name} N = {n}: worlds out to {np.abs(grid.origins).max():.0f} m (grid) / "
        f"{np.abs(row.origins).max():.0f} m (row); contacts {grid.data.ncon} / "
        f"{row.data.ncon} ({'same' if same else 'DIFFERENT'})"
    )
    for what in ("mj_collision", "mj_step"):
        times: dict[str, list[float]] = {"grid": [], "row": []}
        for b in range(blocks):
            for name in ("grid", "row") if b % 2 == 0 else ("row", "grid"):
                times[name].append(per_step_us(worlds[name], states[name], what, reps))
        ratios = [g / r for g, r in zip(times["grid"], times["row"], strict=True)]
        print(
            f"  {what:13s} grid {statistics.median(times['grid']):7.1f} us  "
            f"row {statistics.median(times['row']):7.1f} us  "
            f"grid/row {statistics.median(ratios):.2f}x  "
            f"({' '.join(f'{r:.2f}' for r in ratios)})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--envs", nargs="+", default=["DenseSquare", "SimpleCircle"])
    ap.add_argument("--n", nargs="+", type=int, default=[32])
    ap.add_argument("--blocks", type=int, default=7, help="alternating block pairs")
    ap.add_argument("--reps", type=int, default=200, help="physics steps per block")
    args = ap.parse_args()
    for env_name in args.envs:
        for n in args.n:
            compare(env_name, n, args.blocks, args.reps)


if __name__ == "__main__":
    main()
