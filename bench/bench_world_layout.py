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

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import collision_and_step, run, same_contacts, walked_worlds  # noqa: E402


def compare(env_name: str, n: int, blocks: int, reps: int) -> None:
    worlds = walked_worlds(env_name, n, {"grid": {"grid": True}, "row": {}})
    same = same_contacts(worlds, atol=1e-9)
    grid, row = worlds["grid"], worlds["row"]
    print(
        f"{env_name} N = {n}: worlds out to {np.abs(grid.origins).max():.0f} m (grid) / "
        f"{np.abs(row.origins).max():.0f} m (row); contacts {grid.data.ncon} / "
        f"{row.data.ncon} ({'same' if same else 'DIFFERENT'})"
    )
    collision_and_step(worlds, ("grid", "row"), reps, blocks)


def main() -> None:
    run(compare, __doc__)


if __name__ == "__main__":
    main()
