"""Digests of everything the envs return over many configurations: a speed-up that claims
"bitwise the same episodes" is checked by running this before and after and comparing.

Each configuration runs whole episodes of the single env (seeds 1000 + i, goal-seeking
actions with Gaussian noise from a fixed generator, a unicycle robot random (v, omega))
and hashes every observation, reward, flag and info value, the robot's substep trace,
the standing humans, the agent states and every third episode's ``predict_humans``; three
vector-env configurations hash 150 steps of 6 worlds. Wall clocks are never hashed.

    python bench/episode_digest.py --json before.json      # on the old commit
    python bench/episode_digest.py --json after.json       # on the new one
    python bench/episode_digest.py --compare before.json after.json

Compare digests from one machine only: another CPU may pick other float kernels.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import socnav_mj  # noqa: F401  (registers the ids)
from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv

LIDAR = {"enabled": True, "beams": 32, "noise_std": 0.02, "dropout": 0.1}
SINGLE: list[tuple[str, dict[str, Any]]] = [
    ("SimpleCircle", {}),
    ("SimpleCircle", {"robot_visible": False}),
    ("SimpleCircle", {"randomize_attributes": False}),
    ("DenseSquare", {}),
    ("DenseSquare", {"human_model": "diverse"}),
    ("SimpleSquare", {"human_model": "sf"}),
    ("LargeCircle", {"human_model": "diverse", "robot_visible": False}),
    ("Corridor", {}),
    ("Doorway", {"human_model": "diverse"}),
    ("Room", {}),
    ("SimpleCircle", {"config": {"robot": {"kinematics": "unicycle"}}}),
    ("SimpleCircle", {"config": {"collision_test": "crowdnav"}}),
    (
        "SimpleCircle",
        {"config": {"sensors": {"fov_deg": 180, "range": 3.0, "occlusion": True, "lidar": LIDAR}}},
    ),
    ("SimpleCircle", {"config": {"reward": {"goal_progress": 0.1}}}),
    ("SparseCircle", {"n_max": 12}),
]
VECTOR: list[tuple[str, dict[str, Any]]] = [
    ("SimpleCircle", {}),
    ("DenseSquare", {"human_model": "diverse"}),
    ("Corridor", {}),
]


def feed(h: Any, x: Any) -> None:
    """Hash ``x`` (dicts by sorted key, arrays by dtype and bytes, the rest by repr)."""
    if isinstance(x, dict):
        for k in sorted(x):
            h.update(k.encode())
            feed(h, x[k])
    elif isinstance(x, np.ndarray) and x.dtype == object:
        for v in x.ravel().tolist():
            feed(h, v)
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    elif isinstance(x, (list, tuple)):
        for v in x:
            feed(h, v)
    else:
        h.update(repr(x).encode())


def single_digest(name: str, opts: dict[str, Any], episodes: int) -> str:
    env, rng, h = SocNavEnv(name, **opts), np.random.default_rng(0), hashlib.sha256()
    for ep in range(episodes):
        obs, info = env.reset(seed=1000 + ep)
        feed(h, [obs, info])
        done = False
        while not done:
            r = obs["robot"].astype(float)
            if env.unicycle:
                action = np.array([rng.uniform(0, 1), rng.uniform(-1, 1)])
            else:
                to_goal = r[5:7] - r[0:2]
                dist = float(np.hypot(*to_goal))
                action = to_goal / max(dist, 1e-9) * min(1.0, dist / 0.25)
                action = action + rng.normal(0, 0.3, 2)
            if ep % 3 == 0:
                feed(h, env.predict_humans())
            obs, reward, terminated, truncated, info = env.step(action)
            feed(h, [obs, reward, terminated, truncated, info])
            feed(h, [env.robot_trace(), env.standing_humans(), env.agent_states()])
            done = terminated or truncated
    return h.hexdigest()[:16]


def vector_digest(name: str, opts: dict[str, Any], steps: int, n: int = 6) -> str:
    env = gym.make_vec(
        f"socnav_mj/{name}-v0", num_envs=n, vectorization_mode="vector_entry_point", **opts
    )
    h, rng = hashlib.sha256(), np.random.default_rng(3)
    obs, _ = env.reset(seed=7)
    feed(h, obs)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, (n, 2)))
        public = {k: v for k, v in info.items() if not k.startswith("_") and "wall" not in k}
        feed(h, [obs, reward, terminated, truncated, public])
    return h.hexdigest()[:16]


def digests(episodes: int, steps: int) -> dict[str, str]:
    out = {}
    for name, opts in SINGLE:
        key = f"{name} {json.dumps(opts, sort_keys=True)}"
        out[key] = single_digest(name, opts, episodes)
        print(out[key], key, flush=True)
    for name, opts in VECTOR:
        key = f"vector {name} {json.dumps(opts, sort_keys=True)}"
        out[key] = vector_digest(name, opts, steps)
        print(out[key], key, flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--episodes", type=int, default=12, help="episodes per single config")
    ap.add_argument("--steps", type=int, default=150, help="vector steps per vector config")
    ap.add_argument("--json", type=Path, help="write the digests here")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"),
                    help="compare two digest files instead of running")  # fmt: skip
    args = ap.parse_args(argv)
    if args.compare:
        try:
            a, b = (json.loads(p.read_text()) for p in args.compare)
        except (OSError, ValueError) as e:
            print(f"error: cannot read the digest files: {e}", file=sys.stderr)
            return 2
        differ = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        for k in differ:
            print(f"differs: {k}")
        print(f"{len(set(a) | set(b)) - len(differ)} of {len(set(a) | set(b))} digests equal")
        return 1 if differ else 0
    if args.episodes < 1 or args.steps < 1:
        print("error: --episodes and --steps must be at least 1", file=sys.stderr)
        return 2
    if args.json is not None and not args.json.parent.is_dir():
        print(f"error: no directory for --json {args.json}", file=sys.stderr)
        return 2
    out = digests(args.episodes, args.steps)
    if args.json is not None:
        tmp = args.json.with_suffix(".tmp")
        tmp.write_text(json.dumps(out, indent=1))
        tmp.replace(args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
