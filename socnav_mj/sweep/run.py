"""Running a sweep's trials: train through the library (``learning.training``, the
same run ``socnav-train`` makes), evaluate every suite, report progress. Backends
(socnav_mj.cli.sweep) only decide where ``run_trial`` runs."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import json
import os
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from socnav_mj.errors import SocNavError
from socnav_mj.files import write_json_atomic
from socnav_mj.learning.stopping import TrainingStopped, stop_requested
from socnav_mj.sweep.plan import (
    Reference,
    Settings,
    Trial,
    eval_path,
    model_dir,
    reference_eval_path,
    suites_for,
)

if TYPE_CHECKING:
    from socnav_mj.learning.run_config import RunConfig


def run_config(trial: Trial, settings: Settings) -> RunConfig:
    """The trial's checked training config (a bad ``--set`` is a ConfigError here)."""
    from socnav_mj.learning.run_config import make_run_config

    return make_run_config(
        trial.policy,
        trial.regime,
        seed=trial.seed,
        device=settings.device,
        episodes=settings.episodes,
        il_episodes=settings.il_episodes,
        overrides=settings.overrides,
    )


def fork_plan(all_trials: list[Trial], settings: Settings) -> dict[Trial, tuple[Trial, int]]:
    """Which trial starts from which earlier one's checkpoint, at which episode: a trial
    forks from the first trial before it (same policy and seed) that trains from scratch
    and shares its first episodes (BL, C and CD share 5,000 of 10,000), at the last
    checkpoint inside them. Trials that already have a checkpoint or model keep theirs."""
    from socnav_mj.learning.training import shared_prefix

    configs = {t: run_config(t, settings) for t in all_trials}
    plan: dict[Trial, tuple[Trial, int]] = {}
    for i, t in enumerate(all_trials):
        own = model_dir(t, settings)
        if (own / "model.pt").exists() or (own / "checkpoint.pt").exists():
            continue
        every = configs[t].train.checkpoint_interval
        for donor in all_trials[:i]:
            if donor in plan:
                continue
            at = shared_prefix(configs[donor], configs[t]) // every * every
            if at > 0:
                plan[t] = (donor, at)
                break
    return plan


def fork_ready(trial: Trial, settings: Settings, plan: dict[Trial, tuple[Trial, int]]) -> bool:
    """A planned fork can start once its donor kept the checkpoint (or can never keep it:
    the donor finished or died without one; the trial then trains from scratch)."""
    from socnav_mj.learning.training import snapshot_path

    if trial not in plan:
        return True
    donor, at = plan[trial]
    return snapshot_path(model_dir(donor, settings), at).exists()


BUSY = "busy"
"""``train_trial``'s state for a trial another process is training (a second sweep on the
same OUT, or socnav-train on its folder): skipped, neither trained nor evaluated here."""


def train_trial(
    trial: Trial,
    settings: Settings,
    fork: tuple[Trial, int] | None = None,
    keep: tuple[int, ...] = (),
) -> str:
    """Train unless a model exists: 'done', 'resumed', 'forked' or 'trained' (``BUSY``
    while another process holds the trial's folder). ``fork`` (donor, episode) starts from
    the donor's kept checkpoint when it has one; ``keep`` lists the episodes whose
    checkpoints this run keeps for its recipients. The log is ``OUT/<trial>.log``; a
    failure raises with its last line."""
    from socnav_mj.learning.training import lock_run_dir

    run_dir = model_dir(trial, settings)
    run_dir.mkdir(parents=True, exist_ok=True)
    try:
        fd = lock_run_dir(run_dir)
    except SocNavError:  # two trainers in one folder interleaved its logs
        return BUSY
    try:
        return _train_held_trial(trial, settings, fork, keep)
    finally:
        if fd is not None:
            os.close(fd)


def _train_held_trial(
    trial: Trial,
    settings: Settings,
    fork: tuple[Trial, int] | None,
    keep: tuple[int, ...],
) -> str:
    from socnav_mj.learning.training import (
        fork_run,
        keep_checkpoint,
        prepare_run_dir,
        snapshot_path,
        train,
    )

    run_dir = model_dir(trial, settings)
    if (run_dir / "model.pt").exists():
        return "done"
    resume = (run_dir / "checkpoint.pt").exists()
    snapshot = None
    if fork is not None and not resume:
        snapshot = snapshot_path(model_dir(fork[0], settings), fork[1])
        snapshot = snapshot if snapshot.exists() else None
    state = "resumed" if resume else "forked" if snapshot else "trained"
    log = Path(settings.out) / f"{trial.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as f, contextlib.redirect_stdout(f), contextlib.redirect_stderr(f):
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        print(f"\n# {stamp} {state if state != 'trained' else 'start'}", flush=True)
        try:
            run = run_config(trial, settings)
            if snapshot is not None:
                at = fork_run(model_dir(fork[0], settings), run_dir, run, checkpoint=snapshot)
                print(f"forked from {fork[0].name} at episode {at}", flush=True)
                resume = True
            prepare_run_dir(run_dir, run, resume=resume, overwrite=not resume)

            def on_checkpoint(episode: int) -> None:
                if episode in keep:
                    keep_checkpoint(run_dir, episode)

            final = train(run, run_dir, resume=resume, progress=False, on_checkpoint=on_checkpoint)
        except TrainingStopped as stop:
            print(f"{stop}", flush=True)
            raise
        except Exception as exc:
            traceback.print_exc(file=f)
            line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise SocNavError(f"training {trial.name} failed ({line}); see {log}") from None
        print(
            f"wrote {run_dir / 'model.pt'}; final validation: success {final['success']:.2f}, "
            f"collision {final['collision']:.2f}, timeout {final['timeout']:.2f}"
        )
    return state


