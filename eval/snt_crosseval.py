"""A socnav_mj model (or the study's weights, or ORCA) evaluated in the study's own simulator.

Why: our trained cells collide less on our Diverse-4 than the study's cells did in the
study's simulator (docs/generalization.md). Two explanations compete: our crowd is easier
to cross (the evaluation), or our trainer makes better policies (the training). Running
the *same* policy in both simulators tells them apart: this script plays whole Diverse-4
episodes in the study's ``CrowdSim`` (RAISE-Lab/soc-nav-training, a CrowdNav fork: kinematic
agents, ORCA and Social Force humans, its own seeding-free scenario code) while the robot's
actions come from socnav_mj's planner and network, the same code ``socnav-eval`` runs.

The study's simulator needs gym 0.15.7 and numpy<2, so it runs in a worker subprocess under
its own venv (this same file with ``--worker``; the worker imports the standard library and
the study's ``crowd_sim`` only). Each robot decision is a round trip: the worker sends the
robot's full state, the humans' observable states and their next states from the env's own
``onestep_lookahead`` (CrowdNav's "query env" prediction: the humans react to the robot's
current state, so one lookahead serves all 81 actions, as in CrowdNav's ``MultiHumanRL``);
the parent answers with the planner's velocity. The planner scores actions by SNT's own
collision test (``--planner-test crowdnav``, as CrowdNav's planner, which takes its reward
from the env's lookahead), socnav_mj's ``contact`` rule on request. ``--policy orca`` runs
the study's own ORCA robot inside the worker (CrowdNav's ``ORCA`` policy, safety space 0,
as SNT's test.py); ``--crowdnav-model DIR`` runs a CrowdNav model with the study's own
policy code, the check of this bridge (same episodes, same outcomes).

Set-up, outside the project (once), on top of bench/bench_crowdnav.py's venv:

    mkdir -p /work/snt
    git --git-dir=/work/.mirror/RAISE-Lab+soc-nav-training/repo archive HEAD CrowdNav \\
        | tar -x -C /work/snt                       # commit 8491d9c on 2026-12-17
    /work/crowdnav-venv/bin/pip install torch==2.13.0   # SNT's sf.py imports torch

Usage (from the repository root, with the project's venv):

    python eval/snt_crosseval.py --model cd-sarl --episodes 100 --out snt_cd-sarl.json
    python eval/snt_crosseval.py --model ../shared/reference/snt_sarl_curr_div/rl_model.pth
    python eval/snt_crosseval.py --policy orca --envs LargeCircle DenseSquare

Episodes the study's simulator cannot finish (outcome ``E``: its ``np.seterr(all="raise")``
meets its own Social Force square root of a rounded-negative number) are listed with their
seeds and left out of the rates, which are over the episodes that ended.

Episodes: for episode k of an env, Python's ``random`` and numpy are seeded with
``--seed`` + k before ``reset(phase="test")`` (SNT commented its per-case seeding out, so
its own test runs are not repeatable; seeding from outside changes nothing else). One env
object per environment serves all its episodes, so SNT's Social Force simulator is built
once and reused, as in the study's runs. Nothing of the study's code is patched.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from socnav_mj.cli.common import script_parser

SNT_CONFIGS = {
    # socnav_mj env name -> SNT's test config (crowd_nav/configs/env_multi-test_<code>.config)
    "LargeCircle": "lg-cr",
    "LargeSquare": "lg-sq",
    "DenseCircle": "dn-cr",
    "DenseSquare": "dn-sq",
    "SimpleCircle": "bl-cr",
    "SimpleSquare": "bl-sq",
}
DIVERSE_4 = ("LargeCircle", "LargeSquare", "DenseCircle", "DenseSquare")
OUTCOMES = {"ReachGoal": "S", "Collision": "C", "Timeout": "T"}
SIM_ERROR = "E"
"""Outcome letter of an episode the study's simulator could not finish (its own numpy error)."""
SETUP_HINT = "see the set-up steps in the docstring of eval/snt_crosseval.py"


