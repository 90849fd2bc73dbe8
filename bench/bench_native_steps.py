"""Single env steps with the substeps in one compiled call (socnav_mj.world.native_steps)
against the Python loop, side by side.

Two envs of the same configuration and seed, one with its simulator's native steps
switched off (``sim._native = None``: the Python loop over ``mj_step``), step whole
episodes with the same goal-seeking robot in alternating blocks; every step's robot
observation must agree bit for bit. Prints microseconds per step and the python /
native ratio (> 1: native faster).

    python bench/bench_native_steps.py                        # SimpleCircle, DenseSquare, Room
    python bench/bench_native_steps.py --envs SimpleCircle --blocks 9 --steps 2000
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from socnav_mj.env import SocNavEnv
from socnav_mj.world import native_steps

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import alternate, ratio_text  # noqa: E402
from bench_vector import goal_seeking  # noqa: E402

from socnav_mj.cli.common import script_parser


def block_us(env: SocNavEnv, state: dict, steps: int) -> tuple[float, list]:
    """Microseconds per step over ``steps`` steps (resets included) and the observations."""
    obs, seen = state["obs"], []
    start = time.perf_counter()
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(goal_seeking(obs["robot"]))
        seen.append(obs["robot"])
        if terminated or truncated:
            obs = env.reset()[0]
    state["obs"] = obs
    return (time.perf_counter() - start) / steps * 1e6, seen


def main() -> None:
    ap = script_parser(__doc__)
    ap.add_argument("--envs", nargs="+", default=["SimpleCircle", "DenseSquare", "Room"])
    ap.add_argument("--blocks", type=int, default=7, help="alternating block pairs")
    ap.add_argument("--steps", type=int, default=1000, help="env steps per block")
    args = ap.parse_args()
    if not native_steps.available():
        print(f"native steps unavailable here: {native_steps.unavailable_reason()}")
        raise SystemExit(2)
    for name in args.envs:
        envs = {"python": SocNavEnv(name), "native": SocNavEnv(name)}
        envs["python"].sim._native = None
        states = {k: {"obs": e.reset(seed=0)[0]} for k, e in envs.items()}
        names = ("python", "native")
        times, same = alternate(
            names,
            lambda k, _b, envs=envs, states=states: block_us(envs[k], states[k], args.steps),
            args.blocks,
        )
        print(
            f"{name:12s} python {statistics.median(times['python']):6.1f} us  native "
            f"{statistics.median(times['native']):6.1f} us a step  {ratio_text(times, names)}  "
            f"observations {'same' if same else 'DIFFERENT'}"
        )


if __name__ == "__main__":
    main()
