"""Physics soak: many seeded episodes with a random robot in every named environment and
crowd model, checking what must never happen and how deep bodies ever sink in.

Each control step the robot takes a uniformly random velocity in its v_pref disc (from
its own seeded generator). At every physics sample of every step it records: non-finite
positions, MuJoCo warnings of any kind (the divergence ones would also stop the env with
a SimulationError, counted here), the deepest human-human and robot-human overlap
(centre distance below the radii sum) and the deepest agent-obstacle penetration
(obstacle distance below the agent's radius).

    python bench/physics_soak.py                   # 10,000 episodes: 9 envs x 3 crowds
    python bench/physics_soak.py --episodes 270    # a quick look
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import SimulationError
from socnav_mj.obstacles import obstacle_distances
from socnav_mj.presets import ENVIRONMENTS

CROWDS = ("orca", "sf", "diverse")


def overlaps(trace: np.ndarray, radii: np.ndarray, n: int) -> tuple[float, float]:
    """Deepest (human-human, robot-human) overlap in m over the samples of one step."""
    p = trace[1:, : n + 1]  # (S, n + 1, 2): robot first
    d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1)
    r = radii[: n + 1]
    gap = d - (r[:, None] + r[None, :])
    robot = float(max(0.0, -gap[:, 0, 1:].min())) if n else 0.0
    if n < 2:
        return 0.0, robot
    iu = np.triu_indices(n, 1)
    return float(max(0.0, -gap[:, 1:, 1:][:, iu[0], iu[1]].min())), robot


def soak(env_name: str, crowd: str, episodes: int, seed: int) -> dict:
    env = SocNavEnv(env_name, human_model=crowd)
    step, traces = env.sim.step, []

    def recording_step(setpoints):
        ev = step(setpoints)
        traces.append(ev.trace)
        return ev

    env.sim.step = recording_step
    out = {"episodes": 0, "steps": 0, "nonfinite": 0, "warnings": 0, "diverged": 0,
           "human_human": 0.0, "robot_human": 0.0, "wall": 0.0}  # fmt: skip
    for i in range(episodes):
        rng = np.random.default_rng(seed + i)
        env.reset(seed=seed + i)
        n, v_pref = env.scenario.n_humans, env.scenario.robot_v_pref
        done = False
        while not done:
            ang, speed = rng.uniform(0, 2 * np.pi), v_pref * np.sqrt(rng.uniform())
            try:
                _, _, term, trunc, _ = env.step([speed * np.cos(ang), speed * np.sin(ang)])
            except SimulationError:
                out["diverged"] += 1
                break
            done = term or trunc
            trace = traces.pop()
            out["steps"] += 1
            out["nonfinite"] += int(not np.isfinite(trace).all())
            hh, rh = overlaps(trace, env._radii, n)
            out["human_human"] = max(out["human_human"], hh)
            out["robot_human"] = max(out["robot_human"], rh)
            if env.obstacles:
                pts = trace[1:, : n + 1].reshape(-1, 2)
                dist = obstacle_distances(env._obstacle_set, pts).reshape(-1, n + 1)
                depth = (np.asarray(env._radii[: n + 1]) - dist).max()
                out["wall"] = max(out["wall"], float(depth))
        out["warnings"] += int(env.world.data.warning.number.sum())
        out["episodes"] += 1
    env.close()
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--episodes", type=int, default=10_000, help="in all, split over the cells")
    p.add_argument("--seed", type=int, default=50_000)
    args = p.parse_args()
    cells = [(e, c) for e in ENVIRONMENTS for c in CROWDS]
    per = max(1, -(-args.episodes // len(cells)))
    print(f"mujoco {mujoco.__version__}; {per} episodes per cell, seeds {args.seed}+\n")
    print("| env | crowd | episodes | steps | non-finite | MuJoCo warnings | diverged | "
          "human-human cm | robot-human cm | agent-obstacle cm |")  # fmt: skip
    print("|---" * 10 + "|")
    total: dict = {}
    t0 = time.perf_counter()
    for env_name, crowd in cells:
        r = soak(env_name, crowd, per, args.seed)
        for k, v in r.items():
            total[k] = max(total.get(k, 0.0), v) if isinstance(v, float) else total.get(k, 0) + v
        print(f"| {env_name} | {crowd} | {r['episodes']} | {r['steps']} | {r['nonfinite']} | "
              f"{r['warnings']} | {r['diverged']} | {100 * r['human_human']:.2f} | "
              f"{100 * r['robot_human']:.2f} | {100 * r['wall']:.2f} |", flush=True)  # fmt: skip
    print(f"| all | | {total['episodes']} | {total['steps']} | {total['nonfinite']} | "
          f"{total['warnings']} | {total['diverged']} | {100 * total['human_human']:.2f} | "
          f"{100 * total['robot_human']:.2f} | {100 * total['wall']:.2f} |")  # fmt: skip
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
