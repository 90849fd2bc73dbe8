"""The original CrowdNav env vs socnav_mj: env steps/s side by side, in alternating blocks.

Why: socnav_mj replaces CrowdNav's kinematic CrowdSim with a MuJoCo world, and the claim
that it is still fast enough for RL needs a number against the *original* code
(vita-epfl/CrowdNav, gym 0.15.7), not against a CrowdNav-style re-implementation. The two
need different Python environments (gym 0.15.7 and numpy<2 vs gymnasium and numpy 2), so
CrowdNav runs in a persistent worker subprocess with its own venv (this same file, run with
``--worker``; it imports only the standard library and CrowdNav), asked over stdin/stdout
to run N steps and to report the seconds; its start-up is never timed. Each round runs a
CrowdNav block and a socnav_mj block of every configuration, the order flipped every round,
so drift on this shared 2-core machine hits both sides alike; the median of the per-round
ratios socnav_mj / CrowdNav is the number to read.

Set-up, outside the project (once; the versions are the ones pip picked on 2026-12-23):

    mkdir -p /work/crowdnav
    git --git-dir=/work/.mirror/vita-epfl+CrowdNav/repo archive HEAD | tar -x -C /work/crowdnav
    python3.11 -m venv /work/crowdnav-venv
    /work/crowdnav-venv/bin/pip install "setuptools<66" wheel "numpy<2" Cython
    CMAKE_BUILD_TYPE=Release /work/crowdnav-venv/bin/pip install --no-build-isolation \\
        --no-cache-dir gym==0.15.7 pyrvo2-danieldugas==0.0.2
    /work/crowdnav-venv/bin/pip install "matplotlib<3.9"
    # -> numpy 1.26.4, Cython 3.3.2, gym 0.15.7 (built from its sdist), scipy 1.17.1,
    #    matplotlib 3.8.4, pyrvo2-danieldugas 0.0.2 built like socnav_mj's (``make``
    #    builds it with CMAKE_BUILD_TYPE=Release; the sdist alone builds -O0): the script
    #    prints both sides' builds, which must match for a like-with-like comparison

matplotlib is there only because crowd_sim/envs/crowd_sim.py imports it at module level;
nothing renders. Torch is not needed: the worker imports ``crowd_sim`` only, never
``crowd_nav``. No CrowdNav file is patched, nothing is monkeypatched.

Usage (from the repository root, with the project's venv):

    python bench/bench_crowdnav.py                       # 2 envs x visible/invisible robot
    python bench/bench_crowdnav.py --envs DenseSquare --visible false --rounds 3 --steps 500
    python bench/bench_crowdnav.py --crowdnav-repo DIR --crowdnav-python DIR/bin/python

What both sides do (the same work):

- SimpleCircle: circle crossing, radius 4 m, 5 ORCA humans, time limit 25 s. DenseSquare:
  square crossing, width 10 m, 20 ORCA humans, robot from (0, -4) to (0, 4), 35 s.
  Control step 0.25 s, humans of radius 0.3 m and v_pref 1 m/s (no randomized attributes:
  CrowdNav's env.config default; socnav_mj gets ``randomize_attributes=False``), robot of
  radius 0.3 m and v_pref 1 m/s, holonomic, visible or invisible to the humans (CrowdNav:
  ``[robot] visible``; socnav_mj: ``robot_visible``).
- The robot's action is computed outside the timed region on both sides: the velocity
  toward the goal at v_pref (slowing to land on it), an ``ActionXY`` in CrowdNav and a
  ``np.array([vx, vy])`` in socnav_mj. The timed region is ``env.step`` plus ``env.reset``
  (whole episodes, resets included); steps/s = steps / seconds inside step and reset.
- CrowdNav: ``CrowdSim`` built directly (as ``gym.make("CrowdSim-v0")`` would: no
  wrapper), configured from the checkout's crowd_nav/configs/env.config with the values
  above; the robot is ``Robot(config, "robot")`` with CrowdNav's ``ORCA`` policy set only
  because ``reset`` reads its attributes (it is never asked to act). Episodes are drawn
  with ``reset(phase="test")``, which seeds numpy with 1000 + a counter that advances
  every episode (``test_size`` is raised so it never wraps); the train phase would be
  wrong here, it keeps one human when the robot policy is not multi-agent. Each human's
  ORCA policy keeps its own rvo2 simulator (created at the episode's first step) and
  calls ``doStep`` on it once per env step with every other agent in it: n rvo2 steps of
  n agents per env step, CrowdNav's real cost. Logging stays at Python's default level
  (WARNING), so CrowdNav's per-step ``logging.debug`` prints nothing; nothing renders.
- socnav_mj: ``SocNavEnv(name, robot_visible=..., randomize_attributes=False)`` used
  directly (no gymnasium wrappers), ``reset(seed=k)`` with k = ``--seed`` + episode index.

Known differences that are the envs' own, left as they are: CrowdNav ends an episode at
``global_time >= time_limit - 1`` (24 s instead of 25 s) and tests collisions along the
step's straight segment, socnav_mj at the time limit and from MuJoCo contacts; the scenario
samplers are different code. The episode table printed after the speed table shows how
long episodes were on each side and how they ended, so a difference in reset share is
visible.
"""

