"""A sweep's results: one row per (regime, policy, suite, goal horizon) over seeds,
written as JSON, CSV, the study's Table 2 layout in markdown and its Figure 3."""

from __future__ import annotations

import contextlib
import json
import math
import time
from collections import defaultdict
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from socnav_mj.files import write_json_atomic, write_text_atomic
from socnav_mj.learning.run_log import TIMING_PHASES
from socnav_mj.metrics import mean_std
from socnav_mj.study import STUDY_TABLE2, PolicyKind, Regime, model_label
from socnav_mj.sweep.plan import (
    POLICIES,
    REGIMES,
    Reference,
    Settings,
    Trial,
    eval_path,
    model_dir,
    reference_eval_path,
    suites_for,
)

RATE_KEYS = ("success", "collision", "timeout")
MEAN_KEYS = ("time_to_goal_mean", "discomfort_rate", "danger_distance_mean", "path_length_mean")


def _seeds_mean_std(vals: list[float | None]) -> tuple[float | None, float | None]:
    return mean_std(vals, ddof=1)


def _timing(run: Path) -> dict[str, float]:
    try:
        return json.loads((run / "timing.json").read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def inherited_seconds(run: Path) -> float:
    """Training seconds a forked run took over from its donor (0 for a run of its own)."""
    try:
        return float(json.loads((run / "fork.json").read_text())["inherited_s"])
    except (OSError, json.JSONDecodeError, KeyError):
        return 0.0


def train_seconds(run: Path) -> float | None:
    """Wall-clock seconds of a training, summed over its phases (and over resumes)."""
    t = _timing(run)
    return sum(t[k] for k in TIMING_PHASES if k in t) if t else None


def collect(all_trials: list[Trial], settings: Settings) -> list[dict[str, Any]]:
    """One row per (regime, policy, suite, goal horizon): mean +- std over seeds, Wilson
    intervals of the pooled episodes, per-seed values and wall-clock times."""
    groups: dict[tuple, list[tuple[Trial, dict]]] = defaultdict(list)
    for t in all_trials:
        for horizon in settings.goal_horizons:
            for suite in suites_for(settings, horizon):
                path = eval_path(t, settings, suite, horizon)
                if path.exists():
                    doc = json.loads(path.read_text())
                    groups[(t.regime, t.policy, suite, horizon)].append((t, doc))
    rows = []
    for (regime, policy, suite, horizon), items in groups.items():
        row = _row(regime, policy, suite, horizon, items)
        row["model"] = items[0][0].label
        row["seeds"] = [t.seed for t, _ in items]
        row["train_s"] = [train_seconds(model_dir(t, settings)) for t, _ in items]
        row["inherited_s"] = [inherited_seconds(model_dir(t, settings)) for t, _ in items]
        row["eval_s"] = [doc.get("wall_s") for _, doc in items]
        rows.append(row)
    return _sorted(rows)


def collect_references(refs: list[Reference], settings: Settings) -> list[dict[str, Any]]:
    """One row per evaluated (reference, suite), shaped like ``collect``'s rows."""
    rows = []
    for ref in refs:
        for suite in suites_for(settings, None):
            path = reference_eval_path(ref, settings, suite)
            if path.exists():
                doc = json.loads(path.read_text())
                t = ref.trial
                row = _row(t.regime, t.policy, suite, None, [(t, doc)])
                row.update(model=ref.label, reference=ref.label, path=ref.path, seeds=[])
                row["eval_s"] = [doc.get("wall_s")]
                rows.append(row)
    return _sorted(rows)


def _row(regime: str, policy: str, suite: str, horizon: float | None, items: list) -> dict:
    """Rates (mean +- std over the items, Wilson intervals of their pooled episodes) and
    means of one cell's evaluation summaries."""
    from socnav_mj.metrics import wilson_interval

    aggs = [doc["aggregate"] for _, doc in items]
    row: dict[str, Any] = {
        "regime": regime,
        "prefix": Regime(regime).prefix,
        "policy": policy,
        "suite": suite,
        "goal_horizon": horizon,
        "episodes_per_env": items[0][1]["episodes"],
    }
    for k in RATE_KEYS:
        row[k], row[f"{k}_std"] = _seeds_mean_std([a[k] for a in aggs])
        n = sum(a["episodes"] for a in aggs)
        hits = round(sum(a[k] * a["episodes"] for a in aggs))
        row[f"{k}_ci95"] = list(wilson_interval(hits, n))
    for k in MEAN_KEYS:
        row[k], row[f"{k}_std"] = _seeds_mean_std([a[k] for a in aggs])
    row["time_to_goal_spread"] = _seeds_mean_std([a["time_to_goal_std"] for a in aggs])[0]
    row["danger_distance_spread"] = _seeds_mean_std([a.get("danger_distance_std") for a in aggs])[0]
    row["per_seed_success"] = [a["success"] for a in aggs]
    row["per_env_success"] = {
        env: _seeds_mean_std([doc["envs"][env]["success"] for _, doc in items])[0]
        for env in items[0][1]["envs"]
    }
    return row


def _sorted(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    order = {r: i for i, r in enumerate(REGIMES)}
    return sorted(
        rows,
        key=lambda r: (
            r["suite"],
            r["goal_horizon"] or 0,
            order[r["regime"]],
            POLICIES.index(r["policy"]),
        ),
    )


def _f(v: float | None, d: int = 2) -> str:
    return "—" if v is None else f"{v:.{d}f}"


def _mean_spread(mean: float | None, spread: float | None, digits: int = 1) -> str:
    """``mean ± spread`` (``digits`` for the spread); a dash alone where the mean is
    undefined (no success to time), the mean alone where the spread is (older summaries)."""
    if mean is None:
        return "—"
    return f"{_f(mean)}" if spread is None else f"{_f(mean)} ± {_f(spread, digits)}"


def _rate(row: dict, k: str) -> str:
    lo, hi = row[f"{k}_ci95"]
    spread = f" ± {row[f'{k}_std']:.2f}" if len(row["seeds"]) > 1 else ""
    return f"{row[k]:.2f}{spread} [{lo:.2f}, {hi:.2f}]"


def table_markdown(
    rows: list[dict[str, Any]],
    suite: str,
    horizon: float | None = None,
    references: Sequence[dict[str, Any]] = (),
) -> str:
    """The study's Table 2 layout for one suite: our row, then the study's (Diverse-4),
    then any reference weights of that cell on our simulator (plain planner)."""
    head = (
        "| regime | policy | source | success | collision | timeout | time (s) | "
        "discomfort | danger (m) |"
    )
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        if r["suite"] != suite or r["goal_horizon"] != horizon:
            continue
        seeds = len(r["seeds"])
        src = f"ours ({seeds} seed{'s' if seeds > 1 else ''})"
        lines.append(f"| {r['prefix']} | {PolicyKind(r['policy']).label} | {src} | {_measured(r)}")
        study = STUDY_TABLE2.get((r["regime"], r["policy"]))
        if suite == "diverse-4" and study is not None:
            s, c, to, tm, ts, disc, dm, ds = study
            lines.append(
                f"| | | study | {s:.2f} | {c:.2f} | {to:.2f} | {tm:.2f} ± {ts:g} | {disc:.2f} "
                f"| {dm:.2f} ± {ds:.2f} |"
            )
        for ref in references:
            key = ("suite", "goal_horizon", "regime", "policy")
            if horizon is None and all(ref[k] == r[k] for k in key):
                lines.append(f"| | | `{ref['reference']}`, this simulator | {_measured(ref)}")
    return "\n".join(lines)


def _measured(r: dict[str, Any]) -> str:
    """A table row's measured columns: rates with intervals, time, discomfort, danger."""
    return (
        f"{_rate(r, 'success')} | {_rate(r, 'collision')} | {_rate(r, 'timeout')} | "
        f"{_mean_spread(r['time_to_goal_mean'], r['time_to_goal_spread'])} | "
        f"{_f(r['discomfort_rate'])} | "
        f"{_mean_spread(r['danger_distance_mean'], r['danger_distance_spread'], 2)} |"
    )


def generalization_markdown(rows: list[dict[str, Any]], horizon: float | None = None) -> str:
    """Success on the training environment vs Diverse-4 (the data of the study's Figure 3)."""
    by = {(r["regime"], r["policy"], r["suite"]): r for r in rows if r["goal_horizon"] == horizon}
    lines = ["| model | original | simple | diverse-4 | drop |", "|---|---|---|---|---|"]
    for regime in REGIMES:
        for policy in POLICIES:
            cells = [by.get((regime, policy, s)) for s in ("original", "simple", "diverse-4")]
            if all(c is None for c in cells):
                continue
            vals = [None if c is None else c["success"] for c in cells]
            drop = vals[0] - vals[2] if vals[0] is not None and vals[2] is not None else None
            label = model_label(regime, policy)
            lines.append(f"| {label} | " + " | ".join(_f(v) for v in vals) + f" | {_f(drop)} |")
    return "\n".join(lines)


def timing_markdown(rows: list[dict[str, Any]]) -> str:
    """Per-model wall clock: training (phases summed over resumes; a forked run counts
    what it trained itself and names the first episodes it shared) and evaluation. CPU
    seconds stay in each run's timing.json: runs resumed from before they were recorded
    hold only part of them, so a table column would mislead."""
    lines = [
        "| model | seeds | training wall (min) | evaluation wall (min) |",
        "|---|---|---|---|",
    ]
    seen: set[tuple] = set()
    evals: dict[tuple, float] = defaultdict(float)
    for r in rows:
        evals[(r["regime"], r["policy"])] += sum(x or 0.0 for x in r["eval_s"])
    for r in rows:
        key = (r["regime"], r["policy"])
        if key in seen:
            continue
        seen.add(key)
        inherited = r.get("inherited_s") or [0.0] * len(r["train_s"])
        own = [x - i for x, i in zip(r["train_s"], inherited, strict=True) if x is not None]
        train = f"{sum(own) / len(own) / 60:.0f} per seed" if own else "—"
        if any(inherited):
            train += f" (+{sum(inherited) / len(inherited) / 60:.0f} shared, forked)"
        lines.append(f"| {r['model']} | {len(r['seeds'])} | {train} | {evals[key] / 60:.0f} |")
    return "\n".join(lines)


SITTINGS = "sittings.csv"


def record_sitting(
    out: Path, started: float, wall_s: float, workers: int, names: list[str]
) -> Path:
    """Append one row per sweep invocation (start, wall seconds, workers, trials) to
    ``OUT/sittings.csv``: the sweep's total is the sum of its sittings, measured."""
    import csv

    path = Path(out) / SITTINGS
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        if new:
            w.writerow(["started", "wall_s", "workers", "trials"])
        stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started))
        w.writerow([stamp, f"{wall_s:.1f}", workers, " ".join(names)])
    return path


