"""The study's ablation as one resumable job: train every policy x regime x seed, evaluate
each model on the suites, tabulate the results next to the study's Table 2.

A trial is one (policy, regime, seed). Its directory ``OUT/<prefix>-<policy>-s<seed>``
is an ordinary socnav-train run directory plus ``eval_<suite>.json`` files, so the job
resumes by looking at what exists: a finished model (model.pt) is never retrained, a
checkpoint is resumed, an evaluation with the same settings is never recomputed.
Backends (socnav_mj.cli.sweep) only decide where ``run_trial`` runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import json
import math
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.files import write_json_atomic, write_text_atomic
from socnav_mj.learning.regimes import REGIMES
from socnav_mj.learning.run_log import TIMING_PHASES

POLICIES = ("cadrl", "lstm_rl", "sarl")
POLICY_LABELS = {"cadrl": "CADRL", "lstm_rl": "LSTM-RL", "sarl": "SARL"}
SUITES = ("original", "diverse-4", "simple")

# SPEC section 7 (the study's Table 2, Diverse-4, 200 episodes per model):
# success, collision, timeout, time mean, time std, discomfort, danger mean, danger std
STUDY_TABLE2: dict[tuple[str, str], tuple[float, ...]] = {
    ("baseline", "cadrl"): (0.73, 0.16, 0.11, 16.04, 4, 0.10, 0.13, 0.06),
    ("baseline", "lstm_rl"): (0.56, 0.38, 0.06, 15.75, 5, 0.21, 0.09, 0.06),
    ("baseline", "sarl"): (0.83, 0.17, 0.00, 11.20, 1, 0.21, 0.13, 0.05),
    ("curriculum", "cadrl"): (0.77, 0.21, 0.02, 13.51, 3, 0.19, 0.13, 0.06),
    ("curriculum", "lstm_rl"): (0.25, 0.38, 0.37, 21.94, 5, 0.14, 0.09, 0.06),
    ("curriculum", "sarl"): (0.80, 0.07, 0.13, 14.61, 4, 0.12, 0.13, 0.05),
    ("diverse", "cadrl"): (0.73, 0.12, 0.15, 17.46, 4, 0.13, 0.14, 0.05),
    ("diverse", "lstm_rl"): (0.61, 0.33, 0.06, 14.16, 4, 0.19, 0.10, 0.06),
    ("diverse", "sarl"): (0.84, 0.15, 0.01, 12.17, 1, 0.18, 0.13, 0.05),
    ("curriculum_diverse", "cadrl"): (0.74, 0.24, 0.02, 13.77, 3, 0.22, 0.13, 0.06),
    ("curriculum_diverse", "lstm_rl"): (0.49, 0.34, 0.17, 17.00, 5, 0.18, 0.10, 0.06),
    ("curriculum_diverse", "sarl"): (0.95, 0.04, 0.01, 12.56, 2, 0.13, 0.14, 0.05),
}


@dataclass(frozen=True)
class Trial:
    policy: str
    regime: str
    seed: int = 0

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ConfigError(f"unknown policy {self.policy!r} (one of {', '.join(POLICIES)})")
        if self.regime not in REGIMES:
            raise ConfigError(f"unknown regime {self.regime!r} (one of {', '.join(REGIMES)})")

    @property
    def prefix(self) -> str:
        return REGIMES[self.regime][0]

    @property
    def cell(self) -> str:
        """``cd-sarl``: the shipped model's name."""
        return f"{self.prefix.lower()}-{self.policy.replace('_', '-')}"

    @property
    def name(self) -> str:
        return f"{self.cell}-s{self.seed}"

    @property
    def label(self) -> str:
        return f"{self.prefix}-{POLICY_LABELS[self.policy]}"