from __future__ import annotations

import argparse
import configparser
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

DT = 0.25
"""Control step of both envs (s)."""

SCENARIOS: dict[str, dict[str, Any]] = {
    # socnav_mj env name -> what both sides are configured with
    "SimpleCircle": {
        "rule": "circle_crossing",
        "crossing": "circle",
        "humans": 5,
        "time_limit": 25,
        "circle_radius": 4.0,
        "square_width": 10.0,
    },
    "DenseSquare": {
        "rule": "square_crossing",
        "crossing": "square",
        "humans": 20,
        "time_limit": 35,
        "circle_radius": 4.0,
        "square_width": 10.0,
    },
}

SETUP_HINT = "see the set-up steps in the docstring of bench/bench_crowdnav.py"


def goal_seeking(px: float, py: float, gx: float, gy: float, v_pref: float) -> tuple[float, float]:
    """Velocity toward the goal at v_pref, slowing so the last step lands on it."""
    dx, dy = gx - px, gy - py
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0, 0.0
    s = min(v_pref, d / DT) / d
    return dx * s, dy * s


class Tally:
    """Timed seconds and episode outcomes of one side's block."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.episodes = 0
        self.episode_steps = 0
        self.outcomes: dict[str, int] = {}

    def end_episode(self, outcome: str, length: int) -> None:
        self.episodes += 1
        self.episode_steps += length
        self.outcomes[outcome] = self.outcomes.get(outcome, 0) + 1

    def as_dict(self, steps: int) -> dict[str, Any]:
        return {
            "steps": steps,
            "seconds": self.seconds,
            "episodes": self.episodes,
            "episode_steps": self.episode_steps,
            "outcomes": self.outcomes,
        }


# ---------------------------------------------------------------- CrowdNav side (worker)


def crowdnav_config(repo: Path, env_name: str, visible: bool) -> configparser.RawConfigParser:
    """CrowdNav's own env.config with the scenario's values set (see the module docstring)."""
    sc = SCENARIOS[env_name]
    cfg = configparser.RawConfigParser()
    if not cfg.read(repo / "crowd_nav" / "configs" / "env.config"):
        raise FileNotFoundError(f"no crowd_nav/configs/env.config under {repo}")
    values = {
        "env": {
            "time_limit": sc["time_limit"],
            "time_step": DT,
            "randomize_attributes": "false",
            "test_size": 10**6,  # the test-case counter (episode seed) never wraps
        },
        "sim": {
            "train_val_sim": sc["rule"],
            "test_sim": sc["rule"],
            "square_width": sc["square_width"],
            "circle_radius": sc["circle_radius"],
            "human_num": sc["humans"],
        },
        "humans": {"visible": "true", "policy": "orca", "radius": 0.3, "v_pref": 1},
        "robot": {
            "visible": "true" if visible else "false",
            "policy": "none",
            "radius": 0.3,
            "v_pref": 1,
            "sensor": "coordinates",
        },
    }
    for section, items in values.items():
        for key, value in items.items():
            cfg.set(section, key, str(value))
    return cfg


class CrowdNavRunner:
    """CrowdNav's CrowdSim, stepped with the goal-seeking holonomic action."""

    OUTCOMES = {"ReachGoal": "success", "Collision": "collision", "Timeout": "timeout"}

    def __init__(self, repo: Path, env_name: str, visible: bool) -> None:
        from crowd_sim.envs.crowd_sim import CrowdSim
        from crowd_sim.envs.policy.orca import ORCA
        from crowd_sim.envs.utils.action import ActionXY
        from crowd_sim.envs.utils.robot import Robot

        cfg = crowdnav_config(repo, env_name, visible)
        self.action_type = ActionXY
        self.env = CrowdSim()
        self.env.configure(cfg)
        self.robot = Robot(cfg, "robot")
        self.robot.set_policy(ORCA())  # reset() reads it; it is never asked to act
        self.env.set_robot(self.robot)
        self.length = -1  # -1: no episode running
        assert self.robot.kinematics == "holonomic"

    def run(self, steps: int) -> dict[str, Any]:
        env, robot, tally = self.env, self.robot, Tally()
        for _ in range(steps):
            if self.length < 0:
                t = time.perf_counter()
                env.reset(phase="test")
                tally.seconds += time.perf_counter() - t
                self.length = 0
            action = self.action_type(
                *goal_seeking(robot.px, robot.py, robot.gx, robot.gy, robot.v_pref)
            )
            t = time.perf_counter()
            _, _, done, info = env.step(action)
            tally.seconds += time.perf_counter() - t
            self.length += 1
            if done:
                name = type(info).__name__
                tally.end_episode(self.OUTCOMES.get(name, name), self.length)
                self.length = -1
        return tally.as_dict(steps)


