"""Copy the small, durable record of training runs into the repository.

Run directories (runs/) do not outlive a session; their logs are the evidence behind
docs/generalization.md. For each run this keeps config.json, probe.csv and val.csv, and
writes outcomes.csv: the share of training episodes ending in success, collision and
timeout per window of RL episodes (the raw train.csv is large and mostly noise).

    python train/keep_run_evidence.py runs/e1 runs/v6 --out docs/results/generalization
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

from socnav_mj.cli.common import script_parser

OUTCOMES = ("success", "collision", "timeout")


def outcome_windows(train_csv: Path, window: int) -> list[dict]:
    """Per ``window`` RL episodes: first episode and the share of each outcome."""
    rows = [r for r in csv.DictReader(train_csv.open()) if r["stage"] != "imitation"]
    out = []
    for lo in range(0, len(rows), window):
        chunk = rows[lo : lo + window]
        shares = {o: sum(r["outcome"] == o for r in chunk) / len(chunk) for o in OUTCOMES}
        out.append({"first_episode": int(chunk[0]["episode"]), "episodes": len(chunk), **shares})
    return out


def keep(run: Path, dest: Path, window: int) -> Path:
    if not (run / "config.json").is_file():
        raise SystemExit(f"error: {run} is not a run directory (no config.json)")
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("config.json", "probe.csv", "val.csv"):
        if (run / name).is_file():
            shutil.copyfile(run / name, dest / name)
    if (run / "train.csv").is_file():
        rows = outcome_windows(run / "train.csv", window)
        if rows:
            with (dest / "outcomes.csv").open("w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
                w.writeheader()
                w.writerows(rows)
    return dest


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--window", type=int, default=250, help="RL episodes per outcome row")
    args = p.parse_args()
    for run in args.runs:
        print(f"kept {keep(run, args.out / run.name, args.window)}")


if __name__ == "__main__":
    main()
