"""The retrain table of docs/generalization.md: each cell now against before and the study.

Each cell's Diverse-4 rates (S / C / T, CrowdNav's planner) from the ``eval_diverse-4.json``
of its model folders in ``--models`` (the shipped ones by default) beside those in
``--before`` (the first retrain's, kept in docs/results/retrain) and the study's Table 2
row. A cell with further seeds (``<cell>-s<seed>``) is the mean over its seeds, as Table 2
is. The success gap to the study splits exactly into the study's collisions minus ours and
the study's timeouts minus ours (the three rates sum to 1). Run from the repository root:

    python eval/retrain_table.py
    python eval/retrain_table.py --models docs/results/retrain2 --before docs/results/retrain

tests/test_results_page.py checks that docs/generalization.md shows this output.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from socnav_mj.cli.common import script_parser
from socnav_mj.policies.checkpoint import shipped_models_dir
from socnav_mj.study import STUDY_TABLE2, PolicyKind, Regime, model_label

ROOT = Path(__file__).resolve().parents[1]
BEFORE_DIR = ROOT / "docs" / "results" / "retrain"
RATES = ("success", "collision", "timeout")


def cell_rates(models: Path, cell: str) -> tuple[tuple[float, float, float], int] | None:
    """The mean Diverse-4 rates over the cell's seed folders and how many there are."""
    folders = [
        p
        for p in sorted(models.iterdir())
        if p.is_dir() and re.fullmatch(rf"{re.escape(cell)}(-s\d+)?", p.name)
        and (p / "eval_diverse-4.json").is_file()
    ]  # fmt: skip
    if not folders:
        return None
    docs = [json.loads((p / "eval_diverse-4.json").read_text())["aggregate"] for p in folders]
    mean = tuple(sum(float(d[r]) for d in docs) / len(docs) for r in RATES)
    return mean, len(docs)


def fmt(values: tuple[float, ...]) -> str:
    return " / ".join(f"{v:.2f}" for v in values)


def rows(models: Path | None = None, before: Path = BEFORE_DIR) -> list[str]:
    """One row per cell found in ``models``; "before" is left empty where it has none."""
    models = shipped_models_dir() if models is None else models
    out = [
        "| cell | seeds | now S / C / T | before S / C / T | study S / C / T "
        "| success, now − study | of it: collisions | of it: timeouts |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for regime in Regime:
        for policy in PolicyKind:
            cell = model_label(regime, policy)
            now = cell_rates(models, cell.lower())
            if now is None:
                continue
            (s, c, t), seeds = now
            then = cell_rates(before, cell.lower()) if before.is_dir() else None
            study = STUDY_TABLE2[(regime, policy)][:3]
            out.append(
                f"| {cell} | {seeds} | {fmt((s, c, t))} | {fmt(then[0]) if then else ''} "
                f"| {fmt(study)} | {s - study[0]:+.2f} | {study[1] - c:+.2f} "
                f"| {study[2] - t:+.2f} |"
            )
    if len(out) == 2:
        print(f"error: no Diverse-4 summaries in {models}", file=sys.stderr)
        raise SystemExit(2)
    return out


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--models", type=Path, help="model directories (default: the shipped ones)")
    p.add_argument("--before", type=Path, default=BEFORE_DIR, help="the models to compare with")
    args = p.parse_args(argv)
    for path in (args.models, args.before):
        if path is not None and not path.is_dir():
            print(f"error: {path} is not a directory", file=sys.stderr)
            return 2
    print("\n".join(rows(args.models, args.before)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