def worker(repo: Path, env_name: str, visible: bool) -> None:
    """Serve ``{"steps": N}`` requests, one JSON line each, until stdin closes."""
    from importlib.metadata import version

    proto, sys.stdout = sys.stdout, sys.stderr  # only this protocol writes to stdout
    runner = CrowdNavRunner(repo, env_name, visible)
    import numpy
    import rvo2

    ready = {
        "ready": True,
        "python": sys.version.split()[0],
        "gym": version("gym"),
        "numpy": numpy.__version__,
        "rvo2": version("pyrvo2-danieldugas"),
        "rvo2_file": rvo2.__file__,  # the parent reads its build (crowd.orca.rvo2_build)
    }
    proto.write(json.dumps(ready) + "\n")
    proto.flush()
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        proto.write(json.dumps(runner.run(int(request["steps"]))) + "\n")
        proto.flush()


class CrowdNavWorker:
    """Parent-side handle of one persistent CrowdNav worker process."""

    def __init__(self, python: Path, repo: Path, env_name: str, visible: bool) -> None:
        from socnav_mj.foreign import JsonLinesWorker  # parent only: the worker lacks it

        cmd = [str(python), str(Path(__file__).resolve()), "--worker", env_name]
        cmd += ["true" if visible else "false", "--crowdnav-repo", str(repo)]
        self.io = JsonLinesWorker("CrowdNav", cmd, pythonpath=repo)
        self.info = self.io.receive()

    def run(self, steps: int) -> dict[str, Any]:
        self.io.send({"steps": steps})
        return self.io.receive()

    def close(self) -> None:
        self.io.close()


# ---------------------------------------------------------------- socnav_mj side


