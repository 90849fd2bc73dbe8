"""What else could make a vector world's physics cheaper: worlds per model, and MuJoCo's
solver options, from MuJoCo's own stage timers (us per world-step).

python bench/mj_vector_options.py --env SimpleCircle --steps 200

Issue 17's 4x needs a vector world-step's ``mj_step`` well under the 32-world model's
(bench/RESULTS.md, "Where a world's physics goes"). Two levers keep the model's physics:
how many worlds one model holds (fixed per-call costs shared by more worlds), and the
solver options (Newton, CG or PGS; sparse or dense Jacobians; constraint islands on or
off), which give the same solution to the solver's tolerance but not the same floats, so
the env does not use them without a measurement. Each row runs the same episodes (the
goal-seeking robot of bench_vector.py); "drift" is the largest difference of the
observed agents' positions and velocities from the first row's over the run: the options'
different floats, grown through the contacts of the crowd. Rows alternate in ``--rounds``
rounds; medians are printed.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_vector import goal_seeking  # noqa: E402
from mj_stage_costs import STAGES, _read  # noqa: E402

from socnav_mj.cli.common import script_parser  # noqa: E402
from socnav_mj.vector import SocNavVectorEnv  # noqa: E402


def _disable(bit: str) -> Callable[[mujoco.MjModel], None]:
    def tweak(model: mujoco.MjModel) -> None:
        model.opt.disableflags |= int(getattr(mujoco.mjtDisableBit, bit))

    return tweak


def _set(field: str, value: int) -> Callable[[mujoco.MjModel], None]:
    def tweak(model: mujoco.MjModel) -> None:
        setattr(model.opt, field, value)

    return tweak


OPTIONS: dict[str, Callable[[mujoco.MjModel], None]] = {
    "as built (Newton, auto Jacobian, islands)": lambda model: None,
    "dense Jacobian": _set("jacobian", int(mujoco.mjtJacobian.mjJAC_DENSE)),
    "CG solver": _set("solver", int(mujoco.mjtSolver.mjSOL_CG)),
    "PGS solver": _set("solver", int(mujoco.mjtSolver.mjSOL_PGS)),
    "no islands": _disable("mjDSBL_ISLAND"),
}


def world_step_costs(
    env: str, n: int, steps: int, tweak: Callable[[mujoco.MjModel], None]
) -> tuple[np.ndarray, np.ndarray]:
    """(seconds per world-step of each stage, the agents' observations at every step)."""
    venv = SocNavVectorEnv(env, num_envs=n, autoreset_mode="same_step")
    tweak(venv.world.model)
    obs = venv.reset(seed=0)[0]
    before, robots = _read(venv.world.data), []
    for _ in range(steps):
        obs = venv.step(goal_seeking(obs["robot"]))[0]
        robots.append(np.concatenate([obs["robot"].ravel(), obs["humans"].ravel()]))
    return (_read(venv.world.data) - before) / (steps * n), np.array(robots)


def _row(label: str, costs: np.ndarray, drift: float | None = None) -> str:
    cells = " ".join(f"{c * 1e6:6.1f}" for c in costs)
    return f"{label:42s} {cells}" + ("" if drift is None else f"   {drift:.1e}")


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--env", default="SimpleCircle")
    p.add_argument("--n", type=int, default=32, help="worlds for the solver rows")
    p.add_argument("--worlds", type=int, nargs="+", default=[1, 4, 8, 16, 32, 64])
    p.add_argument("--steps", type=int, default=200, help="vector steps per row")
    p.add_argument("--rounds", type=int, default=3, help="alternating rounds (medians)")
    args = p.parse_args(argv)
    if min(args.worlds + [args.n, args.steps, args.rounds]) < 1:
        p.error("--worlds, --n, --steps and --rounds must be >= 1")
    head = " ".join(f"{s[:6]:>6s}" for s in STAGES)
    print(f"{args.env}, {args.steps} steps, median of {args.rounds} rounds; us per world-step")
    print(f"{'worlds per model':42s} {head}")
    per_n = {n: [] for n in args.worlds}
    for _ in range(args.rounds):
        for n in args.worlds:
            per_n[n].append(
                world_step_costs(args.env, n, args.steps, OPTIONS[next(iter(OPTIONS))])[0]
            )
    for n, runs in per_n.items():
        print(_row(f"{n} worlds", np.median(runs, axis=0)))
    print(f"\n{'solver options, ' + str(args.n) + ' worlds':42s} {head}   drift (m, m/s)")
    per_option: dict[str, list] = {name: [] for name in OPTIONS}
    drift: dict[str, float] = {}
    reference = None
    for _ in range(args.rounds):
        for name, tweak in OPTIONS.items():
            costs, robots = world_step_costs(args.env, args.n, args.steps, tweak)
            reference = robots if reference is None else reference
            per_option[name].append(costs)
            drift[name] = float(np.abs(robots - reference).max())
    for name, runs in per_option.items():
        print(_row(name, np.median(runs, axis=0), drift[name]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
