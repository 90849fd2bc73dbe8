"""RL-phase wall clock of socnav-train, sequential loop vs overlapped sampling, side by side.

Runs ``socnav-train --policy sarl`` twice on a shortened schedule (same seed, same
imitation), once as CrowdNav's alternating loop and once with
``train.overlap_sampling=true`` (episodes explored in a second process while SGD runs),
and prints each run's RL wall time and its split from ``timing.json``. Needs both cores
free to show the overlap.

    python bench/bench_training.py [--episodes 300] [--il-episodes 200]
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from socnav_mj.cli.common import script_parser


def run(out: Path, episodes: int, il_episodes: int, overlap: bool) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "socnav_mj.cli.train", "--policy", "sarl", "--out", str(out)]
    cmd += ["--episodes", str(episodes), "--il-episodes", str(il_episodes), "--no-progress"]
    cmd += ["--set", f"train.val_interval={episodes}", "--set", "train.val_episodes=20"]
    cmd += ["--set", f"train.overlap_sampling={'true' if overlap else 'false'}"]
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t, json.loads((out / "timing.json").read_text())


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--il-episodes", type=int, default=200)
    args = p.parse_args()
    print("| loop | RL episodes | RL wall (s) | sampling / waiting (s) | SGD (s) | s per episode |")
    print("|---|---|---|---|---|---|")
    rl = {}
    with tempfile.TemporaryDirectory() as tmp:
        for overlap in (False, True):
            _, t = run(Path(tmp) / str(overlap), args.episodes, args.il_episodes, overlap)
            rl[overlap] = t["rl_sampling"] + t["rl_sgd"]
            name = "overlapped sampling" if overlap else "sequential (CrowdNav)"
            print(
                f"| {name} | {args.episodes} | {rl[overlap]:.1f} | {t['rl_sampling']:.1f} | "
                f"{t['rl_sgd']:.1f} | {rl[overlap] / args.episodes:.3f} |",
                flush=True,
            )
    print(f"\nRL phase speed-up of the overlap: {rl[False] / rl[True]:.2f}x")


if __name__ == "__main__":
    main()