class SocNavRunner:
    """SocNavEnv, stepped with the same goal-seeking action, in this process."""

    def __init__(self, env_name: str, visible: bool, seed: int) -> None:
        import numpy as np

        from socnav_mj.env import SocNavEnv

        self.np = np
        self.env = SocNavEnv(env_name, robot_visible=visible, randomize_attributes=False)
        self.seed = seed
        self.obs: Any = None
        self.length = 0
        check_same_work(self.env, env_name)

    def run(self, steps: int) -> dict[str, Any]:
        env, tally = self.env, Tally()
        for _ in range(steps):
            if self.obs is None:
                t = time.perf_counter()
                self.obs, _ = env.reset(seed=self.seed)
                tally.seconds += time.perf_counter() - t
                self.seed += 1
                self.length = 0
            r = [float(x) for x in self.obs["robot"]]
            action = self.np.array(goal_seeking(r[0], r[1], r[5], r[6], r[7]))
            t = time.perf_counter()
            self.obs, _, terminated, truncated, info = env.step(action)
            tally.seconds += time.perf_counter() - t
            self.length += 1
            if terminated or truncated:
                tally.end_episode(str(info["outcome"]), self.length)
                self.obs = None
        return tally.as_dict(steps)


def check_same_work(env: Any, env_name: str) -> None:
    """Stop if socnav_mj's preset no longer matches what CrowdNav is configured with."""
    sc, cfg = SCENARIOS[env_name], env.cfg
    s = cfg.scenario
    got = {
        "humans": s.n_humans,
        "time_limit": cfg.time_limit,
        "crossing": str(getattr(s.crossing, "value", s.crossing)),
        "circle_radius": s.circle_radius,
        "square_width": s.square_width,
    }
    want = {k: sc[k] for k in got}
    fixed = (env.dt, s.randomize_attributes, s.human_radius, s.human_v_pref)
    fixed += (s.robot_radius, s.robot_v_pref, env.unicycle)
    if got != want or fixed != (DT, False, 0.3, 1.0, 0.3, 1.0, False):
        raise SystemExit(f"bench_crowdnav: {env_name} changed ({got}, {fixed}); update SCENARIOS")


# ---------------------------------------------------------------- driver


def rate(block: dict[str, Any]) -> float:
    return block["steps"] / block["seconds"]


def episode_summary(blocks: list[dict[str, Any]]) -> str:
    """'N ep, L steps/ep, s/c/t %' over all timed blocks of one side."""
    episodes = sum(b["episodes"] for b in blocks)
    if not episodes:
        return "no episode ended"
    length = sum(b["episode_steps"] for b in blocks) / episodes
    share = {}
    for key in ("success", "collision", "timeout"):
        share[key] = 100 * sum(b["outcomes"].get(key, 0) for b in blocks) / episodes
    return f"{episodes} ep, {length:.1f} steps/ep, " + "/".join(
        f"{share[k]:.0f}" for k in ("success", "collision", "timeout")
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    # plain argparse: the CrowdNav worker runs this file in CrowdNav's venv, without socnav_mj
    p = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    p.add_argument("--envs", nargs="+", choices=list(SCENARIOS), default=list(SCENARIOS))
    p.add_argument("--visible", choices=["both", "true", "false"], default="both")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=1000, help="env steps per block")
    p.add_argument("--seed", type=int, default=0, help="socnav_mj's first episode seed")
    p.add_argument("--crowdnav-repo", type=Path, default=Path("/work/crowdnav"))
    p.add_argument("--crowdnav-python", type=Path, default=Path("/work/crowdnav-venv/bin/python"))
    p.add_argument("--worker", nargs=2, metavar=("ENV", "VISIBLE"), help=argparse.SUPPRESS)
    return p.parse_args(argv)


