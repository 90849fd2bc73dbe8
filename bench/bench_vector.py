"""The vector env (N worlds in one MuJoCo model) against N single envs stepped in a loop.

Side by side in alternating blocks, same env, same goal-seeking robot, whole episodes
(every reset included, autoreset in the vector env): steps per second per core, where a
step is one world's control step. Prints each block pair's ratio and the median; target
(issue 17) >= 4x at N = 32 with 5 humans (SimpleCircle), >= 2x with 20 (DenseSquare).
MuJoCo's own step timer gives its share of each side's time, and from the vector env's
share the ceiling: the ratio were everything but ``mj_step`` free in the vector env. The
vector env's ORCA solves (RVO2's setters, ``doStep`` and getters, one simulator per
world, all in one call a step: socnav_mj.crowd.orca.BlockSolve) are timed too, in a
separate block: the floor column is the ratio were everything but ``mj_step`` and the
ORCA solves free; the last column also keeps the resets' scenario sampling (the single
env's generator calls).

    python bench/bench_vector.py                              # N = 1, 8, 32; both envs
    python bench/bench_vector.py --envs SimpleCircle --n 32 --blocks 7 --steps 200
    python bench/bench_vector.py --human-model social_force   # a Social Force crowd
"""

from __future__ import annotations

import os
import statistics
import time

import mujoco
import numpy as np

import socnav_mj.vector as vector_module
from socnav_mj.cli.common import script_parser
from socnav_mj.crowd.orca import BlockSolve
from socnav_mj.env import SocNavEnv
from socnav_mj.vector import SocNavVectorEnv


def goal_seeking(robot: np.ndarray) -> np.ndarray:
    """Actions (..., 2) toward the goal at v_pref from robot observations (..., 9)."""
    to_goal = robot[..., 5:7] - robot[..., 0:2]
    norm = np.maximum(np.linalg.norm(to_goal, axis=-1, keepdims=True), 1e-9)
    return (to_goal / norm * robot[..., 7:8]).astype(np.float32)


def mujoco_seconds(data: mujoco.MjData) -> float:
    """Seconds MuJoCo has spent in mj_step on this data (its own always-on timer)."""
    return data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration


def single_block(envs: list[SocNavEnv], obs: list[dict], steps: int) -> float:
    """World-steps per second of ``steps`` rounds over the single envs."""
    start = time.perf_counter()
    for _ in range(steps):
        for k, env in enumerate(envs):
            o, _, terminated, truncated, _ = env.step(goal_seeking(obs[k]["robot"]))
            obs[k] = env.reset()[0] if terminated or truncated else o
    return len(envs) * steps / (time.perf_counter() - start)


def single_mujoco_share(envs: list[SocNavEnv], obs: list[dict], steps: int) -> float:
    """MuJoCo's share of the single envs' time, from a separate block (a reset zeroes the
    timer, so it is read around every step; not used for the speed figures)."""
    physics, start = 0.0, time.perf_counter()
    for _ in range(steps):
        for k, env in enumerate(envs):
            before = mujoco_seconds(env.world.data)
            o, _, terminated, truncated, _ = env.step(goal_seeking(obs[k]["robot"]))
            physics += mujoco_seconds(env.world.data) - before
            obs[k] = env.reset()[0] if terminated or truncated else o
    return physics / (time.perf_counter() - start)


def vector_block(venv: SocNavVectorEnv, state: dict, steps: int) -> tuple[float, float]:
    physics = mujoco_seconds(venv.world.data)
    start = time.perf_counter()
    obs = state["obs"]
    for _ in range(steps):
        obs = venv.step(goal_seeking(obs["robot"]))[0]
    state["obs"] = obs
    spent = time.perf_counter() - start
    physics = mujoco_seconds(venv.world.data) - physics
    return venv.num_envs * steps / spent, physics / spent