@dataclass(frozen=True)
class Settings:
    """What every trial shares. Paths are absolute (Ray workers run elsewhere)."""

    out: str
    suites: tuple[str, ...] = SUITES
    eval_episodes: int = 200
    eval_seed: int = 1000
    episodes: int | None = None
    il_episodes: int | None = None
    overrides: tuple[str, ...] = ()
    goal_horizons: tuple[float | None, ...] = (None,)
    horizon_suites: tuple[str, ...] = ("diverse-4",)
    """Suites evaluated again with each goal horizon (the training ones, whose goals lie
    within 8 m, would give the plain planner's numbers again)."""
    device: str = "cpu"
    models: str | None = None  # --eval-only: trained models live here, not under out


def trials(policies: list[str], regimes: list[str], seeds: list[int]) -> list[Trial]:
    """Every combination, slowest policy first (SARL), so a pool finishes sooner."""
    order = sorted(policies, key=lambda p: -POLICIES.index(p))
    return [Trial(p, r, s) for s in seeds for p in order for r in regimes]


def model_dir(trial: Trial, settings: Settings) -> Path:
    if settings.models is not None:
        return Path(settings.models) / (trial.cell if trial.seed == 0 else trial.name)
    return Path(settings.out) / trial.name


def eval_dir(trial: Trial, settings: Settings) -> Path:
    return Path(settings.out) / trial.name


def eval_path(trial: Trial, settings: Settings, suite: str, horizon: float | None) -> Path:
    tag = "" if horizon is None else f"_gh{horizon:g}"
    return eval_dir(trial, settings) / f"eval_{suite}{tag}.json"


def train_command(trial: Trial, settings: Settings, *, resume: bool) -> list[str]:
    cmd = [sys.executable, "-m", "socnav_mj.cli.train", "--policy", trial.policy]
    cmd += ["--regime", trial.regime, "--seed", str(trial.seed), "--no-progress"]
    cmd += ["--out", str(model_dir(trial, settings)), "--device", settings.device]
    if settings.episodes is not None:
        cmd += ["--episodes", str(settings.episodes)]
    if settings.il_episodes is not None:
        cmd += ["--il-episodes", str(settings.il_episodes)]
    for item in settings.overrides:
        cmd += ["--set", item]
    cmd.append("--resume" if resume else "--overwrite")
    return cmd


def train_trial(trial: Trial, settings: Settings) -> str:
    """Train unless a model exists: 'done', 'resumed' or 'trained'. The log is
    ``OUT/<trial>.log``; a failure raises with its last line."""
    run = model_dir(trial, settings)
    if (run / "model.pt").exists():
        return "done"
    resume = (run / "checkpoint.pt").exists()
    log = Path(settings.out) / f"{trial.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as f:
        f.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} {'resume' if resume else 'start'}\n")
        f.flush()
        rc = subprocess.call(train_command(trial, settings, resume=resume), stdout=f, stderr=f)
    if rc != 0:
        lines = [x for x in log.read_text().splitlines() if x.strip()]
        last = lines[-1] if lines else f"exit code {rc}"
        raise SocNavError(f"training {trial.name} failed ({last}); see {log}")
    return "resumed" if resume else "trained"


def _eval_is_current(path: Path, settings: Settings) -> bool:
    if not path.exists():
        return False
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return doc.get("episodes") == settings.eval_episodes and doc.get("seed") == settings.eval_seed


def suites_for(settings: Settings, horizon: float | None) -> list[str]:
    if horizon is None:
        return list(settings.suites)
    return [s for s in settings.suites if s in settings.horizon_suites]


