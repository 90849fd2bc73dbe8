"""``socnav-train``: imitation learning, then deep V-learning, for one policy and regime.

Arguments -> resolved RunConfig -> run directory -> ``socnav_mj.learning.trainer``
(imitation, RL loop, final model). Everything is written to --out atomically:
config.json, train.csv / val.csv logs, il_model.pt, checkpoint.pt (resumable:
model, target, optimizer, replay memory, RNG states) and model.pt.

    socnav-train --policy sarl --regime curriculum_diverse --out runs/cd-sarl
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from dataclasses import asdict, replace
from pathlib import Path

from socnav_mj.cli.common import one_line_errors
from socnav_mj.config import from_dict, parse_overrides, to_dict
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.files import check_writable_dir, write_json_atomic
from socnav_mj.learning.regimes import REGIMES, parse_curriculum, regime_stages
from socnav_mj.learning.run_config import RunConfig, TrainConfig

__all__ = ["RunConfig", "TrainConfig", "build_parser", "main", "resolve_config"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="socnav-train", description=__doc__.split("\n")[0])
    p.add_argument("--policy", choices=["cadrl", "lstm_rl", "sarl"], required=True)
    p.add_argument("--regime", choices=sorted(REGIMES), default="baseline")
    p.add_argument(
        "--curriculum",
        metavar="ENV:MODEL:N,...",
        help="custom stages instead of the regime, e.g. SimpleCircle:orca:5000,"
        "SimpleSquare:diverse:5000",
    )
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--episodes", type=int, help="RL episodes (default 10000)")
    p.add_argument("--il-episodes", type=int, help="imitation episodes (default 3000)")
    p.add_argument("--seed", type=int, default=0)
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
    g.add_argument("--overwrite", action="store_true", help="delete DIR first")
    p.add_argument("--no-progress", action="store_true")
    return p


def resolve_config(args: argparse.Namespace) -> RunConfig:
    overrides = parse_overrides(args.set)
    extra = set(overrides) - {"train"}
    if extra:
        raise ConfigError(f"--set keys must start with 'train.' (got {sorted(extra)[0]!r})")
    train = from_dict(TrainConfig, overrides.get("train", {}), prefix="train.")
    if args.episodes is not None:
        train = replace(train, rl_episodes=args.episodes)
    if args.il_episodes is not None:
        train = replace(train, il_episodes=args.il_episodes)
    if train.rl_episodes < 0 or train.il_episodes < 0:
        raise ConfigError("episode counts must be >= 0")
    train.validate()
    scale = train.il_goal_scale
    if scale is not None and not (
        len(scale) == 2
        and all(isinstance(v, (int, float)) for v in scale)
        and 0 < scale[0] <= scale[1]
    ):
        raise ConfigError(
            f"train.il_goal_scale must be [low, high] with 0 < low <= high (or null), got {scale}"
        )
    if not 0 <= train.il_epsilon <= 1:
        raise ConfigError(f"train.il_epsilon must be in [0, 1], got {train.il_epsilon}")
    if train.probe_interval < 0:
        raise ConfigError(f"train.probe_interval must be >= 0 (0: off), got {train.probe_interval}")
    if train.init_model:
        from socnav_mj.policies.checkpoint import load_model

        load_model(train.init_model, expected_kind=args.policy)  # a bad file fails before work
    stages = (
        parse_curriculum(args.curriculum)
        if args.curriculum
        else regime_stages(args.regime, train.rl_episodes)
    )
    if args.curriculum:
        train = replace(train, rl_episodes=sum(s.episodes for s in stages))
    if args.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise ConfigError("--device cuda: no CUDA device is available here (use --device cpu)")
    return RunConfig(
        args.policy,
        "custom" if args.curriculum else args.regime,
        args.seed,
        args.device,
        [asdict(s) for s in stages],
        train,
    )


def prepare_out_dir(out: Path, run: RunConfig, *, resume: bool, overwrite: bool) -> bool:
    """Check, create or clear the run directory and write config.json; True to resume
    from checkpoint.pt. Refuses to mix a run with other arguments or to clobber it."""
    ckpt, il_model = out / "checkpoint.pt", out / "il_model.pt"
    if out.exists() and any(out.iterdir()) and not (resume or overwrite):
        raise SocNavError(f"{out} already exists: pass --resume to continue it or --overwrite")
    if resume and not ckpt.exists():
        if il_model.exists():
            raise SocNavError(f"{out} has il_model.pt but no checkpoint.pt: rerun with --overwrite")
        raise SocNavError(f"nothing to resume in {out} (no checkpoint.pt): start without --resume")
    if overwrite and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    if resume and (out / "config.json").exists():
        saved = json.loads((out / "config.json").read_text())
        # options added after a run started are at their defaults in that run
        saved["train"] = {**asdict(TrainConfig()), **saved.get("train", {})}
        if saved != json.loads(json.dumps(to_dict(run))):
            raise SocNavError(
                f"{out}/config.json differs from these arguments: resume with the "
                "original ones (or start a new --out)"
            )
    write_json_atomic(out / "config.json", to_dict(run))
    return resume


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    run = resolve_config(args)
    out = check_writable_dir(args.out, "--out")
    resume = prepare_out_dir(out, run, resume=args.resume, overwrite=args.overwrite)

    from socnav_mj.learning.trainer import Trainer  # torch: only once the arguments are good

    trainer = Trainer(run, out, progress=not args.no_progress)
    if resume:
        trainer.resume()
    else:
        trainer.imitate()
    trainer.reinforce()
    final = trainer.finish()
    print(
        f"wrote {out / 'model.pt'}; final validation: success {final['success']:.2f}, "
        f"collision {final['collision']:.2f}, timeout {final['timeout']:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
