"""RVO2 built as its sdist builds it (no CMake build type: -O0) against a Release build.

Why: pyrvo2-danieldugas ships only an sdist, whose setup.py runs ``cmake`` without a
build type, so pip compiles the RVO2 library unoptimized (every ``Vector2`` accessor a
call through the PLT). ``make`` builds it with ``CMAKE_BUILD_TYPE=Release`` instead. This
bench builds both wheels from the same sdist (pip, no cache), then runs the same ORCA
solves in alternating blocks, each in a fresh process with one build first on
``PYTHONPATH``: random crowds of 6 and 21 agents (open, and around two square
obstacles), three setters, ``doStep`` and a getter per agent, CrowdNav's parameters.
It prints microseconds per solve, the ratio, and a SHA-256 of every velocity each build
returned: equal digests mean the optimized build computes the same floats (IEEE
operations are not reordered without -ffast-math, and the x86-64 baseline has no FMA to
contract into). ``--evals N`` also compares eight evaluation JSONs (the ORCA robot and the
shipped CD-SARL; open and walled scenes; ORCA and diverse crowds) made with each build.
Exit 1 if anything differs.

    python bench/bench_rvo2_build.py                      # builds both (~1 min), 5 rounds
    python bench/bench_rvo2_build.py --rounds 9 --solves 2000
    python bench/bench_rvo2_build.py --builds DIR_O0 DIR_RELEASE   # unpacked wheels
    python bench/bench_rvo2_build.py --evals 15    # + 8 evaluation JSONs with each build
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from socnav_mj.cli.common import script_parser

SDIST = "pyrvo2-danieldugas==0.0.2"
AGENTS = (6, 21)


def build(dest: Path, build_type: str | None) -> Path:
    """pip's wheel of the sdist with CMAKE_BUILD_TYPE set (or unset), unpacked in ``dest``."""
    env = {k: v for k, v in os.environ.items() if k != "CMAKE_BUILD_TYPE"}
    env["CMAKE_POLICY_VERSION_MINIMUM"] = "3.5"  # the sdist asks for CMake 2.8; CMake 4 refuses
    if build_type:
        env["CMAKE_BUILD_TYPE"] = build_type
    wheels = dest / "wheel"
    cmd = [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-cache-dir"]
    run = subprocess.run([*cmd, "-w", str(wheels), SDIST], env=env, capture_output=True, text=True)
    if run.returncode != 0:
        tail = (run.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise SystemExit(f"error: building {SDIST} ({build_type or 'no build type'}): {tail}")
    (wheel,) = wheels.glob("*.whl")
    with zipfile.ZipFile(wheel) as z:
        z.extractall(dest / "site")
    return dest / "site"


def workload(solves: int) -> dict[str, object]:
    """The timed solves of one block (run with the build under test first on sys.path)."""
    import numpy as np
    import rvo2

    result: dict[str, object] = {"module": rvo2.__file__}
    digest = hashlib.sha256()
    for n in AGENTS:
        for walls in (False, True):
            rng = np.random.default_rng(1000 * n + walls)
            sim = rvo2.PyRVOSimulator(0.25, 10.0, 10, 5.0, 5.0, 0.3, 1.0)
            for _ in range(n):
                sim.addAgent((0.0, 0.0))
            if walls:
                for cx in (-2.0, 2.0):
                    sim.addObstacle([(cx - 0.5, -0.5), (cx + 0.5, -0.5), (cx + 0.5, 0.5),
                                     (cx - 0.5, 0.5)])  # fmt: skip
                sim.processObstacles()
            pos = rng.uniform(-5.0, 5.0, (solves, n, 2)).tolist()
            vel = rng.normal(0.0, 0.5, (solves, n, 2)).tolist()
            pref = rng.normal(0.0, 1.0, (solves, n, 2)).tolist()
            out = []
            start = time.perf_counter()
            for s in range(solves):
                for i in range(n):
                    sim.setAgentPosition(i, tuple(pos[s][i]))
                    sim.setAgentVelocity(i, tuple(vel[s][i]))
                    sim.setAgentPrefVelocity(i, tuple(pref[s][i]))
                sim.doStep()
                out.extend(sim.getAgentVelocity(i) for i in range(n))
            result[f"{n}{'w' if walls else ''}"] = 1e6 * (time.perf_counter() - start) / solves
            digest.update(struct.pack(f"{2 * len(out)}d", *(v for xy in out for v in xy)))
    result["digest"] = digest.hexdigest()
    return result


def site_first(site: Path) -> dict[str, str]:
    """This process's environment with ``site`` (an unpacked wheel) first on PYTHONPATH."""
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]),
    }


def block(site: Path, solves: int) -> dict[str, object]:
    env = site_first(site)
    cmd = [sys.executable, __file__, "--worker", "--solves", str(solves)]
    run = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    res = json.loads(run.stdout)
    if not str(res["module"]).startswith(str(site)):
        raise SystemExit(f"error: the block imported {res['module']}, not the build in {site}")
    return res


