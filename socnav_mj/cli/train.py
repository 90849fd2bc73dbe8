"""``socnav-train``: imitation learning, then deep V-learning, for one policy and regime.

Reads top to bottom: arguments -> set-up -> imitation -> RL loop (validate,
explore, learn, sync target, checkpoint) -> final model. Everything is written
to --out atomically: config.json, train.csv / val.csv logs, il_model.pt,
checkpoint.pt (resumable: model, target, optimizer, replay memory, RNG states)
and model.pt.

    socnav-train --policy sarl --regime curriculum_diverse --out runs/cd-sarl
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import json
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from socnav_mj.cli.common import one_line_errors
from socnav_mj.config import from_dict, parse_overrides, to_dict
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.files import write_json_atomic, write_text_atomic
from socnav_mj.learning.regimes import (
    REGIMES,
    Stage,
    parse_curriculum,
    regime_stages,
    stage_at,
    stage_env,
)

TRAIN_SEED_BASE = 2000  # CrowdNav: training episode k uses seed 2000 + k
VAL_SEED_BASE = 0  # validation case i uses seed i


@dataclass(frozen=True)
class TrainConfig:
    """Hyper-parameters; defaults are CrowdNav's (SPEC section 6)."""

    il_episodes: int = 3000
    il_epochs: int = 50
    il_lr: float = 0.01
    rl_episodes: int = 10000
    rl_lr: float = 0.001
    momentum: float = 0.9
    batch_size: int = 100
    train_batches: int = 100
    capacity: int = 100000
    target_update_interval: int = 50
    epsilon_start: float = 0.5
    epsilon_end: float = 0.1
    epsilon_decay: int = 4000
    val_interval: int = 1000
    val_episodes: int = 100
    checkpoint_interval: int = 250
    gamma: float = 0.9
    fresh_optimizer_at_switch: bool = True
    prediction: str = "query"
    kinematics: str = "holonomic"
    cadrl_humans: int = 1
    threads: int = 1
    overlap_sampling: bool = False
    """Explore the next episode in a second process while SGD runs (both cores busy; a
    one-episode policy lag, so not CrowdNav's exact loop; socnav_mj.learning.sampler)."""


@dataclass(frozen=True)
class RunConfig:
    policy: str = "sarl"
    regime: str = "baseline"
    seed: int = 0
    device: str = "cpu"
    stages: list[dict[str, Any]] = field(default_factory=list)
    train: TrainConfig = field(default_factory=TrainConfig)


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


_cpu_mark = [time.process_time()]


def cpu_tick(timing: dict[str, float]) -> dict[str, float]:
    """Add this process's CPU seconds since the last tick to ``timing["cpu"]``: with one
    torch thread that is the run's cost on one free core, however busy the machine."""
    now = time.process_time()
    timing["cpu"] = timing.get("cpu", 0.0) + now - _cpu_mark[0]
    _cpu_mark[0] = now
    return timing


class Logger:
    """Append-only CSV logs (one row per episode / validation) plus optional TensorBoard."""

    def __init__(self, out: Path, *, resume_episode: int | None) -> None:
        self.paths = {"train": out / "train.csv", "val": out / "val.csv"}
        if resume_episode is not None:  # drop rows written after the checkpoint
            for path in self.paths.values():
                if path.exists():
                    rows = list(csv.DictReader(path.open()))
                    keep = [r for r in rows if int(r["episode"]) < resume_episode]
                    self._rewrite(path, keep)
        self.tb = None
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(out / "tb"))
        except ImportError:
            pass

    @staticmethod
    def _rewrite(path: Path, rows: list[dict]) -> None:
        if not rows:
            path.unlink()
            return
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        write_text_atomic(path, buf.getvalue())

    def log(self, kind: str, row: dict[str, Any]) -> None:
        path = self.paths[kind]
        new = not path.exists()
        with path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row), lineterminator="\n")
            if new:
                w.writeheader()
            w.writerow(row)
        if self.tb is not None:
            for k, v in row.items():
                if isinstance(v, (int, float)) and k != "episode":
                    self.tb.add_scalar(f"{kind}/{k}", v, row["episode"])