# ---------------------------------------------------------------- worker (study's venv)


def worker(repo: Path) -> None:
    """Serve ``{"episode": ...}`` requests over stdin/stdout, one JSON line each way."""
    import configparser
    import random

    import numpy as np
    from crowd_sim.envs.crowd_sim import CrowdSim
    from crowd_sim.envs.policy.orca import ORCA
    from crowd_sim.envs.policy.policy import Policy
    from crowd_sim.envs.utils.action import ActionXY
    from crowd_sim.envs.utils.robot import Robot
    from crowd_sim.envs.utils.utils import point_to_segment_dist

    proto, sys.stdout = sys.stdout, sys.stderr  # only the protocol writes to stdout

    def send(message: dict[str, Any]) -> None:
        proto.write(json.dumps(message) + "\n")
        proto.flush()

    def receive() -> dict[str, Any]:
        line = sys.stdin.readline()
        if not line:
            raise SystemExit(0)
        return json.loads(line)

    class RemotePolicy(Policy):
        """The robot's policy: asks the parent for each action."""

        def __init__(self) -> None:
            super().__init__()
            self.name = "remote"
            self.trainable = False
            self.multiagent_training = True
            self.kinematics = "holonomic"

        def configure(self, config: Any) -> None:
            return

        def predict(self, state: Any) -> Any:
            nxt, *_ = self.env.onestep_lookahead(ActionXY(0.0, 0.0))
            s = state.self_state
            send(
                {
                    "ask": {
                        "robot": [s.px, s.py, s.vx, s.vy, s.radius, s.gx, s.gy, s.v_pref, s.theta],
                        "humans": [[h.px, h.py, h.vx, h.vy, h.radius] for h in state.human_states],
                        "next": [[h.px, h.py, h.vx, h.vy, h.radius] for h in nxt],
                    }
                }
            )
            vx, vy = receive()["action"]
            return ActionXY(float(vx), float(vy))

    def crowdnav_policy(name: str, model_dir: str) -> Any:
        import torch
        from crowd_nav.policy.policy_factory import policy_factory

        torch.set_num_threads(1)
        policy = policy_factory[name]()
        cfg = configparser.RawConfigParser()
        cfg.read(Path(model_dir) / "policy.config")
        policy.configure(cfg)
        policy.set_device(torch.device("cpu"))
        policy.get_model().load_state_dict(torch.load(Path(model_dir) / "rl_model.pth"))
        return policy

    def moved_contact(env: Any, robot: Any, action: Any) -> bool:
        """Whether the robot and a human touch during this step as both really move: the
        relative straight-line motion from now to the next states (each human with the
        velocity it is about to take, from the env's own lookahead). CrowdNav's collision
        test instead moves each human with its *previous* velocity."""
        nxt, *_ = env.onestep_lookahead(action)
        rx, ry = robot.compute_position(action, env.time_step)
        for h, n in zip(env.humans, nxt, strict=True):
            d = point_to_segment_dist(h.px - robot.px, h.py - robot.py, n.px - rx, n.py - ry, 0, 0)
            if d - h.radius - robot.radius < 0:
                return True
        return False

    envs: dict[tuple[str, str, str], tuple[Any, Any]] = {}

    def make(code: str, robot_kind: str, humans: str) -> tuple[Any, Any]:
        cfg = configparser.RawConfigParser()
        path = repo / "crowd_nav" / "configs" / f"env_multi-test_{code}.config"
        if not cfg.read(path):
            raise FileNotFoundError(f"no SNT config {path}")
        cfg.set("robot", "policy", "none")  # crowd_sim's own factory has no 'sarl'
        cfg.set("humans", "policy", humans)
        env = CrowdSim()
        env.configure(cfg)
        robot = Robot(cfg, "robot")
        if robot_kind == "orca":
            policy = ORCA()
            policy.safety_space = 0
        elif robot_kind.startswith("crowdnav:"):  # the study's own policy code and weights
            policy = crowdnav_policy(*robot_kind.split(":", 2)[1:])
        else:
            policy = RemotePolicy()
        robot.set_policy(policy)
        env.set_robot(robot)
        policy.set_env(env)
        policy.set_phase("test")
        return env, robot

    send({"ready": True, "numpy": np.__version__, "python": sys.version.split()[0]})
    while True:
        request = receive()["episode"]
        key = (request["config"], request["robot"], request["humans"])
        if key not in envs:
            envs[key] = make(*key)
        env, robot = envs[key]
        random.seed(request["seed"])
        np.random.seed(request["seed"])
        ob = env.reset(phase="test")
        done, steps, info, contacts, error = False, 0, None, [], None
        try:
            while not done:
                action = robot.act(ob)
                contacts.append(moved_contact(env, robot, action))
                ob, _, done, info = env.step(action)
                steps += 1
        except FloatingPointError as exc:
            # crowd_sim sets np.seterr(all="raise"), and its Social Force potential takes
            # the square root of a difference that rounds below zero when an agent moves
            # straight along the line to one within a metre: the study's own runs would
            # stop here too. The episode has no outcome; the next reset starts afresh.
            error = f"{type(exc).__name__}: {exc} (step {steps})"
        name = type(info).__name__
        send(
            {
                "done": {
                    "outcome": SIM_ERROR if error else OUTCOMES.get(name, name),
                    "error": error,
                    "time": env.global_time,
                    "steps": steps,
                    "moved_contact_steps": [k for k, c in enumerate(contacts) if c],
                }
            }
        )