def _eval_is_current(path: Path, settings: Settings, head: dict[str, Any]) -> bool:
    """A summary of the same episodes of the same model (``head``: which trial or
    reference weights, which goal horizon) is kept; anything else is evaluated again."""
    if not path.exists():
        return False
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    same = all(doc.get(k) == v for k, v in head.items())
    return same and (doc.get("episodes"), doc.get("seed")) == (
        settings.eval_episodes,
        settings.eval_seed,
    )


def evaluate_trial(
    trial: Trial, settings: Settings, executor: cf.Executor | None = None, progress: bool = False
) -> list[Path]:
    """Evaluate the trial's model on every suite (and goal horizon) not yet evaluated, in
    this process or, given one, in ``executor``'s workers (the same episodes either way)."""
    from socnav_mj.policies.value_policy import load_value_policy

    written = []
    for horizon, paths, head in _trial_summaries(trial, settings):
        factory = functools.partial(
            load_value_policy, str(model_dir(trial, settings)), goal_horizon=horizon
        )
        written += _evaluate_suites(factory, paths, head, settings, executor, progress)
    return written


def _trial_summaries(trial: Trial, settings: Settings):
    """Per goal horizon: the summary path of each suite and the head that marks it (the
    weights' digest too: a summary of other weights in the same place is not current)."""
    weights = weights_digest(model_dir(trial, settings) / "model.pt")
    for horizon in settings.goal_horizons:
        paths = {s: eval_path(trial, settings, s, horizon) for s in suites_for(settings, horizon)}
        yield horizon, paths, {"trial": asdict(trial), "goal_horizon": horizon, "weights": weights}


def weights_digest(path: str | Path) -> str | None:
    """SHA-256 of a model file's bytes (None if it is not there yet)."""
    import hashlib

    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def is_evaluated(trial: Trial, settings: Settings) -> bool:
    """Every suite's summary of the trial's model is current."""
    return all(
        _eval_is_current(path, settings, head)
        for _, paths, head in _trial_summaries(trial, settings)
        for path in paths.values()
    )


def evaluate_reference(
    ref: Reference, settings: Settings, executor: cf.Executor | None = None, progress: bool = False
) -> list[Path]:
    """Evaluate reference weights on the sweep's suites with the plain planner (the
    study's protocol), on the episodes every trial meets."""
    from socnav_mj.policies.checkpoint import resolve_model_path
    from socnav_mj.policies.value_policy import load_value_policy

    factory = functools.partial(load_value_policy, ref.path)
    paths = {s: reference_eval_path(ref, settings, s) for s in suites_for(settings, None)}
    weights = weights_digest(resolve_model_path(ref.path))
    head = {"reference": asdict(ref), "goal_horizon": None, "weights": weights}
    return _evaluate_suites(factory, paths, head, settings, executor, progress)


def _evaluate_suites(
    factory: Callable[[], Any],
    paths: dict[str, Path],
    head: dict[str, Any],
    settings: Settings,
    executor: cf.Executor | None,
    progress: bool,
) -> list[Path]:
    """One summary per suite at ``paths[suite]``, each skipped when already current."""
    from socnav_mj import evaluation, presets

    written = []
    for suite, path in paths.items():
        if _eval_is_current(path, settings, head):
            continue
        if stop_requested():  # a suite is not resumable: stop between them
            break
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
            **head,
            "policy": factory().name,
            "suite": suite,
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


def run_trial(
    trial: Trial,
    settings: Settings,
    fork: tuple[Trial, int] | None = None,
    keep: tuple[int, ...] = (),
) -> dict[str, Any]:
    """Train (or resume, fork, or skip) and evaluate one trial; its one-line summary."""
    import torch

    torch.set_num_threads(1)
    if settings.models is not None:
        state = "evaluated"
    else:
        state = train_trial(trial, settings, fork, keep)
        if state == BUSY:
            return {"trial": trial.name, "state": "skipped: another process is training it"}
    evaluate_trial(trial, settings)
    if stop_requested() and not is_evaluated(trial, settings):  # stopped between suites
        state = "stopped before its evaluation was done (the model is trained)"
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