def evaluate_trial(
    trial: Trial, settings: Settings, executor: cf.Executor | None = None, progress: bool = False
) -> list[Path]:
    """Evaluate the trial's model on every suite (and goal horizon) not yet evaluated, in
    this process or, given one, in ``executor``'s workers (the same episodes either way)."""
    from socnav_mj import evaluation, presets
    from socnav_mj.policies.value_policy import load_value_policy

    written = []
    for horizon in settings.goal_horizons:
        factory = functools.partial(
            load_value_policy, str(model_dir(trial, settings)), goal_horizon=horizon
        )
        for suite in suites_for(settings, horizon):
            path = eval_path(trial, settings, suite, horizon)
            if _eval_is_current(path, settings):
                continue
            tasks = [evaluation.EvalTask(e, m) for e, m in presets.suite(suite)]
            t0 = time.perf_counter()
            res = evaluation.evaluate(
                tasks,
                factory,
                episodes=settings.eval_episodes,
                seed=settings.eval_seed,
                workers=1,
                progress=progress,
                executor=executor,
            )
            doc = {
                "trial": asdict(trial),
                "policy": factory().name,
                "suite": suite,
                "goal_horizon": horizon,
                "episodes": settings.eval_episodes,
                "seed": settings.eval_seed,
                "wall_s": time.perf_counter() - t0,
                # the physics the episodes ran with, so a later replay can use the same
                "physics": asdict(tasks[0].resolved_config().physics),
                "envs": res["envs"],
                "aggregate": res["aggregate"],
                "per_episode": res["episodes"],
            }
            written.append(write_json_atomic(path, doc))
    return written


def run_trial(trial: Trial, settings: Settings) -> dict[str, Any]:
    """Train (or resume, or skip) and evaluate one trial; its one-line summary."""
    import torch

    torch.set_num_threads(1)
    state = "evaluated" if settings.models is not None else train_trial(trial, settings)
    evaluate_trial(trial, settings)
    return {"trial": trial.name, "state": state}


def progress(trial: Trial, settings: Settings) -> int:
    """RL episodes done so far (the last row of train.csv; a finished model counts all)."""
    from socnav_mj.learning.run_config import TrainConfig

    run = model_dir(trial, settings)
    total = settings.episodes if settings.episodes is not None else TrainConfig.rl_episodes
    if (run / "model.pt").exists():
        return total
    path = run / "train.csv"
    try:
        with path.open("rb") as f:
            f.seek(max(0, path.stat().st_size - 512))
            last = f.read().decode(errors="ignore").strip().splitlines()[-1]
        return max(0, int(last.split(",", 1)[0]) + 1)
    except (OSError, IndexError, ValueError):
        return 0


# ----------------------------------------------------------------------------- results


RATE_KEYS = ("success", "collision", "timeout")
MEAN_KEYS = ("time_to_goal_mean", "discomfort_rate", "danger_distance_mean", "path_length_mean")


def _mean_std(vals: list[float]) -> tuple[float | None, float | None]:
    vals = [v for v in vals if v is not None]
    if not vals:
        return None, None
    m = sum(vals) / len(vals)
    var = sum((v - m) ** 2 for v in vals) / (len(vals) - 1) if len(vals) > 1 else 0.0
    return m, math.sqrt(var)


