"""Human-human contacts in a vector world: explicit pairs against shells, side by side.

Builds the same vector world twice (socnav_mj.world.builder.build_vector_world with
``shells=False``: every world lists its human pairs, as the single world does; and the
default ``shells=True``: a transparent twin capsule per human), puts both in the same
state (each world's sampled scenario, then a second of every agent walking to its goal),
checks that both find the same contacts, and times ``mj_collision`` and ``mj_step``
over control steps restarted from that state, in alternating blocks. Prints microseconds
per physics step and the pairs / shells ratio (> 1: shells faster).

    python bench/bench_shells.py                        # DenseSquare and SimpleCircle, N = 32
    python bench/bench_shells.py --envs DenseSquare --n 8 32 --blocks 9
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from socnav_mj.env_setup import resolve_env
from socnav_mj.scenarios import sample
from socnav_mj.world.builder import VectorWorld, build_vector_world

STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def walked_state(worlds: list[VectorWorld], env_name: str, seed: int) -> None:
    """Every world of every VectorWorld at the same sampled scenario, agents walking
    straight to their goals for one second (40 physics steps), so that some touch."""
    cfg, _ = resolve_env(env_name)
    n_agents = worlds[0].handles[0].n_agents
    rng = np.random.default_rng(seed)
    scenarios = [sample(rng, cfg.scenario) for _ in range(worlds[0].n_worlds)]
    for w in worlds:
        setpoints = np.zeros_like(w.state.ctrl)
        for k, sc in enumerate(scenarios):
            w.state.reset_world(k, *sc.agent_layout(n_agents))
            goals = np.zeros((n_agents, 2))
            goals[0], goals[1 : sc.n_humans + 1] = sc.robot_goal, sc.human_goals
            heading = goals - w.state.pos[k]
            norm = np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-9)
            setpoints[k] = np.where(goals.any(axis=1)[:, None], heading / norm, 0.0)
        w.state.set_setpoints(setpoints)
        mujoco.mj_step(w.model, w.data, 40)


def per_step_us(w: VectorWorld, state: np.ndarray, what: str, reps: int) -> float:
    """Microseconds per physics step: ``reps`` // 10 control steps (10 physics steps each)
    from ``state``, each restarted there, so the timed crowd stays the walked one."""
    total, n = 0.0, 0
    for _ in range(max(reps // 10, 1)):
        mujoco.mj_setState(w.model, w.data, state, STATE)
        mujoco.mj_forward(w.model, w.data)
        t = time.perf_counter()
        if what == "mj_step":
            mujoco.mj_step(w.model, w.data, 10)
        else:
            for _ in range(10):
                mujoco.mj_collision(w.model, w.data)
        total += time.perf_counter() - t
        n += 10
    return total / n * 1e6


def compare(env_name: str, n: int, blocks: int, reps: int) -> None:
    cfg, scene = resolve_env(env_name)
    arena = scene.spec if scene is not None else None
    kw = {"arena": arena} if arena is not None else {}
    pairs = build_vector_world(n, cfg.capacity, cfg.physics, shells=False, **kw)
    shells = build_vector_world(n, cfg.capacity, cfg.physics, **kw)
    walked_state([pairs, shells], env_name, seed=0)
    states = {}
    for name, w in (("pairs", pairs), ("shells", shells)):
        mujoco.mj_forward(w.model, w.data)
        states[name] = np.empty(mujoco.mj_stateSize(w.model, STATE))
        mujoco.mj_getState(w.model, w.data, states[name], STATE)
    ncon = (pairs.data.ncon, shells.data.ncon)
    dist = [np.sort(w.data.contact.dist[: w.data.ncon]) for w in (pairs, shells)]
    same = ncon[0] == ncon[1] and np.allclose(dist[0], dist[1], atol=1e-12)
    print(
        f"{env_name} N = {n}: {pairs.model.npair} pairs / {shells.model.ngeom} geoms; "
        f"contacts {ncon[0]} / {ncon[1]} ({'same' if same else 'DIFFERENT'})"
    )
    for what in ("mj_collision", "mj_step"):
        times: dict[str, list[float]] = {"pairs": [], "shells": []}
        for b in range(blocks):
            order = ("pairs", "shells") if b % 2 == 0 else ("shells", "pairs")
            for name in order:
                w = pairs if name == "pairs" else shells
                times[name].append(per_step_us(w, states[name], what, reps))
        ratios = [p / s for p, s in zip(times["pairs"], times["shells"], strict=True)]
        print(
            f"  {what:13s} pairs {statistics.median(times['pairs']):7.1f} us  "
            f"shells {statistics.median(times['shells']):7.1f} us  "
            f"pairs/shells {statistics.median(ratios):.2f}x  "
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
