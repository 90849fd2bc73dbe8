"""Env step speed against a plain kinematic loop doing the same crowd work, side by side.

For every environment and crowd model, alternates blocks of (a) ``SocNavEnv.step``
and (b) a kinematic loop that calls the *same* crowd controllers (the same
rvo2 calls, the same Social Force code) and integrates positions += v * dt with
no physics. Only step time is timed (resets excluded) in both. Prints steps/s,
the ratio env / kinematic (target <= 3 on SimpleCircle and DenseSquare), and
where env time goes (MuJoCo, rvo2, the rest) from a separately instrumented run.

    python bench/bench_step.py            # all six envs, orca and diverse
    python bench/bench_step.py --envs SimpleCircle DenseSquare --steps 3000
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.crowd import Crowd, CrowdSnapshot
from socnav_mj.crowd.orca import BlockSolve
from socnav_mj.env import SocNavEnv
from socnav_mj.presets import ENVIRONMENTS, env_config
from socnav_mj.scenarios import sample


def goal_seeking(robot_pos: np.ndarray, goal: np.ndarray, v_pref: float) -> np.ndarray:
    d = goal - robot_pos
    n = float(np.hypot(*d))
    return d * (min(v_pref, n / 0.25) / n) if n > 1e-9 else np.zeros(2)


def env_block(env: SocNavEnv, steps: int, state: dict) -> float:
    """Seconds spent inside env.step for ``steps`` steps (resets not timed); MuJoCo's own
    step timer's share of them accumulates in ``state["physics"]`` (read outside the
    timed window: a reset zeroes the timer)."""
    spent = 0.0
    obs = state.get("obs")
    timer = int(mujoco.mjtTimer.mjTIMER_STEP)
    for _ in range(steps):
        if obs is None:
            state["seed"] = state.get("seed", 0) + 1
            obs, _ = env.reset(seed=state["seed"])
        a = goal_seeking(obs["robot"][0:2].astype(float), obs["robot"][5:7].astype(float), 1.0)
        before = env.world.data.timer[timer].duration
        t = time.perf_counter()
        obs, _, term, trunc, _ = env.step(a)
        spent += time.perf_counter() - t
        state["physics"] = state.get("physics", 0.0) + env.world.data.timer[timer].duration - before
        if term or trunc:
            obs = None
    state["obs"] = obs
    return spent


def kinematic_block(name: str, model: str, steps: int, state: dict) -> float:
    """The same crowd controllers, integrated kinematically (CrowdNav-style)."""
    cfg = env_config(name, {"scenario": {"human_model": model}})
    dt = cfg.physics.control_dt
    if "crowd" not in state:
        state["crowd"] = Crowd(cfg.crowd, dt)
    crowd = state["crowd"]
    spent = 0.0
    for _ in range(steps):
        if state.get("scen") is None:
            state["seed"] = state.get("seed", 0) + 1
            scen = sample(np.random.default_rng(state["seed"]), cfg.scenario)
            crowd.start(scen)
            state.update(
                scen=scen,
                hp=scen.human_starts.copy(),
                hv=np.zeros((scen.n_humans, 2)),
                rp=scen.robot_start.copy(),
                rv=np.zeros(2),
                t=0.0,
            )
        s = state
        a = goal_seeking(s["rp"], s["scen"].robot_goal, 1.0)
        t = time.perf_counter()
        sp = crowd.setpoints(CrowdSnapshot(s["hp"], s["hv"], s["rp"], s["rv"]))
        s["hp"] = s["hp"] + sp * dt
        s["hv"] = sp
        s["rp"] = s["rp"] + a * dt
        s["rv"] = a
        crowd.mark_arrivals(s["hp"])
        rel = s["hp"] - s["rp"]
        d_min = float(np.min(np.hypot(rel[:, 0], rel[:, 1]) - s["scen"].human_radii - 0.3))
        s["t"] += dt
        done = (
            d_min < 0
            or np.hypot(*(s["rp"] - s["scen"].robot_goal)) < 0.3
            or s["t"] >= cfg.time_limit
        )
        spent += time.perf_counter() - t
        if done:
            s["scen"] = None
    return spent


class _Timed:
    """Accumulates wall time of a wrapped callable."""

    def __init__(self, fn):
        self.fn, self.total = fn, 0.0

    def __call__(self, *a, **k):
        t = time.perf_counter()
        try:
            return self.fn(*a, **k)
        finally:
            self.total += time.perf_counter() - t


def time_shares(name: str, model: str, steps: int) -> tuple[float, float]:
    """(MuJoCo share, rvo2 share) of env.step time, from an instrumented run: MuJoCo's
    own step timer (mj_step also runs from compiled code, socnav_mj.world.native_steps)
    and every ORCA solve, the all-ORCA crowd's and the mixed crowd's, through BlockSolve."""
    real_solve = BlockSolve.__call__
    solve = _Timed(real_solve)
    BlockSolve.__call__ = lambda self, *a: solve(self, *a)
    try:
        env, state = SocNavEnv(name, human_model=model), {}
        spent = env_block(env, steps, state)
    finally:
        BlockSolve.__call__ = real_solve
    return state["physics"] / spent, solve.total / spent


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--envs", nargs="+", default=list(ENVIRONMENTS))
    p.add_argument("--models", nargs="+", default=["orca", "diverse"])
    p.add_argument("--steps", type=int, default=2000, help="steps per block")
    p.add_argument("--rounds", type=int, default=5, help="alternating blocks of each loop")
    args = p.parse_args()
    print(
        "| env | humans | mode | env steps/s | kinematic steps/s | ratio | MuJoCo | rvo2 | other |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.envs:
        for model in args.models:
            env = SocNavEnv(name, human_model=model)
            e_state, k_state = {}, {}
            env_block(env, 200, e_state)  # warm-up
            kinematic_block(name, model, 200, k_state)
            e_rates, k_rates = [], []
            for _ in range(args.rounds):
                e_rates.append(args.steps / env_block(env, args.steps, e_state))
                k_rates.append(args.steps / kinematic_block(name, model, args.steps, k_state))
            e, k = statistics.median(e_rates), statistics.median(k_rates)
            mj, rvo = time_shares(name, model, args.steps)
            print(
                f"| {name} | {env.cfg.scenario.n_humans} | {model} | {e:,.0f} | {k:,.0f} | "
                f"{k / e:.2f} | {mj:.0%} | {rvo:.0%} | {1 - mj - rvo:.0%} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