def _timing(run: Path) -> dict[str, float]:
    try:
        return json.loads((run / "timing.json").read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def _train_seconds(run: Path) -> float | None:
    """Wall-clock seconds of a training, summed over its phases (and over resumes)."""
    t = _timing(run)
    return sum(t[k] for k in TIMING_PHASES if k in t) if t else None


def collect(all_trials: list[Trial], settings: Settings) -> list[dict[str, Any]]:
    """One row per (regime, policy, suite, goal horizon): mean +- std over seeds, Wilson
    intervals of the pooled episodes, per-seed values and wall-clock times."""
    from socnav_mj.metrics import wilson_interval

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
        aggs = [doc["aggregate"] for _, doc in items]
        row: dict[str, Any] = {
            "regime": regime,
            "prefix": REGIMES[regime][0],
            "policy": policy,
            "model": items[0][0].label,
            "suite": suite,
            "goal_horizon": horizon,
            "seeds": [t.seed for t, _ in items],
            "episodes_per_env": items[0][1]["episodes"],
        }
        for k in RATE_KEYS:
            row[k], row[f"{k}_std"] = _mean_std([a[k] for a in aggs])
            n = sum(a["episodes"] for a in aggs)
            hits = round(sum(a[k] * a["episodes"] for a in aggs))
            row[f"{k}_ci95"] = list(wilson_interval(hits, n))
        for k in MEAN_KEYS:
            row[k], row[f"{k}_std"] = _mean_std([a[k] for a in aggs])
        row["time_to_goal_spread"] = _mean_std([a["time_to_goal_std"] for a in aggs])[0]
        row["danger_distance_spread"] = _mean_std([a.get("danger_distance_std") for a in aggs])[0]
        row["per_seed_success"] = [a["success"] for a in aggs]
        row["per_env_success"] = {
            env: _mean_std([doc["envs"][env]["success"] for _, doc in items])[0]
            for env in items[0][1]["envs"]
        }
        row["train_s"] = [_train_seconds(model_dir(t, settings)) for t, _ in items]
        row["eval_s"] = [doc.get("wall_s") for _, doc in items]
        rows.append(row)
    order = {r: i for i, r in enumerate(REGIMES)}
    rows.sort(
        key=lambda r: (
            r["suite"],
            r["goal_horizon"] or 0,
            order[r["regime"]],
            POLICIES.index(r["policy"]),
        )
    )
    return rows


def _f(v: float | None, d: int = 2) -> str:
    return "—" if v is None else f"{v:.{d}f}"


def _rate(row: dict, k: str) -> str:
    lo, hi = row[f"{k}_ci95"]
    spread = f" ± {row[f'{k}_std']:.2f}" if len(row["seeds"]) > 1 else ""
    return f"{row[k]:.2f}{spread} [{lo:.2f}, {hi:.2f}]"


def table_markdown(rows: list[dict[str, Any]], suite: str, horizon: float | None = None) -> str:
    """The study's Table 2 layout for one suite: our row, then the study's (Diverse-4)."""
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
        lines.append(
            f"| {r['prefix']} | {POLICY_LABELS[r['policy']]} | {src} | {_rate(r, 'success')} | "
            f"{_rate(r, 'collision')} | {_rate(r, 'timeout')} | "
            f"{_f(r['time_to_goal_mean'])} ± {_f(r['time_to_goal_spread'], 1)} | "
            f"{_f(r['discomfort_rate'])} | {_f(r['danger_distance_mean'])} |"
        )
        study = STUDY_TABLE2.get((r["regime"], r["policy"]))
        if suite == "diverse-4" and study is not None:
            s, c, to, tm, ts, disc, dm, ds = study
            lines.append(
                f"| | | study | {s:.2f} | {c:.2f} | {to:.2f} | {tm:.2f} ± {ts:g} | {disc:.2f} "
                f"| {dm:.2f} ± {ds:.2f} |"
            )
    return "\n".join(lines)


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
            label = f"{REGIMES[regime][0]}-{POLICY_LABELS[policy]}"
            lines.append(f"| {label} | " + " | ".join(_f(v) for v in vals) + f" | {_f(drop)} |")
    return "\n".join(lines)


def timing_markdown(rows: list[dict[str, Any]]) -> str:
    """Per-model wall clock: training (phases summed over resumes) and evaluation. CPU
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
        vals = [x for x in r["train_s"] if x is not None]
        train = f"{sum(vals) / len(vals) / 60:.0f} per seed" if vals else "—"
        lines.append(f"| {r['model']} | {len(r['seeds'])} | {train} | {evals[key] / 60:.0f} |")
    return "\n".join(lines)


def write_results(rows: list[dict[str, Any]], settings: Settings) -> list[Path]:
    """results.json, results.csv, table.md and figure3.png under OUT."""
    import csv
    import io

    out = Path(settings.out)
    paths = [write_json_atomic(out / "results.json", {"rows": rows})]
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
            parts.append(f"## {suite}{tag}\n\n{table_markdown(rows, suite, horizon)}\n")
        if horizon is None:
            parts.append(f"## Generalization\n\n{generalization_markdown(rows)}\n")
    parts.append(f"## Wall clock\n\n{timing_markdown(rows)}\n")
    paths.append(write_text_atomic(out / "table.md", "\n".join(parts)))
    if any(r["suite"] == "diverse-4" for r in rows) and any(r["suite"] == "original" for r in rows):
        from socnav_mj.recording.figures import generalization_bars

        paths.append(generalization_bars(rows, out / "figure3.png"))
    return paths


def outcome_string(episodes: list[dict[str, Any]]) -> str:
    """Episode outcomes in seed order as letters (S success, C collision, T timeout): the
    shipped summaries stay small and a test can replay any episode against them."""
    return "".join(e["outcome"][0].upper() for e in episodes)


def export_models(all_trials: list[Trial], settings: Settings, dest: str | Path) -> list[Path]:
    """Copy finished models with their config, timing and evaluation summaries (per-episode
    lists reduced to outcome letters) to ``dest/<cell>`` (seed 0) or ``dest/<cell>-s<seed>``.
    A model still being evaluated on one of ``settings.suites`` is not finished: skipped."""
    written = []
    for t in all_trials:
        src = model_dir(t, settings)
        evaluated = all(eval_path(t, settings, s, None).exists() for s in settings.suites)
        if not (src / "model.pt").exists() or not evaluated:
            continue
        dst = Path(dest) / (t.cell if t.seed == 0 else t.name)
        dst.mkdir(parents=True, exist_ok=True)
        for name in ("model.pt", "config.json", "timing.json"):
            if (src / name).exists():
                shutil.copyfile(src / name, dst / (name + ".tmp"))
                (dst / (name + ".tmp")).replace(dst / name)
        for path in sorted(eval_dir(t, settings).glob("eval_*.json")):
            doc = json.loads(path.read_text())
            episodes = doc.pop("per_episode", None) or {}
            doc["outcomes"] = {env: outcome_string(eps) for env, eps in episodes.items()}
            write_json_atomic(dst / path.name, doc)
        written.append(dst)
    return written


def replay_check(trial: Trial, settings: Settings) -> tuple[int, list[str]]:
    """Compare an ``--eval-only`` evaluation with the outcome letters shipped beside the
    model (same episodes and seed): (suites compared, one line per differing env). Equal
    letters mean this machine replays the sweep's episodes; a difference is reported, not
    raised, since another CPU's floating point may legitimately fork a trajectory."""
    compared, diffs = 0, []
    for path in sorted(eval_dir(trial, settings).glob("eval_*.json")):
        shipped = model_dir(trial, settings) / path.name
        if not shipped.exists() or shipped.resolve() == path.resolve():
            continue
        ref = json.loads(shipped.read_text())
        doc = json.loads(path.read_text())
        if "outcomes" not in ref or (ref.get("episodes"), ref.get("seed")) != (
            doc.get("episodes"),
            doc.get("seed"),
        ):
            continue
        compared += 1
        for env, eps in doc.get("per_episode", {}).items():
            ours, theirs = outcome_string(eps), ref["outcomes"].get(env, "")
            n = sum(a != b for a, b in zip(ours, theirs, strict=False))
            n += abs(len(ours) - len(theirs))
            if n:
                diffs.append(f"{path.name} {env}: {n} of {len(ours)} episodes differ")
    return compared, diffs


def shipped_trials(models: str | Path) -> list[Trial]:
    """Trials of the model directories under ``models`` (from their config.json)."""
    out = []
    for cfg in sorted(Path(models).glob("*/config.json")):
        c = json.loads(cfg.read_text())
        if (cfg.parent / "model.pt").exists() and c.get("regime") in REGIMES:
            out.append(Trial(c["policy"], c["regime"], int(c.get("seed", 0))))
    if not out:
        raise SocNavError(f"no trained models under {models} (each needs model.pt + config.json)")
    return out
