"""``socnav-sweep``: train and evaluate the study's 12 models (policy x regime x seed).

    socnav-sweep --out runs/sweep --workers 2                  # the whole ablation, resumable
    socnav-sweep --out runs/sweep --seeds 0 1 2                # mean +- std over seeds
    socnav-sweep --out runs/sweep --export models              # ship the finished models
    socnav-sweep --eval-only --out runs/shipped                # re-evaluate models/ only
    socnav-sweep --eval-only --out runs/shipped \
        --reference cd-sarl=../shared/reference/snt_sarl_curr_div/rl_model.pth  # + the study's
    socnav-sweep --out runs/sweep --backend ray --address auto # the same trials on Ray Tune

Run it again after a kill: finished models are skipped, interrupted ones resume from
their checkpoints, finished evaluations are kept. Ctrl-C or SIGTERM stops it cleanly:
no new trial starts, running ones checkpoint after their current episode (or stop
between evaluation suites), and the sitting's wall clock is recorded. Writes OUT/results.json,
OUT/results.csv, OUT/table.md (the study's Table 2 layout) and OUT/figure3.png.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import functools
import hashlib
import json
import multiprocessing as mp
import os
import signal
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

from socnav_mj import sweep
from socnav_mj.cli.common import (
    Parser,
    check_episode_seeds,
    one_line_errors,
    positive_float,
    seed_arg,
)
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.files import check_writable_dir
from socnav_mj.learning import stopping
from socnav_mj.presets import SUITES


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-sweep", description=__doc__.split("\n")[0])
    p.add_argument("--out", default="runs/sweep", help="sweep directory (default runs/sweep)")
    p.add_argument("--policies", nargs="+", choices=sweep.POLICIES, default=list(sweep.POLICIES))
    p.add_argument("--regimes", nargs="+", choices=list(sweep.REGIMES), default=list(sweep.REGIMES))
    p.add_argument("--seeds", nargs="+", type=seed_arg, default=[0], help="training seeds")
    p.add_argument("--workers", type=int, default=2, help="trials at a time (default 2)")
    p.add_argument("--backend", choices=["local", "ray"], default="local")
    p.add_argument("--address", help="with --backend ray: a cluster address (default: local)")
    p.add_argument("--episodes", type=int, help="RL episodes per model (default 10000)")
    p.add_argument("--il-episodes", type=int, help="imitation episodes (default 3000)")
    p.add_argument("--set", metavar="train.KEY=VALUE", action="append", default=[])
    p.add_argument(
        "--suites",
        nargs="+",
        choices=sorted(SUITES),
        help="evaluation suites (default: original diverse-4 simple; with --eval-only: "
        "original diverse-4, what Table 2 and Figure 3 need)",
    )
    p.add_argument("--eval-episodes", type=int, default=200, help="per environment")
    p.add_argument("--eval-seed", type=seed_arg, default=1000, help="test case i uses SEED + i")
    p.add_argument(
        "--goal-horizon",
        nargs="+",
        type=positive_float,
        default=[],
        metavar="M",
        help="also evaluate with the planner's goal horizon M (see socnav-eval)",
    )
    p.add_argument(
        "--goal-horizon-suites",
        nargs="+",
        choices=sorted(SUITES),
        default=["diverse-4"],
        help="suites evaluated again with --goal-horizon (default: diverse-4)",
    )
    p.add_argument(
        "--eval-only",
        action="store_true",
        help="train nothing: evaluate the models in --models (default: the shipped ones)",
    )
    p.add_argument("--models", help="with --eval-only: a directory of model directories")
    p.add_argument(
        "--export",
        metavar="DIR",
        help="train nothing: copy the finished models of --out, with their configs and "
        "evaluation summaries, to DIR (e.g. models/)",
    )
    p.add_argument(
        "--reference",
        metavar="CELL=PATH",
        action="append",
        default=[],
        help="also evaluate weights trained elsewhere (a model directory or a CrowdNav "
        "rl_model.pth) on the suites with CrowdNav's planner and table them beside CELL, "
        "e.g. cd-sarl=../shared/reference/snt_sarl_curr_div/rl_model.pth (repeatable)",
    )
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu")
    p.add_argument(
        "--no-fork",
        action="store_true",
        help="train every trial from scratch (default: BL, C and CD of one policy and seed "
        "train their shared first half once; bitwise the same models)",
    )
    p.add_argument("--no-progress", action="store_true")
    return p


def _settings(args: argparse.Namespace) -> sweep.Settings:
    if args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.eval_episodes < 1:
        raise ConfigError(f"--eval-episodes must be >= 1, got {args.eval_episodes}")
    check_episode_seeds(args.eval_seed, args.eval_episodes, "--eval-seed")
    if args.address and args.backend != "ray":
        raise ConfigError("--address goes with --backend ray")
    if args.models and not args.eval_only:
        raise ConfigError("--models goes with --eval-only (a sweep trains into --out)")
    for item in args.set:
        if not item.startswith("train."):
            raise ConfigError(f"--set keys must start with 'train.' (got {item!r})")
    models = None
    if args.eval_only:
        from socnav_mj.policies.checkpoint import shipped_models_dir

        models = str(Path(args.models or shipped_models_dir()).resolve())
    suites = args.suites or (["original", "diverse-4"] if args.eval_only else sweep.SUITES)
    return sweep.Settings(
        out=str(Path(args.out).resolve()),
        suites=tuple(suites),
        eval_episodes=args.eval_episodes,
        eval_seed=args.eval_seed,
        episodes=args.episodes,
        il_episodes=args.il_episodes,
        overrides=tuple(args.set),
        goal_horizons=(None, *args.goal_horizon),
        horizon_suites=tuple(args.goal_horizon_suites),
        device=args.device,
        models=models,
    )


def _check_finished(trial: sweep.Trial, run: Any, settings: sweep.Settings) -> None:
    """A trial whose model is finished is never retrained; with other arguments than it was
    trained with, its results would be tabled as these arguments' (a one-line error)."""
    from socnav_mj.learning.training import config_difference

    run_dir = sweep.model_dir(trial, settings)
    if not (run_dir / "model.pt").exists():
        return  # an unfinished one is checked when it resumes (prepare_run_dir)
    difference = config_difference(run_dir, run)
    if difference is None:
        return
    hint = (
        f"; or carry it on: socnav-train --resume --out {run_dir} with its arguments and "
        f"--episodes {run.train.rl_episodes}"
        if difference.carries_on
        else ""
    )
    raise ConfigError(
        f"{trial.name} in {settings.out} is finished with other arguments "
        f"({difference.which} there): rerun with those or start a new --out{hint}"
    )