class SittingClock:
    """Keeps this sweep invocation's row of ``OUT/sittings.csv`` current while it runs.

    The row is appended at the start and its wall seconds rewritten every ``every`` s and
    at the end, so a sweep killed with its session (the usual end of a sitting on a
    machine that is lent for three hours) still leaves its time, to within ``every``.
    """

    def __init__(self, out: Path, workers: int, names: list[str], every: float = 60.0) -> None:
        import threading

        self.path = Path(out) / SITTINGS
        self.workers, self.names, self.every = workers, names, every
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)

    def __enter__(self) -> SittingClock:
        self.started, self._t0 = time.time(), time.perf_counter()
        with self._locked():
            record_sitting(self.path.parent, self.started, 0.0, self.workers, self.names)
            self._row = len(self.path.read_text().splitlines()) - 1  # its line, header = 0
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.update()

    def _beat(self) -> None:
        while not self._stop.wait(self.every):
            self.update()

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        """Hold OUT/sittings.lock: two sweeps sharing OUT rewrite the file in turn."""
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path.with_suffix(".lock"), "w") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            yield

    def update(self) -> None:
        """Rewrite this sitting's wall seconds (atomically; other rows untouched)."""
        wall = time.perf_counter() - self._t0
        with self._locked():
            lines = self.path.read_text().splitlines()
            cells = lines[self._row].split(",")
            cells[1] = f"{wall:.1f}"
            lines[self._row] = ",".join(cells)
            write_text_atomic(self.path, "\n".join(lines) + "\n")