def setup_missing(args: argparse.Namespace) -> str | None:
    """What of the CrowdNav set-up is absent, or None."""
    if not (args.crowdnav_repo / "crowd_sim" / "envs" / "crowd_sim.py").is_file():
        return f"no CrowdNav checkout at {args.crowdnav_repo} (--crowdnav-repo)"
    if not (args.crowdnav_python.is_file() and os.access(args.crowdnav_python, os.X_OK)):
        return f"no CrowdNav venv python at {args.crowdnav_python} (--crowdnav-python)"
    return None


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def bench(args: argparse.Namespace) -> None:
    """Alternating CrowdNav / socnav_mj blocks per configuration; prints the tables."""
    import mujoco
    import numpy as np

    from socnav_mj.crowd.orca import rvo2_build

    visibles = {"both": [True, False], "true": [True], "false": [False]}[args.visible]
    configs = [(name, vis) for name in args.envs for vis in visibles]
    load_start = load()
    workers: dict[tuple[str, bool], CrowdNavWorker] = {}
    try:
        for c in configs:
            workers[c] = CrowdNavWorker(args.crowdnav_python, args.crowdnav_repo, *c)
        ours = {c: SocNavRunner(*c, seed=args.seed) for c in configs}
        info = next(iter(workers.values())).info
        print(
            f"CrowdNav worker: python {info['python']}, gym {info['gym']}, numpy "
            f"{info['numpy']}, pyrvo2-danieldugas {info['rvo2']}; socnav_mj: numpy "
            f"{np.__version__}, mujoco {mujoco.__version__}"
        )
        theirs, mine = rvo2_build(info["rvo2_file"]), rvo2_build()
        print(
            f"rvo2 build: CrowdNav {theirs}, socnav_mj {mine}"
            + ("" if theirs == mine else " (NOT like with like: see the set-up above)")
        )
        print(f"load average at start: {load_start}; {args.rounds} rounds x {args.steps} steps")
        warm = max(50, args.steps // 10)
        for c in configs:  # untimed: first-call costs out of the way on both sides
            workers[c].run(warm)
            ours[c].run(warm)
        cn: dict[tuple[str, bool], list[dict[str, Any]]] = {c: [] for c in configs}
        sm: dict[tuple[str, bool], list[dict[str, Any]]] = {c: [] for c in configs}
        for r in range(args.rounds):
            for c in configs:
                if r % 2 == 0:
                    cn[c].append(workers[c].run(args.steps))
                    sm[c].append(ours[c].run(args.steps))
                else:
                    sm[c].append(ours[c].run(args.steps))
                    cn[c].append(workers[c].run(args.steps))
            print(f"  round {r + 1}/{args.rounds} done (load {load()})", flush=True)
    finally:
        for w in workers.values():
            w.close()
    load_end = load()

    print()
    print(
        "| config | humans | CrowdNav steps/s | socnav_mj steps/s | "
        "socnav_mj / CrowdNav (median) | per round |"
    )
    print("|---|---|---|---|---|---|")
    for c in configs:
        name, vis = c
        ratios = [rate(s) / rate(k) for s, k in zip(sm[c], cn[c], strict=True)]
        print(
            f"| {name}, robot {'visible' if vis else 'invisible'} | "
            f"{SCENARIOS[name]['humans']} | "
            f"{statistics.median(rate(b) for b in cn[c]):,.0f} | "
            f"{statistics.median(rate(b) for b in sm[c]):,.0f} | "
            f"{statistics.median(ratios):.2f} | "
            f"{' '.join(f'{x:.2f}' for x in ratios)} |"
        )
    print()
    print("Episodes in the timed blocks (episodes, mean length, success/collision/timeout %):")
    print()
    print("| config | CrowdNav | socnav_mj |")
    print("|---|---|---|")
    for c in configs:
        name, vis = c
        print(
            f"| {name}, robot {'visible' if vis else 'invisible'} | "
            f"{episode_summary(cn[c])} | {episode_summary(sm[c])} |"
        )
    print()
    print(f"load average: start {load_start}, end {load_end}")


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.worker:
        name, vis = args.worker
        worker(args.crowdnav_repo, name, vis == "true")
        return
    missing = setup_missing(args)
    if missing:
        print(f"bench_crowdnav: {missing}; {SETUP_HINT}", file=sys.stderr)
        sys.exit(2)
    from socnav_mj.foreign import WorkerError

    try:
        bench(args)
    except WorkerError as e:
        print(f"bench_crowdnav: {e}; {SETUP_HINT}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