def _worker_init(stop_event) -> None:
    import torch

    torch.set_num_threads(1)
    stopping.attach(stop_event)  # the sweep's stop request reaches every trial
    stopping.install_handlers()  # and a Ctrl-C at the terminal asks rather than kills


def run_local(
    trials: list[sweep.Trial], settings: sweep.Settings, workers: int, bar, *, fork: bool = True
) -> tuple[list[str], list[str]]:
    """A process pool; the bar counts RL episodes of all trials (polled from their logs).
    With ``fork``, a trial sharing its first episodes with an earlier one (sweep.fork_plan)
    waits until that one kept its checkpoint there, and starts from it. A stop request
    (Ctrl-C, SIGTERM; socnav_mj.learning.stopping) starts no more trials and lets the
    running ones checkpoint after their current episode. Returns (failures, stopped)."""
    plan = sweep.fork_plan(trials, settings) if fork else {}
    keep: dict[sweep.Trial, set[int]] = {}
    for donor, at in plan.values():
        keep.setdefault(donor, set()).add(at)
    failures: list[str] = []
    stopped: list[str] = []
    waiting = list(trials)
    settled: set[sweep.Trial] = set()  # finished or failed: their recipients stop waiting
    ctx = mp.get_context("spawn")
    stop_event = ctx.Event()
    stopping.attach(stop_event)
    pool = cf.ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=_worker_init, initargs=(stop_event,)
    )
    with stopping.stop_on_signals(), pool:
        futs: dict[cf.Future, sweep.Trial] = {}
        while waiting or futs:
            if stopping.stop_requested():
                waiting.clear()
            for t in list(waiting):
                if len(futs) >= workers:
                    break
                donor = plan.get(t, (None,))[0]
                if donor in settled or sweep.fork_ready(t, settings, plan):
                    waiting.remove(t)
                    args = (plan.get(t), tuple(sorted(keep.get(t, ()))))
                    with stopping.signals_held():  # submit starts the workers
                        futs[pool.submit(sweep.run_trial, t, settings, *args)] = t
            done, _ = cf.wait(list(futs), timeout=5.0, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                t = futs.pop(fut)
                settled.add(t)
                try:
                    res = fut.result()
                    if res["state"].startswith("stopped"):
                        stopped.append(f"{t.name} {res['state']}")
                        bar.write(f"{t.name}: {res['state']}")
                    elif res["state"].startswith("skipped"):  # neither trained nor evaluated
                        bar.write(f"{t.name}: {res['state']}")
                    else:
                        bar.write(f"{t.name}: {res['state']}, evaluated")
                except stopping.TrainingStopped as stop:
                    stopped.append(f"{t.name} {stop}")
                    bar.write(f"{t.name}: {stop}")
                except Exception as exc:  # one failed trial must not stop the others
                    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                    failures.append(f"{t.name}: {msg}")
                    bar.write(f"{t.name}: FAILED ({msg})")
            bar.n = sum(sweep.progress(t, settings) for t in trials)
            bar.set_postfix_str(f"{len(settled)}/{len(trials)} trials")
            bar.refresh()
    return failures, stopped


def references(args: argparse.Namespace) -> list[sweep.Reference]:
    """``--reference`` items, each cell known and each file a loadable model (checked
    before any work)."""
    from socnav_mj.policies.checkpoint import load_model

    refs = [sweep.Reference.parse(item) for item in args.reference]
    for ref in refs:
        net, _ = load_model(ref.path)
        if net.kind != ref.trial.policy:
            want = ref.trial.policy
            raise ConfigError(
                f"--reference {ref.cell}: {ref.path} holds a {net.kind} model, not {want}"
            )
    if len({r.cell for r in refs}) < len(refs):
        raise ConfigError("--reference: one reference per cell")
    return refs


def run_references(
    refs: list[sweep.Reference], settings: sweep.Settings, workers: int, progress: bool
) -> list:
    """Evaluate the reference weights on one pool of episode workers."""
    from socnav_mj.evaluation import worker_pool

    failures = []
    with worker_pool(workers) as pool:
        for ref in refs:
            try:
                sweep.evaluate_reference(ref, settings, executor=pool, progress=progress)
                print(f"reference {ref.cell} ({ref.label}): evaluated", flush=True)
            except SocNavError as exc:
                failures.append(f"reference {ref.cell}: {str(exc).splitlines()[0]}")
                print(f"{failures[-1]}: FAILED", flush=True)
    return failures


def run_eval_only(
    trials: list[sweep.Trial], settings: sweep.Settings, workers: int, progress: bool
) -> list:
    """Trained models only: one pool of episode workers for every model and suite, so no
    worker idles while another finishes a model (the episodes are the sweep's own)."""
    from socnav_mj.evaluation import worker_pool

    failures = []
    with worker_pool(workers) as pool:
        for t in trials:
            try:
                sweep.evaluate_trial(t, settings, executor=pool, progress=progress)
                compared, diffs, partial = sweep.replay_check(t, settings)
                same = f", {compared} suite(s) replay the shipped outcomes" if compared else ""
                if diffs:
                    same = f", DIFFERS from the shipped outcomes: {'; '.join(diffs)}"
                if partial:
                    same += f" ({'; '.join(partial)})"
                print(f"{t.name}: evaluated{same}", flush=True)
            except SocNavError as exc:  # one broken model must not stop the others
                failures.append(f"{t.name}: {str(exc).splitlines()[0]}")
                print(f"{t.name}: FAILED ({failures[-1]})", flush=True)
    return failures


def _export_gaps(trials: list[sweep.Trial], settings: sweep.Settings, done: list) -> str:
    """What kept the other trials from export: no model yet, or a model without a summary
    of some of ``--suites`` (often an export not given the sweep's own --suites)."""
    untrained, unevaluated = 0, set()
    for t in trials:
        if not (sweep.model_dir(t, settings) / "model.pt").exists():
            untrained += 1
            continue
        for suite in settings.suites:
            if not sweep.eval_path(t, settings, suite, None).exists():
                unevaluated.add(suite)
    parts = [f"{untrained} not trained yet"] if untrained else []
    if unevaluated:
        names = " ".join(sorted(unevaluated))
        parts.append(
            f"trained models not evaluated on suite(s) {names} (give --export the sweep's "
            "own --suites, or evaluate them)"
        )
    return f"; {', '.join(parts)}" if parts and len(done) < len(trials) else ""


def _ray_trial(config: dict, settings: sweep.Settings) -> None:
    from ray import tune

    res = sweep.run_trial(sweep.Trial(**config["trial"]), settings)
    tune.report({"done": 1, "state": res["state"]})


def _require_ray() -> None:
    try:
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError:
        raise ConfigError("--backend ray needs Ray Tune: pip install 'socnav_mj[ray]'") from None


def run_ray(
    trials: list[sweep.Trial], settings: sweep.Settings, workers: int, address: str | None
) -> list:
    """One Ray Tune trial per (policy, regime, seed); ``Tuner.restore`` resumes a killed
    sweep, and each trial resumes its own training from its checkpoint."""
    _require_ray()
    import ray
    from ray import tune

    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    if address:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    else:
        ray.init(
            num_cpus=workers, ignore_reinit_error=True, include_dashboard=False, log_to_driver=False
        )
    key = json.dumps([asdict(t) for t in trials] + [asdict(settings)], sort_keys=True)
    name = "tune-" + hashlib.sha1(key.encode()).hexdigest()[:10]
    storage = Path(settings.out) / "ray"
    trainable = tune.with_resources(functools.partial(_ray_trial, settings=settings), {"cpu": 1})
    path = storage / name
    if tune.Tuner.can_restore(str(path)):
        tuner = tune.Tuner.restore(str(path), trainable=trainable, resume_errored=True)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space={"trial": tune.grid_search([asdict(t) for t in trials])},
            tune_config=tune.TuneConfig(max_concurrent_trials=workers),
            run_config=tune.RunConfig(storage_path=str(storage), name=name, verbose=0),
        )
    results = tuner.fit()
    return [f"{r.config['trial']}: {r.error}" for r in results if r.error is not None]


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.export and not Path(args.out).is_dir():
        raise ConfigError(f"--export: no sweep in {args.out} (no such directory); give its --out")
    settings = _settings(args)
    refs = references(args)
    if args.eval_only:
        trials = sweep.shipped_trials(settings.models)
    else:
        trials = sweep.trials(args.policies, args.regimes, args.seeds)
    if args.export:
        if args.reference:
            raise ConfigError("--reference evaluates weights; it does not go with --export")
        if args.eval_only:
            raise ConfigError("--export copies trained runs; it does not go with --eval-only")
        done = sweep.export_models(trials, settings, args.export)
        for d in done:
            print(f"exported {d}")
        print(f"{len(done)} models exported{_export_gaps(trials, settings, done)}")
        return 0
    if not args.eval_only:
        for t in trials:  # every bad hyper-parameter fails here, before any work
            _check_finished(t, sweep.run_config(t, settings), settings)
        if args.backend == "ray":
            _require_ray()
    check_writable_dir(args.out, "--out")  # last: a refused command leaves no folder
    from tqdm import tqdm

    print(f"{len(trials)} trials -> {settings.out}", flush=True)
    if args.eval_only:
        failures = run_eval_only(trials, settings, args.workers, not args.no_progress)
    else:
        names = [t.name for t in trials]
        with sweep.SittingClock(Path(settings.out), args.workers, names):
            if args.backend == "ray":
                failures = run_ray(trials, settings, args.workers, args.address)
            else:
                total = len(trials) * (args.episodes or 10000)
                with tqdm(
                    total=total, desc="RL episodes", disable=args.no_progress, dynamic_ncols=True
                ) as bar:
                    failures, stopped = run_local(
                        trials,
                        settings,
                        min(args.workers, len(trials)),
                        bar,
                        fork=not args.no_fork,
                    )
                if stopping.stop_requested():
                    listed = "; ".join(stopped) or "no trial was running"
                    print(
                        f"stopped on request ({listed}); run the same command to resume",
                        file=sys.stderr,
                    )
                    return 128 + (stopping.requested_signal() or signal.SIGINT)
    if refs:
        failures += run_references(refs, settings, args.workers, not args.no_progress)
    rows = sweep.collect(trials, settings)
    paths = sweep.write_results(rows, settings, sweep.collect_references(refs, settings))
    for p in paths:
        print(f"wrote {p}")
    if failures:
        raise SocNavError(f"{len(failures)} trial(s) failed: " + "; ".join(failures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