# ---------------------------------------------------------------- parent (project's venv)


class SntWorker:
    """Parent-side handle of the persistent SNT worker process."""

    def __init__(self, python: Path, repo: Path) -> None:
        from socnav_mj.foreign import JsonLinesWorker  # parent only: the worker lacks it

        cmd = [str(python), str(Path(__file__).resolve()), "--worker", "--snt-repo", str(repo)]
        self.io = JsonLinesWorker("SNT", cmd, pythonpath=repo)
        self.info = self.io.receive()

    def episode(self, config: str, robot: str, humans: str, seed: int, act: Any) -> dict[str, Any]:
        """One whole episode; ``act(ask)`` answers each of the robot's decisions."""
        request = {"config": config, "robot": robot, "humans": humans, "seed": seed}
        self.io.send({"episode": request})
        while True:
            reply = self.io.receive()
            if "done" in reply:
                return reply["done"]
            self.io.send({"action": act(reply["ask"])})

    def close(self) -> None:
        self.io.close()


def planner_actor(policy: Any) -> Any:
    """``act(ask)`` for a socnav_mj policy: the worker's states as our observation."""
    import numpy as np

    def act(ask: dict[str, Any]) -> list[float]:
        humans = np.asarray(ask["humans"], dtype=np.float64).reshape(-1, 5)
        nxt = np.asarray(ask["next"], dtype=np.float64).reshape(-1, 5)
        mask = np.ones(len(humans))
        obs = {
            "robot": np.asarray(ask["robot"], dtype=np.float64),
            "humans": humans,
            "humans_mask": mask,
        }
        prediction = {"mask": mask, "positions": nxt[:, 0:2], "velocities": nxt[:, 2:4]}
        return [float(v) for v in policy.act(obs, prediction)]

    return act


def moved_outcome(done: dict[str, Any]) -> str:
    """The episode's end under a contact test of the agents' real motion: C where they
    touched (at the last step or, missed by SNT's test, earlier); X where SNT ended the
    episode with a collision that the real motion does not have (its continuation is
    unknown); otherwise SNT's outcome."""
    if done["outcome"] == SIM_ERROR:
        return SIM_ERROR
    last = done["steps"] - 1
    contact = done["moved_contact_steps"]
    if any(k < last for k in contact) or (done["outcome"] == "C" and last in contact):
        return "C"
    return "X" if done["outcome"] == "C" else done["outcome"]