def validate(env, planner, episodes: int) -> dict[str, float]:
    """Greedy episodes with seeds 0..episodes-1; rates and mean time to goal."""
    from socnav_mj.learning.explorer import run_episode

    outcomes, times = [], []
    for i in range(episodes):
        ep = run_episode(
            env, lambda o, p: planner.decide(o, p).action, VAL_SEED_BASE + i, query=True
        )
        outcomes.append(ep.outcome)
        if ep.outcome == "success":
            times.append(ep.time)
    n = max(len(outcomes), 1)
    return {
        "success": outcomes.count("success") / n,
        "collision": outcomes.count("collision") / n,
        "timeout": outcomes.count("timeout") / n,
        "time_to_goal": float(np.mean(times)) if times else float("nan"),
    }


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    run = resolve_config(args)
    cfg = run.train
    out = Path(args.out)

    # --- set-up: the run directory -------------------------------------------------------
    if out.exists() and any(out.iterdir()) and not (args.resume or args.overwrite):
        raise SocNavError(f"{out} already exists: pass --resume to continue it or --overwrite")
    if args.resume and not (out / "checkpoint.pt").exists() and not (out / "il_model.pt").exists():
        raise SocNavError(f"nothing to resume in {out} (no checkpoint.pt): start without --resume")
    if args.overwrite and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    if args.resume and (out / "config.json").exists():
        saved = json.loads((out / "config.json").read_text())
        # options added after a run started are at their defaults in that run
        saved["train"] = {**asdict(TrainConfig()), **saved.get("train", {})}
        if saved != json.loads(json.dumps(to_dict(run))):
            raise SocNavError(
                f"{out}/config.json differs from these arguments: resume with the "
                "original ones (or start a new --out)"
            )
    write_json_atomic(out / "config.json", to_dict(run))

    import torch
    from tqdm import tqdm

    from socnav_mj.learning.explorer import run_episode
    from socnav_mj.learning.memory import ReplayMemory
    from socnav_mj.learning.sampler import Sampler, SamplerSpec
    from socnav_mj.learning.schedule import epsilon
    from socnav_mj.learning.value_learning import ValueLearner, push_imitation, push_td
    from socnav_mj.policies.checkpoint import load_model, save_model, save_torch_atomic
    from socnav_mj.policies.networks import DISPLAY_NAMES, make_network
    from socnav_mj.policies.orca_robot import OrcaRobotPolicy
    from socnav_mj.policies.planner import Planner

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(run.seed)
    stages = [Stage(**s) for s in run.stages]
    envs = [stage_env(s, run.policy, cfg.cadrl_humans) for s in stages]
    n_max = max(e.n_max for e in envs)
    dt = envs[0].dt
    gamma_bar = cfg.gamma ** (dt * envs[0].cfg.scenario.robot_v_pref)
    device = torch.device(run.device)
    net = make_network(run.policy).to(device)
    planner_meta = {
        "dt": dt,
        "gamma": cfg.gamma,
        "kinematics": cfg.kinematics,
        "prediction": cfg.prediction,
    }
    planner = Planner(net, **planner_meta)
    holonomic = cfg.kinematics == "holonomic"
    memory = ReplayMemory(cfg.capacity, n_max, device=device)
    learner = ValueLearner(net, cfg.il_lr, cfg.momentum)
    gen = torch.Generator().manual_seed(run.seed)
    rng = np.random.default_rng(run.seed)
    prefix = REGIMES[run.regime][0] if run.regime in REGIMES else "custom"
    meta = {
        "name": f"{prefix}-{DISPLAY_NAMES[run.policy]}",
        "planner": planner_meta,
        "config": to_dict(run),
    }
    t_start = time.perf_counter()
    timing = {
        "il_sampling": 0.0,
        "il_sgd": 0.0,
        "rl_sampling": 0.0,
        "rl_sgd": 0.0,
        "validation": 0.0,
        "cpu": 0.0,
    }
    start_episode = 0
    target = copy.deepcopy(net)
    ckpt_path = out / "checkpoint.pt"
    resumed = args.resume and ckpt_path.exists()
    logger = Logger(out, resume_episode=None)

    if resumed:
        ck = torch.load(ckpt_path, weights_only=False, map_location=device)
        net.load_state_dict(ck["net"])
        target.load_state_dict(ck["target"])
        memory.load_state_dict(ck["memory"])
        learner.reset_optimizer(cfg.rl_lr)
        learner.optimizer.load_state_dict(ck["optimizer"])
        gen.set_state(ck["torch_generator"])
        rng.bit_generator.state = ck["numpy_rng"]
        torch.set_rng_state(ck["torch_rng"])
        start_episode, timing = ck["episode"], ck["timing"]  # cpu_tick adds "cpu" if absent
        logger = Logger(out, resume_episode=start_episode)
    elif args.resume and (out / "il_model.pt").exists():
        raise SocNavError(f"{out} has il_model.pt but no checkpoint.pt: rerun with --overwrite")
    else:
        # --- imitation learning from ORCA demonstrations ---------------------------------
        orca = OrcaRobotPolicy(dt=dt)
        env = envs[0]
        t0 = time.perf_counter()
        kept = 0
        for k in tqdm(
            range(cfg.il_episodes),
            desc="imitation episodes",
            disable=args.no_progress,
            dynamic_ncols=True,
        ):
            ep = run_episode(env, orca.act, TRAIN_SEED_BASE + k, query=False, holonomic=holonomic)
            if ep.outcome in ("success", "collision"):
                push_imitation(memory, ep, gamma_bar)
                kept += 1
        timing["il_sampling"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        il_loss = learner.epochs(memory, cfg.il_epochs, cfg.batch_size, gen) if len(memory) else 0.0
        timing["il_sgd"] = time.perf_counter() - t0
        save_model(out / "il_model.pt", net, {**meta, "stage": "imitation"})
        logger.log(
            "train",
            {
                "episode": -1,
                "stage": "imitation",
                "env": stages[0].env,
                "outcome": f"kept {kept}/{cfg.il_episodes}",
                "reward": 0.0,
                "epsilon": 0.0,
                "loss": il_loss,
                "memory": len(memory),
                "episodes_per_s": 0.0,
            },
        )
        target.load_state_dict(net.state_dict())
        learner.reset_optimizer(cfg.rl_lr)

    # --- reinforcement learning: explore, push TD targets, learn ------------------------------
    def explore_eps(k: int) -> float:
        return epsilon(k, cfg.epsilon_start, cfg.epsilon_end, cfg.epsilon_decay)

    def weights_copy(module) -> dict:
        return {name: t.detach().cpu().clone() for name, t in module.state_dict().items()}

    stage_idx = stage_at(stages, start_episode) if stages else 0
    bar = tqdm(
        total=cfg.rl_episodes,
        initial=start_episode,
        desc="RL episodes",
        disable=args.no_progress,
        dynamic_ncols=True,
    )
    recent: list[str] = []
    t_window = time.perf_counter()
    sampler, pending = None, None
    if cfg.overlap_sampling and start_episode < cfg.rl_episodes:
        sampler = Sampler(
            SamplerSpec(
                run.stages,
                run.policy,
                planner_meta,
                cfg.cadrl_humans,
                TRAIN_SEED_BASE + cfg.il_episodes,
                holonomic,
            )
        )
        # the episode in flight at the checkpoint, or the first one
        pending = ck.get("sampler") if resumed else None
        pending = pending or (weights_copy(net), rng.bit_generator.state)
        first = start_episode
        sampler.submit(first, stage_at(stages, first), explore_eps(first), *pending)
    for k in range(start_episode, cfg.rl_episodes):
        s = stage_at(stages, k)
        if s != stage_idx:
            stage_idx = s
            if cfg.fresh_optimizer_at_switch:
                learner.reset_optimizer(cfg.rl_lr)
        env = envs[stage_idx]
        if k % cfg.val_interval == 0:
            t0 = time.perf_counter()
            v = validate(env, planner, cfg.val_episodes)
            timing["validation"] += time.perf_counter() - t0
            logger.log("val", {"episode": k, "env": stages[stage_idx].env, **v})
        eps = explore_eps(k)
        t0 = time.perf_counter()
        if sampler is not None:  # episode k came from the sampler; hand it episode k + 1
            got = sampler.result()
            ep, timing["cpu"] = got.episode, timing.get("cpu", 0.0) + got.cpu_s
            pending = None
            if k + 1 < cfg.rl_episodes:
                pending = (weights_copy(net), got.rng_state)
                sampler.submit(k + 1, stage_at(stages, k + 1), explore_eps(k + 1), *pending)
        else:
            ep = run_episode(
                env,
                lambda o, p, e=eps: planner.decide(o, p, epsilon=e, rng=rng).action,
                TRAIN_SEED_BASE + cfg.il_episodes + k,
                query=True,
                holonomic=holonomic,
            )
        if ep.outcome in ("success", "collision"):
            push_td(memory, ep, target, gamma_bar)
        timing["rl_sampling"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        loss = (
            learner.optimize(memory, cfg.train_batches, cfg.batch_size, gen) if len(memory) else 0.0
        )
        timing["rl_sgd"] += time.perf_counter() - t0
        if k % cfg.target_update_interval == 0:
            target.load_state_dict(net.state_dict())
        recent = (recent + [ep.outcome])[-100:]
        now = time.perf_counter()
        logger.log(
            "train",
            {
                "episode": k,
                "stage": stage_idx,
                "env": stages[stage_idx].env,
                "outcome": ep.outcome,
                "reward": float(ep.rewards.sum()),
                "epsilon": eps,
                "loss": loss,
                "memory": len(memory),
                "episodes_per_s": 1.0 / max(now - t_window, 1e-9),
            },
        )
        t_window = now
        bar.update(1)
        bar.set_postfix(success=f"{recent.count('success') / len(recent):.2f}", eps=f"{eps:.2f}")
        if (k + 1) % cfg.checkpoint_interval == 0 or k + 1 == cfg.rl_episodes:
            save_torch_atomic(
                {
                    "episode": k + 1,
                    "net": net.state_dict(),
                    "target": target.state_dict(),
                    "optimizer": learner.optimizer.state_dict(),
                    "memory": memory.state_dict(),
                    "torch_generator": gen.get_state(),
                    "numpy_rng": rng.bit_generator.state,
                    "torch_rng": torch.get_rng_state(),
                    "timing": cpu_tick(timing),
                    **({"sampler": pending} if pending is not None else {}),
                },
                ckpt_path,
            )
    bar.close()
    if sampler is not None:
        sampler.close()

    # --- final validation and model ------------------------------------------------------------
    t0 = time.perf_counter()
    final = validate(envs[stage_idx], planner, cfg.val_episodes)
    timing["validation"] += time.perf_counter() - t0
    logger.log("val", {"episode": cfg.rl_episodes, "env": stages[stage_idx].env, **final})
    save_model(out / "model.pt", net, {**meta, "stage": "final"})
    write_json_atomic(
        out / "timing.json",
        {**cpu_tick(timing), "wall_this_process_s": time.perf_counter() - t_start},
    )
    load_model(out / "model.pt", expected_kind=run.policy)  # the file we wrote reads back
    print(
        f"wrote {out / 'model.pt'}; final validation: success {final['success']:.2f}, "
        f"collision {final['collision']:.2f}, timeout {final['timeout']:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