def sittings_wall_s(out: Path) -> float:
    """The sweep's measured wall clock so far: the time during which any of its sittings
    ran (sittings of two sweeps sharing OUT side by side count their overlap once)."""
    import csv

    path = Path(out) / SITTINGS
    if not path.exists():
        return 0.0
    spans = []
    for r in csv.DictReader(path.open()):
        start = time.mktime(time.strptime(r["started"], "%Y-%m-%d %H:%M:%S"))
        spans.append((start, start + float(r["wall_s"])))
    total, reach = 0.0, -math.inf
    for start, end in sorted(spans):
        total += max(0.0, end - max(start, reach))
        reach = max(reach, end)
    return total


def write_results(
    rows: list[dict[str, Any]], settings: Settings, references: Sequence[dict[str, Any]] = ()
) -> list[Path]:
    """results.json, results.csv, table.md and figure3.png under OUT (reference rows in
    results.json and beside their cells in table.md)."""
    import csv
    import io

    out = Path(settings.out)
    doc = {"rows": rows, "references": list(references)} if references else {"rows": rows}
    paths = [write_json_atomic(out / "results.json", doc)]
    flat = [
        {k: (json.dumps(v) if isinstance(v, (list, dict)) else v) for k, v in r.items()}
        for r in rows
    ]
    if flat:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(flat[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(flat)
        paths.append(write_text_atomic(out / "results.csv", buf.getvalue()))
    parts = []
    for horizon in settings.goal_horizons:
        tag = "" if horizon is None else f" (goal horizon {horizon:g} m)"
        for suite in suites_for(settings, horizon):
            table = table_markdown(rows, suite, horizon, references)
            parts.append(f"## {suite}{tag}\n\n{table}\n")
        if horizon is None:
            parts.append(f"## Generalization\n\n{generalization_markdown(rows)}\n")
    total = sittings_wall_s(out)
    sittings = f"\nThe sweep's sittings ({SITTINGS}) took {total / 3600:.2f} h.\n" if total else ""
    parts.append(f"## Wall clock\n\n{timing_markdown(rows)}\n{sittings}")
    paths.append(write_text_atomic(out / "table.md", "\n".join(parts)))
    if any(r["suite"] == "diverse-4" for r in rows) and any(r["suite"] == "original" for r in rows):
        from socnav_mj.recording.figures import generalization_bars

        study = {key: cell.success for key, cell in STUDY_TABLE2.items()}
        labels = {k.value: k.label for k in PolicyKind}
        weights = {
            (r["regime"], r["policy"]): r["success"]
            for r in references
            if r["suite"] == "diverse-4"
        }
        paths.append(generalization_bars(rows, out / "figure3.png", study, labels, weights))
    return paths
