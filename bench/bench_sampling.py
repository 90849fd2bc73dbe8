"""Scenario sampling (one reset's placement): compiled against the Python loops with
ObstacleSet's numpy clearance test, side by side.

Every placement try in a scene with obstacles asks whether a disc keeps its clearance
from every obstacle. ``socnav_mj.scenarios.sample`` places the humans of open scenes and
of scenes with obstacles in one compiled call each (socnav_mj.scenarios.placement);
given any other ``free`` predicate the samplers run their Python loops. This times
``sample`` per environment as it is and with a predicate on ``ObstacleSet.distances``
(the numpy form: Python loops, as before 2026-12-24), in alternating blocks from the same
generator states, checks that both place the same humans, and prints milliseconds per
sample and the numpy / compiled ratio.

    python bench/bench_sampling.py                            # Room, Corridor, Doorway
    python bench/bench_sampling.py --envs Room --blocks 9 --samples 50
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from socnav_mj.env_setup import resolve_env
from socnav_mj.obstacles import Obstacle, ObstacleSet
from socnav_mj.scenarios import sampling
from socnav_mj.scenarios.placement import clearance_check

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import alternate, ratio_text  # noqa: E402

from socnav_mj.cli.common import script_parser


def numpy_check(obstacles: Sequence[Obstacle], clearance: float) -> Callable:
    """The clearance test as it was: ObstacleSet.distances of one point."""
    group = ObstacleSet(obstacles)
    return lambda point, radius: bool(group.distances(point)[0] > radius + clearance)


def block_ms(env: str, check: Callable, seed: int, samples: int) -> tuple[float, list]:
    """Milliseconds per ``sample`` call with ``check`` as the samplers' clearance test,
    and the sampled human starts."""
    cfg, scene = resolve_env(env)
    obstacles = scene.obstacles() if scene is not None else []
    sampling.clearance_check = check
    try:
        rng = np.random.default_rng(seed)
        start = time.perf_counter()
        placed = [
            sampling.sample(rng, cfg.scenario, obstacles).human_starts for _ in range(samples)
        ]
        return (time.perf_counter() - start) / samples * 1e3, placed
    finally:
        sampling.clearance_check = clearance_check


def main() -> None:
    ap = script_parser(__doc__)
    ap.add_argument("--envs", nargs="+", default=["Room", "Corridor", "Doorway"])
    ap.add_argument("--blocks", type=int, default=5, help="alternating block pairs")
    ap.add_argument("--samples", type=int, default=30, help="samples per block")
    args = ap.parse_args()
    checks = {"numpy": numpy_check, "compiled": clearance_check}
    for env in args.envs:
        block_ms(env, clearance_check, 0, 1)  # compile first
        times, same = alternate(
            ("numpy", "compiled"),
            lambda name, b, env=env: block_ms(env, checks[name], b, args.samples),
            args.blocks,
        )  # fmt: skip
        print(
            f"{env:10s} numpy {statistics.median(times['numpy']):7.2f} ms  compiled "
            f"{statistics.median(times['compiled']):6.2f} ms a sample  "
            f"{ratio_text(times, ('numpy', 'compiled'))}  "
            f"placements {'same' if same else 'DIFFERENT'}"
        )


if __name__ == "__main__":
    main()
