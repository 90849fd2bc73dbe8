"""Human-human contacts in a vector world: explicit pairs, shells and signed margins.

Builds the same vector world three ways (socnav_mj.world.builder.build_vector_world with
``human_contacts`` PAIRS: every world lists its human pairs, as the single world with
obstacles does; SHELLS: a transparent twin capsule per human, the default with
obstacles; SIGNED: capsule margins of +m/2 for humans and -m/2 for the robot, the default
in open scenes), puts them in the same state (each world's sampled scenario, then a
second of every agent walking to its goal), checks that all find the same contacts, and
times ``mj_collision`` and ``mj_step`` over control steps restarted from that state, in
alternating blocks: pairs against shells, and each against signed margins. Prints
microseconds per physics step and the ratios (> 1: the second faster). With ``--n 1``
pairs against signed is the single env's world with and without its pairs.

    python bench/bench_shells.py                        # DenseSquare and SimpleCircle, N = 32
    python bench/bench_shells.py --envs DenseSquare --n 1 8 32 --blocks 9
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from socnav_mj.cli.common import script_parser
from socnav_mj.env_setup import resolve_env
from socnav_mj.scenarios import sample
from socnav_mj.world.builder import HumanContacts, VectorWorld, build_vector_world

STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def walked_state(worlds: list[VectorWorld], env_name: str, seed: int) -> None:
    """Every world of every VectorWorld at the same sampled scenario, agents walking
    straight to their goals for one second (40 physics steps), so that some touch."""
    cfg, scene = resolve_env(env_name)
    obstacles = scene.obstacles() if scene is not None else ()
    n_agents = worlds[0].handles[0].n_agents
    rng = np.random.default_rng(seed)
    scenarios = [sample(rng, cfg.scenario, obstacles) for _ in range(worlds[0].n_worlds)]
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


def walked_worlds(env_name: str, n: int, variants: dict[str, dict]) -> dict[str, VectorWorld]:
    """One vector world of ``env_name`` per variant (``build_vector_world`` keyword
    arguments), all in the same walked state (``walked_state``)."""
    cfg, scene = resolve_env(env_name)
    kw = {"arena": scene.spec} if scene is not None else {}
    worlds = {
        name: build_vector_world(n, cfg.capacity, cfg.physics, **kw, **options)
        for name, options in variants.items()
    }
    walked_state(list(worlds.values()), env_name, seed=0)
    return worlds


def same_contacts(worlds: dict[str, VectorWorld], atol: float = 0.0) -> bool:
    """After ``mj_forward``, whether every world holds the first one's contacts (their
    sorted distances, to ``atol``)."""
    dists = []
    for w in worlds.values():
        mujoco.mj_forward(w.model, w.data)
        dists.append(np.sort(w.data.contact.dist[: w.data.ncon]))
    return all(len(d) == len(dists[0]) and np.allclose(d, dists[0], atol=atol) for d in dists)


def saved_states(worlds: dict[str, VectorWorld]) -> dict[str, np.ndarray]:
    """Each world's integration state after ``mj_forward`` (to restart blocks from)."""
    states = {}
    for name, w in worlds.items():
        mujoco.mj_forward(w.model, w.data)
        states[name] = np.empty(mujoco.mj_stateSize(w.model, STATE))
        mujoco.mj_getState(w.model, w.data, states[name], STATE)
    return states


def alternate(
    names: tuple[str, str], block: Callable[[str, int], tuple[float, Any]], blocks: int
) -> tuple[dict[str, list[float]], bool]:
    """``blocks`` alternating pairs of ``block(name, b)`` -> (time, output), the order
    flipped every block so that drift hits both alike: each name's times, and whether
    both outputs of every block were equal (``np.array_equal`` of their items; None
    outputs are not compared)."""
    times: dict[str, list[float]] = {name: [] for name in names}
    same = True
    for b in range(blocks):
        out = {}
        for name in names if b % 2 == 0 else names[::-1]:
            t, out[name] = block(name, b)
            times[name].append(t)
        first, second = out.values()
        if first is not None:
            same &= all(np.array_equal(x, y) for x, y in zip(first, second, strict=True))
    return times, same


def ratio_text(times: dict[str, list[float]], names: tuple[str, str]) -> str:
    """'first/second 1.23x  (r1 r2 ...)': the median block ratio and every block's."""
    first, second = names
    ratios = [a / b for a, b in zip(times[first], times[second], strict=True)]
    return (
        f"{first}/{second} {statistics.median(ratios):.2f}x  "
        f"({' '.join(f'{r:.2f}' for r in ratios)})"
    )


def side_by_side(
    what: str, names: tuple[str, str], block_us: Callable[[str], float], blocks: int
) -> None:
    """``alternate`` over timings ``block_us(name)``; prints both medians and the first /
    second ratio."""
    first, second = names
    times, _ = alternate(names, lambda name, _b: (block_us(name), None), blocks)
    print(
        f"  {what:13s} {first} {statistics.median(times[first]):7.1f} us  "
        f"{second} {statistics.median(times[second]):7.1f} us  {ratio_text(times, names)}"
    )


def compare(env_name: str, n: int, blocks: int, reps: int) -> None:
    ways = {h.value: {"human_contacts": h} for h in HumanContacts}
    worlds = walked_worlds(env_name, n, ways)
    same = same_contacts(worlds, atol=1e-12)
    pairs = worlds["pairs"]
    print(
        f"{env_name} N = {n}: {pairs.model.npair} pairs / "
        f"{worlds['shells'].model.ngeom} geoms with shells / {worlds['signed'].model.ngeom} "
        f"signed; contacts {' / '.join(str(w.data.ncon) for w in worlds.values())} "
        f"({'same' if same else 'DIFFERENT'})"
    )
    for names in (("pairs", "shells"), ("pairs", "signed"), ("shells", "signed")):
        collision_and_step({k: worlds[k] for k in names}, names, reps, blocks)


def collision_and_step(
    worlds: dict[str, VectorWorld], names: tuple[str, str], reps: int, blocks: int
) -> None:
    """``side_by_side`` of ``mj_collision`` and of ``mj_step``, each block restarted from
    the worlds' saved states."""
    states = saved_states(worlds)
    for what in ("mj_collision", "mj_step"):
        side_by_side(
            what,
            names,
            lambda name, what=what: per_step_us(worlds[name], states[name], what, reps),
            blocks,
        )


OPEN_ENVS = ["DenseSquare", "SimpleCircle"]


def cli(doc: str, envs: list[str] = OPEN_ENVS) -> argparse.Namespace:
    """The A/B benches' options: environments, world counts, blocks, physics steps."""
    ap = script_parser(doc)
    ap.add_argument("--envs", nargs="+", default=envs)
    ap.add_argument("--n", nargs="+", type=int, default=[32])
    ap.add_argument("--blocks", type=int, default=7, help="alternating block pairs")
    ap.add_argument("--reps", type=int, default=200, help="physics steps per block")
    return ap.parse_args()


def run(
    compare_one: Callable[[str, int, int, int], object], doc: str, envs: list[str] = OPEN_ENVS
) -> list[object]:
    """``compare_one(env, n, blocks, reps)`` for every environment and world count asked
    for on the command line (``cli``, ``envs`` by default); its results."""
    args = cli(doc, envs)
    return [compare_one(e, n, args.blocks, args.reps) for e in args.envs for n in args.n]


def main() -> None:
    run(compare, __doc__)


if __name__ == "__main__":
    main()
