"""Wall clock of the 12-model sweep from what its models recorded (issue 6: <= 8 h).

    python bench/sweep_wall_clock.py [--models models] [--workers 2]
                                     [--replace c-sarl=runs/clean/c-sarl-s0 ...]

A sweep that spans sittings has no single stopwatch, so this sums what each model
measured: training = the phases of its timing.json (summed over resumes), evaluation =
the wall_s of its evaluation summaries (one core each, as the sweep ran them). Then it
replays the sweep's schedule (its trial order, SARL first, ``--workers`` at a time, each
trial training then evaluating) with those durations and prints the makespan.
``--replace CELL=RUN`` takes a model's training time from another run directory (a clean
re-run of the same trial) instead.
"""

import argparse
import heapq
import json
import os
from pathlib import Path

from socnav_mj import sweep
from socnav_mj.policies.checkpoint import shipped_models_dir
from socnav_mj.sweep import REGIMES


def evaluation_seconds(model: Path) -> float:
    return sum(json.loads(p.read_text())["wall_s"] for p in sorted(model.glob("eval_*.json")))


def makespan(durations: list[float], workers: int) -> float:
    """Finish time of a pool that hands each job, in order, to the first free worker."""
    free = [0.0] * workers
    for d in durations:
        heapq.heappush(free, heapq.heappop(free) + d)
    return max(free)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", type=Path, default=shipped_models_dir())
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--replace", nargs="+", default=[], metavar="CELL=RUN")
    args = ap.parse_args()
    if any("=" not in item for item in args.replace):
        raise SystemExit("error: --replace takes CELL=RUN, e.g. c-sarl=runs/clean/c-sarl-s0")
    replaced = dict(item.split("=", 1) for item in args.replace)
    order = sweep.trials(list(sweep.POLICIES), list(REGIMES), [0])
    unknown = set(replaced) - {t.cell for t in order}
    if unknown:
        raise SystemExit(f"error: --replace: no sweep cell {', '.join(sorted(unknown))}")
    runs = {t.cell: Path(replaced.get(t.cell, args.models / t.cell)) for t in order}
    missing = [str(run) for run in runs.values() if not (run / "timing.json").exists()]
    if missing:
        raise SystemExit(f"error: no timing.json in {', '.join(missing)}")
    print("| model | training (min) | evaluation (min) | source of the training time |")
    print("|---|---|---|---|")
    jobs, train_total, eval_total = [], 0.0, 0.0
    for t in order:
        run = runs[t.cell]
        tr, ev = sweep.train_seconds(run), evaluation_seconds(args.models / t.cell)
        jobs.append(tr + ev)
        train_total, eval_total = train_total + tr, eval_total + ev
        print(f"| {t.label} | {tr / 60:.0f} | {ev / 60:.1f} | {os.path.relpath(run)} |")
    span = makespan(jobs, args.workers)
    print(
        f"\ntraining {train_total / 3600:.2f} h + evaluation {eval_total / 3600:.2f} h of "
        f"one-core work; the sweep's schedule on {args.workers} workers: {span / 3600:.2f} h "
        f"(target <= 8 h: {'met' if span <= 8 * 3600 else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