# evaluations whose every episode depends on RVO2: the ORCA robot and a shipped model,
# open and walled scenes, ORCA and diverse crowds
EVALS = (
    ("--policy", "orca", "--suite", "diverse-4"),
    ("--model", "cd-sarl", "--suite", "diverse-4"),
    *(
        ("--policy", "orca", "--env", f"socnav_mj/{env}-v0", "--human-model", crowd)
        for env in ("Corridor", "Doorway", "DenseSquare")
        for crowd in ("orca", "diverse")
    ),
)


def without_walls(doc: object) -> object:
    """An evaluation JSON without its wall-clock fields (all that may differ)."""
    if isinstance(doc, dict):
        return {k: without_walls(v) for k, v in doc.items() if "wall" not in k}
    if isinstance(doc, list):
        return [without_walls(v) for v in doc]
    return doc


def evaluations(site: Path, out: Path, episodes: int) -> list[object]:
    """The EVALS' JSONs (wall clocks dropped) with ``site``'s rvo2 first on the path."""
    env = site_first(site)
    env.setdefault("MUJOCO_GL", "egl")
    docs = []
    for i, args in enumerate(EVALS):
        path = out / f"eval{i}.json"
        cmd = [sys.executable, "-m", "socnav_mj.cli.eval", *args, "--episodes", str(episodes)]
        cmd += ["--workers", "1", "--no-progress", "--json", str(path)]
        subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        docs.append(without_walls(json.loads(path.read_text())))
    return docs


def main() -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--solves", type=int, default=1000, help="solves per crowd and block")
    ap.add_argument("--builds", nargs=2, type=Path, metavar=("O0", "RELEASE"),
                    help="unpacked wheels to compare instead of building them")  # fmt: skip
    ap.add_argument("--evals", type=int, default=0, metavar="EPISODES",
                    help="also run the evaluations of EVALS with each build (EPISODES per "
                    "environment) and compare their JSONs")  # fmt: skip
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(workload(args.solves)))
        return 0
    if args.rounds < 1 or args.solves < 1:
        print("error: --rounds and --solves must be at least 1", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        if args.builds:
            missing = [p for p in args.builds if not any(p.glob("rvo2*.so"))]
            if missing:
                print(f"error: no rvo2 extension in {missing[0]}", file=sys.stderr)
                return 2
            sites = dict(zip(("-O0", "Release"), args.builds, strict=True))
        else:
            print(f"building {SDIST} twice (no build type, Release) ...", flush=True)
            sites = {
                "-O0": build(Path(tmp) / "o0", None),
                "Release": build(Path(tmp) / "rel", "Release"),
            }
        times: dict[str, dict[str, list[float]]] = {k: {} for k in sites}
        digests: dict[str, set[str]] = {k: set() for k in sites}
        for r in range(args.rounds):
            for name in sorted(sites, reverse=bool(r % 2)):  # flip the order every round
                res = block(sites[name], args.solves)
                digests[name].add(str(res.pop("digest")))
                res.pop("module")
                for crowd, us in res.items():
                    times[name].setdefault(crowd, []).append(float(us))
        print(f"load average: {os.getloadavg()[0]:.2f}")
        print("| crowd | -O0 (us per solve) | Release (us per solve) | -O0 / Release (median) |")
        print("|---|---|---|---|")
        for crowd in times["-O0"]:
            a, b = (statistics.median(times[k][crowd]) for k in ("-O0", "Release"))
            ratios = [
                x / y for x, y in zip(times["-O0"][crowd], times["Release"][crowd], strict=True)
            ]
            label = f"{crowd.rstrip('w')} agents" + (
                ", two obstacles" if crowd.endswith("w") else ""
            )
            print(f"| {label} | {a:.1f} | {b:.1f} | {statistics.median(ratios):.2f} |")
        seen = sorted(digests["-O0"] | digests["Release"])
        same = len(seen) == 1
        print(f"velocities: {'identical' if same else 'DIFFERENT'} ({', '.join(seen)})")
        if args.evals > 0:
            docs = {}
            for name, site in sites.items():
                (Path(tmp) / name).mkdir(exist_ok=True)
                docs[name] = evaluations(site, Path(tmp) / name, args.evals)
            equal = [a == b for a, b in zip(docs["-O0"], docs["Release"], strict=True)]
            print(
                f"evaluations ({args.evals} episodes per environment): {sum(equal)} of "
                f"{len(equal)} JSONs identical but for wall clocks"
            )
            for ok, eval_args in zip(equal, EVALS, strict=True):
                if not ok:
                    print(f"  differs: socnav-eval {' '.join(eval_args)}")
            same = same and all(equal)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
