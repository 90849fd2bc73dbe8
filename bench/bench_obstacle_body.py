"""A walled vector world's obstacles in the world body or in a static body per world.

Builds the same vector world twice (socnav_mj.world.builder.build_vector_world with
``obstacle_bodies=False``: every world's walls in MuJoCo's world body, the earlier layout;
and the default, a static body per world holding its own walls), puts both in the same
walked state (bench_shells.walked_state), checks that both hold the same contacts, and
times ``mj_collision`` and ``mj_step`` over control steps restarted from that state, in
alternating blocks. MuJoCo's broad phase pairs the world body with every collidable body
and then tests each of its geoms against each of the body's, so with N worlds every agent
is tested against N worlds' walls; a static body per world enters the sweep with the
bounds of its own walls. Prints microseconds per physics step and the world-body /
own-body ratio (> 1: own bodies faster).

    python bench/bench_obstacle_body.py                     # Corridor, Doorway, Room; N = 32
    python bench/bench_obstacle_body.py --envs Corridor --n 8 32 --blocks 9
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import collision_and_step, run, same_contacts, walked_worlds  # noqa: E402

WALLED_ENVS = ["Corridor", "Doorway", "Room"]


def compare(env_name: str, n: int, blocks: int, reps: int) -> None:
    worlds = walked_worlds(env_name, n, {"world-body": {"obstacle_bodies": False}, "own-body": {}})
    shared, own = worlds["world-body"], worlds["own-body"]
    same = same_contacts(worlds) and shared.data.qpos.tobytes() == own.data.qpos.tobytes()
    walls = int((shared.model.geom_bodyid == 0).sum()) - 1  # less the floor
    bodies = own.model.nbody - shared.model.nbody
    print(
        f"{env_name} N = {n}: {walls} walls in the world body / {bodies} static bodies; "
        f"contacts {shared.data.ncon} / {own.data.ncon} "
        f"({'same, and the same walked state' if same else 'DIFFERENT'})"
    )
    collision_and_step(worlds, ("world-body", "own-body"), reps, blocks)


def main() -> None:
    run(compare, __doc__, WALLED_ENVS)


if __name__ == "__main__":
    main()
