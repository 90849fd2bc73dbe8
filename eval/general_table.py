"""The beyond-Diverse-4 table: each cell on the sparse and far suites, from committed JSONs.

Diverse-4 is the study's test; the models are also checked where no one tuned them:
``sparse`` (12 m goals among few humans) and ``far`` (18 m goals among 25-40 humans).
Each ``<cell>_<suite>.json`` is ``socnav-eval --model ... --suite sparse|far --episodes
100 --json ... --outcomes-only``; the table puts each beside the cell's
Diverse-4 row (its ``eval_diverse-4.json``). Run from the repository root:

    python eval/general_table.py --models docs/results/retrain2 \\
        --general docs/results/retrain2/general
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from socnav_mj.cli.common import script_parser
from socnav_mj.study import PolicyKind, Regime, model_label

SUITES = ("sparse", "far")
RATES = ("success", "collision", "timeout")


def fmt(aggregate: dict) -> str:
    return " / ".join(f"{float(aggregate[r]):.2f}" for r in RATES)


def rows(models: Path, general: Path) -> list[str]:
    """One row per cell with at least one suite in ``general`` (S / C / T: each suite's
    ``aggregate``, its environments' mean, as socnav-eval writes it)."""
    out = [
        "| cell | Diverse-4 | sparse | far | far: worst env (success) |",
        "|---|---|---|---|---|",
    ]
    for regime in Regime:
        for policy in PolicyKind:
            cell = model_label(regime, policy).lower()
            docs = {s: general / f"{cell}_{s}.json" for s in SUITES}
            if not any(p.exists() for p in docs.values()):
                continue
            cols = []
            for path in (models / cell / "eval_diverse-4.json", *docs.values()):
                cols.append(fmt(json.loads(path.read_text())["aggregate"]) if path.exists() else "")
            worst = ""
            if docs["far"].exists():
                envs = json.loads(docs["far"].read_text())["envs"]
                name, env = min(envs.items(), key=lambda kv: kv[1]["success"])
                worst = f"{name.split('/')[0]} {env['success']:.2f}"
            out.append(f"| {model_label(regime, policy)} | {' | '.join(cols)} | {worst} |")
    return out


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--models", type=Path, required=True, help="model directories")
    p.add_argument("--general", type=Path, required=True, help="<cell>_<suite>.json files")
    args = p.parse_args(argv)
    for path in (args.models, args.general):
        if not path.is_dir():
            print(f"error: {path} is not a directory", file=sys.stderr)
            return 2
    table = rows(args.models, args.general)
    if len(table) == 2:
        print(f"error: no <cell>_sparse.json or <cell>_far.json in {args.general}", file=sys.stderr)
        return 2
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
