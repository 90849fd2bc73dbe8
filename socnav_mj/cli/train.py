"""``socnav-train``: imitation learning, then deep V-learning, for one policy and regime.

Arguments -> resolved RunConfig -> run directory -> ``socnav_mj.learning.trainer``
(imitation, RL loop, final model). In --out: config.json, il_model.pt, checkpoint.pt
(resumable: model, target, optimizer, replay memory, RNG states) and model.pt, each
written atomically, and the append-only logs train.csv / val.csv / probe.csv, whose rows
after the checkpoint are dropped on resume, and machines.json (CPU, kernel environment,
library versions and commit of each start or resume: what decides the bits). Ctrl-C or
SIGTERM stops after the current RL episode with a checkpoint there (a second one stops
at once). ``--overwrite`` clears only a run's folder, after every check; one trainer
holds a folder at a time. ``--resume`` with a larger ``--episodes`` carries a run of one stage
(baseline, diverse) on past its end, as if it had been started with that count.

    socnav-train --policy sarl --regime curriculum_diverse --out runs/cd-sarl
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from socnav_mj.cli.common import Parser, one_line_errors, seed_arg
from socnav_mj.errors import ConfigError
from socnav_mj.files import check_writable_dir
from socnav_mj.learning.run_config import RunConfig, TrainConfig, make_run_config
from socnav_mj.learning.training import exclusive_run_dir, prepare_run_dir
from socnav_mj.study import PolicyKind, Regime

__all__ = ["RunConfig", "TrainConfig", "build_parser", "main", "resolve_config"]


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-train", description=__doc__.split("\n")[0])
    p.add_argument("--policy", choices=[k.value for k in PolicyKind], required=True)
    p.add_argument(
        "--regime",
        choices=sorted(r.value for r in Regime),
        help="training regime (default baseline)",
    )
    p.add_argument(
        "--curriculum",
        metavar="ENV:MODEL:N,...",
        help="custom stages instead of a regime, e.g. SimpleCircle:orca:5000,"
        "SimpleSquare:diverse:5000",
    )
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--episodes", type=int, help="RL episodes (default 10000)")
    p.add_argument("--il-episodes", type=int, help="imitation episodes (default 3000)")
    p.add_argument("--seed", type=seed_arg, default=0, help="training seed (default 0)")
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu")
    p.add_argument(
        "--set",
        metavar="train.KEY=VALUE",
        action="append",
        default=[],
        help="override a hyper-parameter, e.g. train.rl_lr=0.0005",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue DIR from its checkpoint")
    g.add_argument(
        "--overwrite",
        action="store_true",
        help="start DIR again: once every argument is checked, empty it of the run's files",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    return p


def resolve_config(args: argparse.Namespace) -> RunConfig:
    if args.curriculum is not None:
        if not args.curriculum.strip():
            raise ConfigError("--curriculum needs stages, e.g. SimpleCircle:orca:5000")
        if args.regime is not None:
            raise ConfigError("--curriculum replaces the regime's stages: give --regime or it")
    return make_run_config(
        args.policy,
        args.regime or Regime.BASELINE.value,
        seed=args.seed,
        device=args.device,
        episodes=args.episodes,
        il_episodes=args.il_episodes,
        overrides=args.set,
        curriculum=args.curriculum,
    )


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    run = resolve_config(args)
    if args.resume and not Path(args.out).is_dir():
        raise ConfigError(f"nothing to resume: {args.out} does not exist (start without --resume)")
    out = check_writable_dir(args.out, "--out")
    with exclusive_run_dir(out):
        resume = prepare_run_dir(out, run, resume=args.resume, overwrite=args.overwrite)
        return _train(run, out, resume, args)


def _train(run: RunConfig, out: Path, resume: bool, args: argparse.Namespace) -> int:
    from socnav_mj.learning.stopping import TrainingStopped, stop_on_signals, stop_requested
    from socnav_mj.learning.training import train  # torch: only once the arguments are good

    try:
        with stop_on_signals(announce=True):
            final = train(run, out, resume=resume, progress=not args.no_progress)
    except TrainingStopped as stop:
        again = "--resume" if stop.episode is not None else "--overwrite"
        print(f"{stop}; continue with the same arguments and {again}", file=sys.stderr)
        return stop.exit_status
    except KeyboardInterrupt:  # a second Ctrl-C: stopped at once, no checkpoint here
        again = (
            "--resume (from its last periodic checkpoint)"
            if (out / "checkpoint.pt").exists()
            else "--overwrite"
        )
        print(f"interrupted at once; continue with the same arguments and {again}", file=sys.stderr)
        return 130
    if stop_requested():
        print("the stop came during the final validation, which finished", file=sys.stderr)
    print(
        f"wrote {out / 'model.pt'}; final validation: success {final['success']:.2f}, "
        f"collision {final['collision']:.2f}, timeout {final['timeout']:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
