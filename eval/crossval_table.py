"""The cross-simulator table of docs/generalization.md (H9), from the committed JSONs.

Each cell's shipped model on our Diverse-4 (its ``eval_diverse-4.json``: 200 episodes per
environment) beside the same model in the study's own simulator
(``docs/results/retrain2/snt/<cell>.json``, written by ``eval/snt_crosseval.py``: 100
episodes per environment, CrowdNav's planner rule) and the study's Table 2 row. The success
gap to the study splits into a simulator part (the same model here and there) and a model
part (our model and the study's, both in the study's simulator). Run from the repository
root:

    python eval/crossval_table.py          # prints the markdown table
    python eval/crossval_table.py --models docs/results/retrain --snt docs/results/retrain/snt

(the second: models kept elsewhere, here the first retrain's, with their own
cross-evaluations; the two reference rows always come from docs/results/crossval/snt).

tests/test_results_page.py checks that docs/generalization.md shows this output.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from socnav_mj.cli.common import script_parser
from socnav_mj.policies.checkpoint import shipped_models_dir
from socnav_mj.study import STUDY_TABLE2, PolicyKind, Regime, model_label

ROOT = Path(__file__).resolve().parents[1]
SNT_DIR = ROOT / "docs" / "results" / "crossval" / "snt"  # the two reference policies
CELLS_SNT_DIR = ROOT / "docs" / "results" / "retrain2" / "snt"  # the shipped models' runs
RATES = ("success", "collision", "timeout")


def rates(doc: dict, key: str) -> tuple[float, float, float]:
    return tuple(float(doc[key][r]) for r in RATES)


def fmt(values: tuple[float, ...]) -> str:
    return " / ".join(f"{v:.2f}" for v in values)


def rows(models: Path | None = None, snt_dir: Path = CELLS_SNT_DIR) -> list[str]:
    """One row per cell that has a cross-evaluation in ``snt_dir``; its model (and our
    Diverse-4 summary) in ``models`` (default: the shipped ones)."""
    models = shipped_models_dir() if models is None else models
    out = [
        "| cell | ours, our simulator | ours, study's simulator | study (Table 2) "
        "| success gap | of it: simulator | of it: model |",
        "|---|---|---|---|---|---|---|",
    ]
    found = 0
    for regime in Regime:
        for policy in PolicyKind:
            cell = model_label(regime, policy)
            snt_path = snt_dir / f"{cell.lower()}.json"
            if not snt_path.exists():
                continue
            found += 1
            here = rates(json.loads((models / cell.lower() / "eval_diverse-4.json")
                                    .read_text()), "aggregate")  # fmt: skip
            there = rates(json.loads(snt_path.read_text()), "mean")
            study = STUDY_TABLE2[(regime, policy)][:3]
            gap, sim, model = here[0] - study[0], here[0] - there[0], there[0] - study[0]
            out.append(
                f"| {cell} | {fmt(here)} | {fmt(there)} | {fmt(study)} "
                f"| {gap:+.2f} | {sim:+.2f} | {model:+.2f} |"
            )
    if not found:
        print(f"error: no cross-simulator results in {snt_dir}", file=sys.stderr)
        raise SystemExit(2)
    return out


def references() -> list[str]:
    """The two policies the study's simulator is checked with."""
    out = ["| policy | study's simulator | study (Table 2) |", "|---|---|---|"]
    for name, label, study in (
        ("orca", "ORCA robot (SNT's own ORCA policy)", (0.36, 0.64, 0.00)),
        ("study_cd-sarl", "the study's CD-SARL weights", STUDY_TABLE2[
            (Regime.CURRICULUM_DIVERSE, PolicyKind.SARL)][:3]),
    ):  # fmt: skip
        doc = json.loads((SNT_DIR / f"{name}.json").read_text())
        n = doc["episodes_per_env"]
        out.append(f"| {label} | {fmt(rates(doc, 'mean'))} ({n} per env) | {fmt(study)} |")
    return out


def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("--models", type=Path, help="model directories (default: the shipped ones)")
    p.add_argument(
        "--snt", type=Path, default=CELLS_SNT_DIR, help="snt_crosseval.py JSONs per cell"
    )
    args = p.parse_args(argv)
    for path in (args.models, args.snt):
        if path is not None and not path.is_dir():
            print(f"error: {path} is not a directory", file=sys.stderr)
            return 2
    print("\n".join(references()))
    print()
    print("\n".join(rows(args.models, args.snt)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
