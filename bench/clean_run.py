"""A clean re-run of shipped cells: the same bits, and how long each took (issue 14).

    python bench/clean_run.py EXPORTED [--models models]

EXPORTED is ``socnav-sweep --out OUT --export EXPORTED`` of a sweep that trained shipped
cells again (e.g. docs/results/clean). For each cell folder in it, the script prints
whether the re-run is the shipped model: bitwise equal weights (when ``model.pt`` was
kept), equal ``val.csv`` and ``probe.csv`` where both have them, the same ``config.json``
and the same outcome letters in every evaluation summary; where a cell differs and both
trainings recorded ``machines.json``, what differed between their machines. It also prints
the two trainings' minutes (``sweep.train_seconds``) and RL SGD per minibatch, and the
re-run's evaluation minutes, and, where EXPORTED holds the re-run's ``sittings.csv``, its
measured wall clock (the sittings' union, ``sweep.sittings_wall_s``). It exits 1 when a
cell differs.

Two ``config.json`` are the same run when they agree once the train options one of them
predates are filled in with the behaviour before those options existed (as a resume reads
an old run directory: ``TrainConfig``'s defaults, or ``training.ADDED_LATER`` where the
default changed the behaviour). Such keys are listed after "yes", with their values; any
other difference is "NO: config.json (train.KEY, ...)".
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from socnav_mj import sweep
from socnav_mj.cli.common import script_parser
from socnav_mj.policies.checkpoint import shipped_models_dir

SAME_FILES = ("val.csv", "probe.csv")


def same_weights(a: Path, b: Path) -> bool:
    import torch

    x = torch.load(a, map_location="cpu", weights_only=True)["state_dict"]
    y = torch.load(b, map_location="cpu", weights_only=True)["state_dict"]
    return x.keys() == y.keys() and all(torch.equal(x[k], y[k]) for k in x)


def with_later_options(train: dict) -> dict:
    """A config.json's train options with those it predates filled in as they behaved."""
    from socnav_mj.config import to_dict
    from socnav_mj.files import finite_or_null
    from socnav_mj.learning.run_config import TrainConfig
    from socnav_mj.learning.training import ADDED_LATER

    defaults = json.loads(json.dumps(finite_or_null(to_dict(TrainConfig()))))  # as saved
    return {**defaults, **ADDED_LATER, **train}


def config_differences(a: Path, b: Path) -> tuple[list[str], list[str]]:
    """(keys that change the run, keys only one side lists at the behaviour before them)
    between two config.json; ``train.KEY`` for train options."""
    x, y = json.loads(a.read_text()), json.loads(b.read_text())
    if x == y:
        return [], []
    top = sorted(k for k in (x.keys() | y.keys()) - {"train"} if x.get(k) != y.get(k))
    tx, ty = x.get("train", {}), y.get("train", {})
    fx, fy = with_later_options(tx), with_later_options(ty)
    keys = sorted(tx.keys() | ty.keys())
    real = top + [f"train.{k}" for k in keys if fx.get(k) != fy.get(k)]
    noop = [
        f"train.{k}={json.dumps(fx[k])}"
        for k in keys
        if fx.get(k) == fy.get(k) and (k in tx) != (k in ty)
    ]
    return real, noop


def differences(rerun: Path, shipped: Path, notes: list[str] | None = None) -> list[str]:
    """What differs between a re-run cell and the shipped one (empty: the same model).
    ``notes`` collects config.json keys that only one side lists, at the behaviour the
    other ran with (no difference)."""
    out = []
    if (rerun / "model.pt").exists() and not same_weights(rerun / "model.pt", shipped / "model.pt"):
        out.append("weights")
    for name in SAME_FILES:
        a, b = rerun / name, shipped / name
        if a.exists() and b.exists() and a.read_bytes() != b.read_bytes():
            out.append(name)
    a, b = rerun / "config.json", shipped / "config.json"
    if a.exists() and b.exists():
        real, noop = config_differences(a, b)
        if real:
            out.append(f"config.json ({', '.join(real)})")
        if notes is not None:
            notes.extend(noop)
    summaries = sorted(rerun.glob("eval_*.json"))
    if not summaries:
        out.append("no evaluation summaries")
    for path in summaries:
        ref = shipped / path.name
        if not ref.exists():
            out.append(f"{path.name} (not shipped)")
            continue
        ours, theirs = json.loads(path.read_text()), json.loads(ref.read_text())
        if ours.get("outcomes") != theirs.get("outcomes"):
            out.append(f"{path.name} outcomes")
    return out


def machine_differences(rerun: Path, shipped: Path) -> list[str]:
    """What differs between the machines of the two trainings' first starts (the CPU picks
    torch's and MKL's float kernels, so another CPU trains other bits): the fields of
    ``machines.json``, empty where either cell predates that record."""
    a, b = rerun / "machines.json", shipped / "machines.json"
    if not (a.exists() and b.exists()):
        return []
    x, y = json.loads(a.read_text())[0], json.loads(b.read_text())[0]
    fields = ("cpu", "torch_cpu_capability", "numpy_simd", "kernel_env", "versions")
    return [f for f in fields if x.get(f) != y.get(f)]


def eval_minutes(run: Path) -> float:
    return sum(json.loads(p.read_text())["wall_s"] for p in run.glob("eval_*.json")) / 60


def sgd_ms(run: Path) -> float:
    t = json.loads((run / "timing.json").read_text())
    cfg = json.loads((run / "config.json").read_text())["train"]
    return 1e3 * t["rl_sgd"] / (cfg["rl_episodes"] * cfg["train_batches"])


def main() -> int:
    ap = script_parser(__doc__)
    ap.add_argument("exported", type=Path)
    ap.add_argument("--models", type=Path, default=shipped_models_dir())
    args = ap.parse_args()
    cells = sorted(p for p in args.exported.iterdir() if (p / "timing.json").exists())
    if not cells:
        print(f"error: no cell folder with a timing.json in {args.exported}", file=sys.stderr)
        return 2
    print(
        "| cell | same as shipped | re-run training (min) | shipped training (min) | "
        "RL SGD per minibatch, re-run / shipped (ms) | re-run evaluation (min) |"
    )
    print("|---|---|---|---|---|---|")
    bad = 0
    for run in cells:
        shipped = args.models / run.name
        if not (shipped / "timing.json").exists():
            print(f"error: {run.name} is not a shipped cell in {args.models}", file=sys.stderr)
            return 2
        notes: list[str] = []
        diff = differences(run, shipped, notes)
        bad += bool(diff)
        why = machine_differences(run, shipped) if diff else []
        same = "yes" if not diff else "NO: " + ", ".join(diff)
        if notes and not diff:
            same += f" (config.json also lists {', '.join(notes)}: the shipped run's behaviour)"
        same += f" (trained on another machine: {', '.join(why)})" if why else ""
        print(
            f"| {run.name} | {same} | "
            f"{sweep.train_seconds(run) / 60:.1f} | {sweep.train_seconds(shipped) / 60:.1f} | "
            f"{sgd_ms(run):.2f} / {sgd_ms(shipped):.2f} | {eval_minutes(run):.1f} |"
        )
    if (args.exported / "sittings.csv").exists():
        wall = sweep.sittings_wall_s(args.exported) / 60
        print(f"\nmeasured wall clock of the re-run (union of its sittings): {wall:.1f} min")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