def summarise(outcomes: str, times: list[float], moved: str | None = None) -> dict[str, Any]:
    """Rates over the episodes that ended (S, C or T); episodes the study's simulator could
    not finish (E) are counted apart, not as any outcome."""
    from socnav_mj.metrics import wilson_interval

    errors = outcomes.count(SIM_ERROR)
    if errors:
        kept = [i for i, o in enumerate(outcomes) if o != SIM_ERROR]
        times = [times[i] for i in kept]
        finished = "".join(outcomes[i] for i in kept)
        moved = None if moved is None else "".join(moved[i] for i in kept)
        return summarise(finished, times, moved) | {
            "simulator_errors": errors,
            "outcomes_with_errors": outcomes,
        }
    n = len(outcomes)
    s, c, t = (outcomes.count(x) for x in "SCT")
    success_times = [tm for o, tm in zip(outcomes, times, strict=True) if o == "S"]
    return {
        "episodes": n,
        "success": s / n,
        "success_ci95": list(wilson_interval(s, n)),
        "collision": c / n,
        "timeout": t / n,
        "time_to_goal": sum(success_times) / len(success_times) if success_times else None,
        "outcomes": outcomes,
    } | ({} if moved is None else moved_summary(outcomes, moved))


def moved_summary(outcomes: str, moved: str) -> dict[str, Any]:
    """How SNT's collisions compare with contacts of the agents' real motion."""
    n, snt_c = len(outcomes), outcomes.count("C")
    spurious = sum(1 for o, m in zip(outcomes, moved, strict=True) if o == "C" and m == "X")
    missed = sum(1 for o, m in zip(outcomes, moved, strict=True) if o != "C" and m == "C")
    return {
        "moved_outcomes": moved,
        "moved_collision": moved.count("C") / n,
        "collisions_without_contact": spurious / snt_c if snt_c else None,
        "contacts_missed": missed / n,
    }


def errors_note(summary: dict[str, Any]) -> str:
    n = summary.get("simulator_errors", 0)
    return f", {n} stopped by the study's simulator's numpy error, not counted" if n else ""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = script_parser(__doc__)
    who = p.add_mutually_exclusive_group()
    who.add_argument("--model", help="a socnav_mj model (name or path) or a CrowdNav .pth")
    who.add_argument("--policy", choices=["orca"], help="the study's own ORCA robot")
    who.add_argument(
        "--crowdnav-model",
        metavar="DIR",
        help="a CrowdNav model dir (policy.config, rl_model.pth) run by the study's own"
        " policy code inside the worker: the check of this script's planner bridge",
    )
    p.add_argument("--crowdnav-policy", default="sarl", choices=["cadrl", "lstm_rl", "sarl"])
    p.add_argument(
        "--planner-test",
        default="crowdnav",
        choices=["crowdnav", "contact"],
        help="the collision test in the planner's lookahead reward: SNT's env's own"
        " (crowdnav, as CrowdNav's planner; default) or socnav_mj's default (contact)",
    )
    p.add_argument("--envs", nargs="+", default=list(DIVERSE_4), metavar="ENV")
    p.add_argument(
        "--humans",
        default="multi",
        choices=["multi", "orca", "sf"],
        help="SNT's [humans] policy: multi (each ORCA or SF at random, the study's Diverse-4)",
    )
    p.add_argument("--episodes", type=int, default=100, help="per environment (default 100)")
    p.add_argument("--seed", type=int, default=1000, help="seed of episode 0 (default 1000)")
    p.add_argument("--out", help="write the summary JSON here")
    p.add_argument("--snt-repo", type=Path, default=Path("/work/snt/CrowdNav"))
    p.add_argument("--snt-python", type=Path, default=Path("/work/crowdnav-venv/bin/python"))
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    return p.parse_args(argv)


def fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker:
        worker(args.snt_repo)
        return 0
    if args.model is None and args.policy is None and args.crowdnav_model is None:
        return fail("name a policy: --model NAME_OR_PATH, --policy orca or --crowdnav-model DIR")
    if args.crowdnav_model is not None:
        missing = [f for f in ("policy.config", "rl_model.pth")
                   if not (Path(args.crowdnav_model) / f).is_file()]  # fmt: skip
        if missing:
            return fail(f"--crowdnav-model {args.crowdnav_model} has no {missing[0]}")
    unknown = [e for e in args.envs if e not in SNT_CONFIGS]
    if unknown:
        known = ", ".join(SNT_CONFIGS)
        return fail(f"unknown env {unknown[0]!r}; SNT has test configs for {known}")
    if args.episodes < 1:
        return fail(f"--episodes must be >= 1, got {args.episodes}")
    if not (args.snt_repo / "crowd_sim").is_dir():
        return fail(f"no SNT checkout at {args.snt_repo} (crowd_sim/ missing); {SETUP_HINT}")
    if not args.snt_python.exists():
        return fail(f"no Python for SNT at {args.snt_python}; {SETUP_HINT}")
    from socnav_mj.errors import SocNavError
    from socnav_mj.files import check_writable_file
    from socnav_mj.foreign import WorkerError

    if args.out:
        try:
            check_writable_file(args.out, "--out")
        except SocNavError as exc:
            return fail(str(exc))

    act, label = None, "orca (SNT's)"
    if args.model is not None:
        from socnav_mj.policies.factory import policy_factory

        try:
            policy = policy_factory(None, args.model)()
        except SocNavError as exc:
            return fail(str(exc))
        policy.set_collision_test(args.planner_test)  # SNT's env scores by its own rule
        act, label = planner_actor(policy), policy.name
    robot = "orca" if act is None else "remote"
    if args.crowdnav_model is not None:
        model_dir = Path(args.crowdnav_model).resolve()
        robot = f"crowdnav:{args.crowdnav_policy}:{model_dir}"
        label = f"{args.crowdnav_policy} (SNT's code) {model_dir.name}"

    try:
        snt = SntWorker(args.snt_python, args.snt_repo)
    except WorkerError as exc:
        return fail(f"{exc}; {SETUP_HINT}")
    results: dict[str, Any] = {}
    started = time.perf_counter()
    try:
        for env_name in args.envs:
            outcomes, moved, times, errors = "", "", [], []
            for k in range(args.episodes):
                done = snt.episode(SNT_CONFIGS[env_name], robot, args.humans, args.seed + k, act)
                outcomes += done["outcome"]
                moved += moved_outcome(done)
                times.append(done["time"])
                if done.get("error"):
                    errors.append({"seed": args.seed + k, "error": done["error"]})
            results[env_name] = r = summarise(outcomes, times, moved)
            if errors:
                r["simulator_error_episodes"] = errors
            spurious = r["collisions_without_contact"]
            print(
                f"{env_name:13s} success {r['success']:.2f} collision {r['collision']:.2f}"
                f" timeout {r['timeout']:.2f} | collisions without contact"
                f" {'-' if spurious is None else f'{spurious:.2f}'}, contacts missed"
                f" {r['contacts_missed']:.2f}  ({args.episodes} episodes"
                f"{errors_note(r)},"
                f" {time.perf_counter() - started:.0f} s)",
                flush=True,
            )
    except WorkerError as exc:
        return fail(str(exc))
    finally:
        snt.close()
    mean = {
        k: sum(results[e][k] for e in args.envs) / len(args.envs)
        for k in ("success", "collision", "timeout", "moved_collision", "contacts_missed")
    }
    print(f"{'mean':13s} success {mean['success']:.2f} collision {mean['collision']:.2f}"
          f" timeout {mean['timeout']:.2f}")  # fmt: skip
    if args.out:
        from socnav_mj.files import write_json_atomic

        summary = {
            "simulator": "SNT CrowdSim (RAISE-Lab/soc-nav-training), kinematic",
            "snt_repo": str(args.snt_repo),
            "policy": label,
            "model": args.model,
            "seed": args.seed,
            "episodes_per_env": args.episodes,
            "humans": args.humans,
            "planner_test": args.planner_test if args.model is not None else None,
            "envs": results,
            "mean": mean,
            "wall_s": round(time.perf_counter() - started, 1),
        }
        write_json_atomic(Path(args.out), summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
