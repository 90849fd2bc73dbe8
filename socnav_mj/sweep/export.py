"""Shipping a sweep's models: copy them with their configs and evaluation summaries
(outcome letters instead of per-episode lists), and check a re-evaluation replays them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

from socnav_mj.evaluation import outcome_string, with_outcome_letters
from socnav_mj.files import copy_atomic, write_json_atomic
from socnav_mj.learning.run_log import MACHINES_FILE
from socnav_mj.sweep.plan import (
    Settings,
    Trial,
    eval_dir,
    eval_path,
    model_dir,
    shipped_dir,
)

# a trained run's files that ship with its model (evaluation summaries are added apart)
RUN_FILES = (
    "model.pt",
    "config.json",
    "timing.json",
    "fork.json",
    "val.csv",
    "probe.csv",
    MACHINES_FILE,
)


def export_models(all_trials: list[Trial], settings: Settings, dest: str | Path) -> list[Path]:
    """Copy finished models with their config, timing, training curves (validation and
    goal-distance probe) and evaluation summaries (per-episode lists reduced to outcome
    letters) to ``dest/<cell>`` (a cell's first seed) or
    ``dest/<cell>-s<seed>`` (plan.shipped_dir). A model still being evaluated on one of
    ``settings.suites`` is not finished: skipped."""
    written = []
    seeds: dict[str, list[int]] = {}
    for t in all_trials:
        seeds.setdefault(t.cell, []).append(t.seed)
    for t in all_trials:
        src = model_dir(t, settings)
        evaluated = all(eval_path(t, settings, s, None).exists() for s in settings.suites)
        if not (src / "model.pt").exists() or not evaluated:
            continue
        dst = shipped_dir(t, Path(dest), seeds[t.cell])
        dst.mkdir(parents=True, exist_ok=True)
        for name in RUN_FILES:
            if (src / name).exists():
                copy_atomic(src / name, dst / name)
        for path in sorted(eval_dir(t, settings).glob("eval_*.json")):
            write_json_atomic(dst / path.name, with_outcome_letters(json.loads(path.read_text())))
        written.append(dst)
    return written


class Replay(NamedTuple):
    compared: int
    """Suites whose outcomes were compared."""
    diffs: list[str]
    """One line per environment whose outcomes differ."""
    partial: list[str]
    """Suites compared on their first episodes only (an evaluation with fewer episodes)."""


def replay_check(trial: Trial, settings: Settings) -> Replay:
    """Compare an ``--eval-only`` evaluation with the outcome letters shipped beside the
    model (same seed; fewer episodes compare the shipped ones' first, the same test cases).
    Equal letters mean this machine replays the sweep's episodes; a difference is reported,
    not raised, since another CPU's floating point may legitimately fork a trajectory. A
    summary that is the shipped one itself (copied: same ``wall_s``, or no per-episode
    records) is not a replay and is not counted."""
    compared, diffs, partial = 0, [], []
    for path in sorted(eval_dir(trial, settings).glob("eval_*.json")):
        shipped = model_dir(trial, settings) / path.name
        if not shipped.exists() or shipped.resolve() == path.resolve():
            continue
        ref = json.loads(shipped.read_text())
        doc = json.loads(path.read_text())
        mine, theirs_n = doc.get("episodes"), ref.get("episodes")
        if "outcomes" not in ref or ref.get("seed") != doc.get("seed"):
            continue
        if not (isinstance(mine, int) and isinstance(theirs_n, int) and mine <= theirs_n):
            continue
        same_run = doc.get("wall_s") is not None and doc.get("wall_s") == ref.get("wall_s")
        if "per_episode" not in doc or same_run:
            continue  # the shipped evaluation itself, not a second play of its episodes
        compared += 1
        if mine < theirs_n:
            partial.append(f"{path.name}: the first {mine} of {theirs_n} episodes")
        for env, eps in doc.get("per_episode", {}).items():
            ours, full = outcome_string(eps), ref["outcomes"].get(env, "")
            theirs = full[: len(ours)] if mine < theirs_n else full
            n = sum(a != b for a, b in zip(ours, theirs, strict=False))
            n += abs(len(ours) - len(theirs))
            if n:
                diffs.append(f"{path.name} {env}: {n} of {len(ours)} episodes differ")
    return Replay(compared, diffs, partial)
