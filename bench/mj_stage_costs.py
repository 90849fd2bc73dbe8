"""Where MuJoCo's step goes, per world-step: one SocNavEnv's own small model against one
world of an N-world SocNavVectorEnv, from MuJoCo's own stage timers (``MjData.timer``).

python bench/mj_stage_costs.py --env SimpleCircle --n 32 --steps 300

Both run whole episodes with the goal-seeking robot of bench_vector.py. The vector env's
timers are divided by N, so the columns compare what one world's physics costs in each;
"step" is all of ``mj_step``. Issue 17's vector target needs the rest of a vector step to
fit beside the vector column's "step" (bench/RESULTS.md, "The floor under the vector ratio").
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_vector import goal_seeking  # noqa: E402

from socnav_mj.cli.common import script_parser  # noqa: E402
from socnav_mj.env import SocNavEnv  # noqa: E402
from socnav_mj.vector import SocNavVectorEnv  # noqa: E402

STAGES = {
    "step": "mjTIMER_STEP",
    "kinematics": "mjTIMER_POS_KINEMATICS",
    "inertia": "mjTIMER_POS_INERTIA",
    "collision": "mjTIMER_POS_COLLISION",
    "make constraints": "mjTIMER_POS_MAKE",
    "velocity": "mjTIMER_VELOCITY",
    "constraint solve": "mjTIMER_CONSTRAINT",
    "advance": "mjTIMER_ADVANCE",
}


def _read(data: mujoco.MjData) -> np.ndarray:
    return np.array(
        [data.timer[int(getattr(mujoco.mjtTimer, t))].duration for t in STAGES.values()]
    )


def single_costs(env_name: str, steps: int) -> np.ndarray:
    """Seconds per step of each stage in one SocNavEnv (episodes restart as they end; a
    reset zeroes MuJoCo's timers, so they are read around every step)."""
    env = SocNavEnv(env_name)
    obs, _ = env.reset(seed=0)
    seed, total = 1, np.zeros(len(STAGES))
    for _ in range(steps):
        before = _read(env.world.data)
        obs, _, term, trunc, _ = env.step(goal_seeking(obs["robot"][None])[0])
        total += _read(env.world.data) - before
        if term or trunc:
            obs, _ = env.reset(seed=seed)
            seed += 1
    return total / steps


def vector_costs(env_name: str, n: int, steps: int) -> np.ndarray:
    """Seconds per world-step of each stage in an n-world vector env (same_step resets)."""
    venv = SocNavVectorEnv(env_name, num_envs=n, autoreset_mode="same_step")
    obs = venv.reset(seed=0)[0]
    before = _read(venv.world.data)
    for _ in range(steps):
        obs = venv.step(goal_seeking(obs["robot"]))[0]
    return (_read(venv.world.data) - before) / (steps * n)


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--env", default="SimpleCircle")
    p.add_argument("--n", type=int, default=32, help="worlds in the vector env")
    p.add_argument("--steps", type=int, default=300, help="steps of each env")
    args = p.parse_args(argv)
    if args.n < 1 or args.steps < 1:
        p.error("--n and --steps must be >= 1")
    single = single_costs(args.env, args.steps)
    vector = vector_costs(args.env, args.n, args.steps)
    print(f"{args.env}, {args.steps} steps; us per world-step (single env | 1 of {args.n} worlds)")
    for name, a, b in zip(STAGES, single, vector, strict=True):
        print(f"{name:18s} {a * 1e6:8.1f} | {b * 1e6:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