def vector_shares(venv: SocNavVectorEnv, state: dict, steps: int) -> tuple[float, float]:
    """The shares of the vector env's time spent in its ORCA solves and in sampling the
    resets' scenarios, from a separate block whose solvers and sampler are wrapped in a
    timer (not used for the speed figures)."""
    spent = {"orca": 0.0, "sample": 0.0}

    def timed(what: str, func):
        def call(*args):
            t0 = time.perf_counter()
            out = func(*args)
            spent[what] += time.perf_counter() - t0
            return out

        return call

    solve = BlockSolve.__call__  # every world's solves: one call a step
    BlockSolve.__call__ = timed("orca", solve)
    sample = vector_module.sample
    vector_module.sample = timed("sample", sample)
    try:
        start = time.perf_counter()
        vector_block(venv, state, steps)
        total = time.perf_counter() - start
        return spent["orca"] / total, spent["sample"] / total
    finally:
        BlockSolve.__call__ = solve
        vector_module.sample = sample


def compare(env_name: str, n: int, blocks: int, steps: int, options: dict) -> dict:
    envs = [SocNavEnv(env_name, **options) for _ in range(n)]
    obs = [env.reset(seed=k)[0] for k, env in enumerate(envs)]
    venv = SocNavVectorEnv(env_name, num_envs=n, autoreset_mode="same_step", **options)
    state = {"obs": venv.reset(seed=0)[0]}
    single_block(envs, obs, max(1, steps // 10))  # warm up both
    vector_block(venv, state, max(1, steps // 10))
    singles, vectors = [], []
    for _ in range(blocks):
        singles.append(single_block(envs, obs, steps))
        vectors.append(vector_block(venv, state, steps))
    ratios = [v[0] / s for v, s in zip(vectors, singles, strict=True)]
    orca, sampling = vector_shares(venv, state, steps)
    return {
        "single": statistics.median(singles),
        "vector": statistics.median(v[0] for v in vectors),
        "ratio": statistics.median(ratios),
        "ratios": ratios,
        "single_mujoco": single_mujoco_share(envs, obs, steps),
        "vector_mujoco": statistics.median(v[1] for v in vectors),
        "vector_orca": orca,
        "vector_sample": sampling,
    }


def main() -> None:
    ap = script_parser(__doc__)
    ap.add_argument("--envs", nargs="+", default=["SimpleCircle", "DenseSquare"])
    ap.add_argument("--n", nargs="+", type=int, default=[1, 8, 32])
    ap.add_argument("--blocks", type=int, default=5, help="alternating block pairs")
    ap.add_argument("--steps", type=int, default=100, help="vector steps per block")
    ap.add_argument("--human-model", default=None, help="e.g. orca, social_force, diverse")
    args = ap.parse_args()
    options = {"human_model": args.human_model} if args.human_model else {}
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print(
        "env           N   single env loop   vector env   vector / single (median; blocks)"
        "   MuJoCo share single / vector   ceiling   ORCA share vector   floor"
        "   sampling share vector   floor with sampling"
    )
    for name in args.envs:
        for n in args.n:
            r = compare(name, n, args.blocks, args.steps, options)
            blocks = " ".join(f"{x:.2f}" for x in r["ratios"])
            # were everything but mj_step free in the vector env, its rate would be
            # vector / vector_mujoco: that over the single env's rate bounds the ratio
            ceiling = r["vector"] / r["vector_mujoco"] / r["single"]
            floor = r["vector"] / (r["vector_mujoco"] + r["vector_orca"]) / r["single"]
            # the resets' sampling is the single env's too (same generator calls)
            kept = r["vector_mujoco"] + r["vector_orca"] + r["vector_sample"]
            floor_sampling = r["vector"] / kept / r["single"]
            print(
                f"{name:<12} {n:>3}   {r['single']:>9.0f} st/s   {r['vector']:>7.0f} st/s"
                f"   {r['ratio']:.2f}x  ({blocks})"
                f"   {r['single_mujoco']:.0%} / {r['vector_mujoco']:.0%}   {ceiling:.1f}x"
                f"   {r['vector_orca']:.0%}   {floor:.1f}x"
                f"   {r['vector_sample']:.0%}   {floor_sampling:.1f}x"
            )
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
