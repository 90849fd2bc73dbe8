"""Wall clock of the 12-model sweep from what its models recorded (issue 14: <= 8 h).

    python bench/sweep_wall_clock.py [--models models] [--workers 2]
                                     [--replace c-sarl=runs/clean/c-sarl-s0 ...]

A sweep that spans sittings has no single stopwatch, so this sums what each model
measured: training = the phases of its timing.json (summed over resumes), evaluation =
the wall_s of its evaluation summaries (one core each, as the sweep ran them). Then it
replays the sweep's scheduler (socnav_mj.cli.sweep.run_local: trials in order, SARL first,
``--workers`` at a time, a free worker taking the first waiting trial that can start; a
fork (fork.json: C and CD start from BL's checkpoint at episode 5,000) once its donor has
trained as long as the fork inherited) with those durations and prints the makespan.
``--replace CELL=RUN`` takes a model's training time from another run directory (a clean
re-run of the same trial) instead. The measured total of the sweep as it ran is the union
of its sittings (OUT/sittings.csv, socnav_mj.sweep.sittings_wall_s).
"""

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

from socnav_mj import sweep
from socnav_mj.cli.common import script_parser
from socnav_mj.policies.checkpoint import shipped_models_dir
from socnav_mj.sweep import REGIMES


def fork_of(run: Path) -> tuple[str, float] | None:
    """(donor cell, seconds inherited) of a forked run, from its fork.json."""
    try:
        doc = json.loads((run / "fork.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return re.sub(r"-s\d+$", "", doc["donor"]), float(doc["inherited_s"])


def evaluation_seconds(model: Path) -> float:
    return sum(json.loads(p.read_text())["wall_s"] for p in sorted(model.glob("eval_*.json")))


@dataclass(frozen=True)
class Job:
    name: str
    seconds: float  # what it runs itself: training (less what a fork inherited) + evaluation
    donor: str | None = None  # a fork starts once its donor has run ``after`` seconds
    after: float = 0.0


def replay(jobs: list[Job], workers: int) -> dict[str, tuple[float, float]]:
    """(start, end) of each job under the sweep's scheduler: whenever a worker is free it
    takes the first waiting job that can start (a fork once its donor has run ``after``
    seconds; a fork whose donor is not among the jobs starts at once)."""
    names = {j.name for j in jobs}
    start: dict[str, float] = {}
    end: dict[str, float] = {}
    waiting, running, now = list(jobs), [], 0.0

    def ready_at(j: Job) -> float | None:
        if j.donor is None or j.donor not in names:
            return 0.0
        return start[j.donor] + j.after if j.donor in start else None

    while waiting or running:
        while len(running) < workers:
            job = next((j for j in waiting if (t := ready_at(j)) is not None and t <= now), None)
            if job is None:
                break
            waiting.remove(job)
            start[job.name] = now
            end[job.name] = now + job.seconds
            running.append(job.name)
        later = [end[n] for n in running]
        later += [t for j in waiting if (t := ready_at(j)) is not None and t > now]
        if not later:  # cannot happen: a waiting donor can always start
            raise RuntimeError(f"no job can start: {[j.name for j in waiting]}")
        now = min(later)
        running = [n for n in running if end[n] > now]
    return {n: (start[n], end[n]) for n in start}


def makespan(durations: list[float], workers: int) -> float:
    """Finish time of a pool that hands each job, in order, to the first free worker."""
    jobs = [Job(str(i), d) for i, d in enumerate(durations)]
    return max(e for _, e in replay(jobs, workers).values())


def main() -> None:
    ap = script_parser(__doc__)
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
    print("| model | training (min) | of it inherited (min) | evaluation (min) | source |")
    print("|---|---|---|---|---|")
    jobs, train_total, eval_total = [], 0.0, 0.0
    for t in order:
        run = runs[t.cell]
        tr, ev = sweep.train_seconds(run), evaluation_seconds(args.models / t.cell)
        fork = fork_of(run)
        inherited = fork[1] if fork else 0.0
        donor = fork[0] if fork else None
        jobs.append(Job(t.cell, tr - inherited + ev, donor, inherited))
        train_total, eval_total = train_total + tr - inherited, eval_total + ev
        print(
            f"| {t.label} | {tr / 60:.0f} | {inherited / 60:.0f} | {ev / 60:.1f} | "
            f"{os.path.relpath(run)} |"
        )
    span = max(e for _, e in replay(jobs, args.workers).values())
    print(
        f"\ntraining {train_total / 3600:.2f} h (each first half shared by a fork counted "
        f"once) + evaluation {eval_total / 3600:.2f} h of one-core work; the sweep's schedule "
        f"on {args.workers} workers: {span / 3600:.2f} h "
        f"(target <= 8 h: {'met' if span <= 8 * 3600 else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
