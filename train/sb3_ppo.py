"""PPO from Stable-Baselines3 on a socnav_mj env with robot-frame observations, then the
learning curve and an evaluation on a suite (default Diverse-4) like any other policy.

    pip install 'socnav_mj[sb3]'
    python train/sb3_ppo.py --out runs/ppo --steps 200000          # SimpleCircle, 20 slots
    python train/sb3_ppo.py --out runs/ppo --steps 0                # evaluate runs/ppo again

Writes OUT/ppo.zip (atomically), OUT/monitor.csv (one row per training episode, merged
from the per-env OUT/monitor_<i>.monitor.csv), OUT/progress.csv (Stable-Baselines3's own
log, one row per rollout), OUT/curve.png (episode return and success, rolling mean) and
OUT/eval_<suite>.json. A progress bar runs on a terminal. PPO trains whole rollouts of
2048 steps per env, so --steps rounds up to a multiple of 2048 x --n-envs.
The robot sees its ``--slots`` nearest humans (20: Diverse-4's largest crowd), in CrowdNav's
robot-centric features (socnav_mj.wrappers.RobotFrame), and acts in the goal frame.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
from pathlib import Path

from socnav_mj.cli.common import one_line_errors, script_parser
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.files import atomic_output, check_writable_dir, write_json_atomic


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = script_parser(__doc__)
    p.add_argument("--out", required=True)
    p.add_argument("--env", default="SimpleCircle")
    p.add_argument("--human-model", default="orca")
    p.add_argument("--steps", type=int, default=200_000, help="PPO timesteps (0: evaluate only)")
    p.add_argument("--slots", type=int, default=20)
    p.add_argument("--n-envs", type=int, default=4)
    p.add_argument(
        "--goal-progress",
        type=float,
        default=0.0,
        metavar="W",
        help="training reward per metre gained toward the goal (reward.goal_progress; "
        "0: CrowdNav's reward, which pays only at the goal)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--suite", default="diverse-4")
    p.add_argument("--eval-episodes", type=int, default=100, help="per environment")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    if args.steps < 0 or args.slots < 1 or args.n_envs < 1 or args.eval_episodes < 1:
        raise ConfigError("--steps >= 0, --slots, --n-envs and --eval-episodes >= 1")
    return args


def make_env(
    name: str, human_model: str, slots: int, monitor: str | None = None, progress: float = 0.0
):
    from stable_baselines3.common.monitor import Monitor

    from socnav_mj.env import SocNavEnv
    from socnav_mj.wrappers import RobotFrame

    reward = {"reward": {"goal_progress": progress}}
    env = SocNavEnv(name, human_model=human_model, config=reward)
    env = RobotFrame(env, flatten=True, slots=slots)
    return Monitor(env, monitor, info_keywords=("outcome",))


def progress_callback(total: int):
    """A tqdm bar over PPO's timesteps on a terminal (SB3's own bar needs ``rich``)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Bar(BaseCallback):
        def _on_training_start(self) -> None:
            rollout = self.model.n_steps * self.training_env.num_envs  # PPO ends on a rollout
            bar_total = -(-total // rollout) * rollout
            tty = sys.stderr.isatty()
            self.bar = tqdm(total=bar_total, unit="step", desc="PPO", disable=not tty)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Bar()


def train(args: argparse.Namespace, out: Path) -> None:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    monitors = [str(out / f"monitor_{i}") for i in range(args.n_envs)]
    venv = DummyVecEnv(
        [
            functools.partial(
                make_env, args.env, args.human_model, args.slots, m, args.goal_progress
            )
            for m in monitors
        ]
    )
    venv.seed(args.seed)
    model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0)
    # SB3's default logger makes an empty /tmp/SB3-<date> folder per run; log into OUT
    model.set_logger(configure(str(out), ["csv"]))
    model.learn(args.steps, callback=progress_callback(args.steps))
    with atomic_output(out / "ppo.zip") as tmp:
        model.save(tmp)
    lines = []
    for m in monitors:
        rows = Path(m + ".monitor.csv").read_text().splitlines()
        lines += [r for r in rows[2:] if r]  # skip the JSON header and the column names
    header = Path(monitors[0] + ".monitor.csv").read_text().splitlines()[1]
    rows = sorted(lines, key=lambda r: float(r.split(",")[2]))  # by wall time
    (out / "monitor.csv").write_text(header + "\n" + "\n".join(rows) + "\n")


def curve(out: Path) -> Path:
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = list(csv.DictReader((out / "monitor.csv").open()))
    ret = np.array([float(r["r"]) for r in rows])
    ok = np.array([r["outcome"] == "success" for r in rows], dtype=float)
    steps = np.cumsum([int(r["l"]) for r in rows])
    k = max(1, len(rows) // 50)
    smooth = np.convolve(ret, np.ones(k) / k, mode="valid")
    rate = np.convolve(ok, np.ones(k) / k, mode="valid")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(steps[k - 1 :], smooth, label="episode return")
    ax.plot(steps[k - 1 :], rate, label="success rate")
    ax.set_xlabel("environment steps")
    ax.set_title(f"PPO, rolling mean over {k} episodes")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    with atomic_output(out / "curve.png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out / "curve.png"


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        raise SocNavError(
            "train/sb3_ppo.py needs Stable-Baselines3: pip install 'socnav_mj[sb3]'"
        ) from None
    from socnav_mj import evaluation, presets
    from socnav_mj.env import SocNavEnv
    from socnav_mj.wrappers import SB3Policy

    tasks = [evaluation.EvalTask(e, m) for e, m in presets.suite(args.suite)]
    if args.steps:  # a bad --env or --human-model fails here, before any output
        SocNavEnv(args.env, human_model=args.human_model).close()
    if not args.steps and not (Path(args.out) / "ppo.zip").is_file():
        raise SocNavError(f"--steps 0 evaluates {Path(args.out) / 'ppo.zip'}, which does not exist")
    out = check_writable_dir(args.out, "--out")
    if args.steps:
        train(args, out)
        print(f"wrote {out / 'ppo.zip'}, {curve(out)}")
    factory = functools.partial(SB3Policy.load, str(out / "ppo.zip"), slots=args.slots)
    res = evaluation.evaluate(
        tasks,
        factory,
        episodes=args.eval_episodes,
        workers=args.workers,
        progress=sys.stderr.isatty(),
    )
    doc = {"policy": "ppo", "suite": args.suite, "episodes": args.eval_episodes, **res}
    write_json_atomic(out / f"eval_{args.suite}.json", doc)
    agg = res["aggregate"]
    print(
        f"{args.suite}: success {agg['success']:.2f}, collision {agg['collision']:.2f}, "
        f"timeout {agg['timeout']:.2f} ({args.eval_episodes} "
        f"episode{'s' if args.eval_episodes != 1 else ''} per environment)"
    )
    print(json.dumps({e: round(v["success"], 2) for e, v in res["envs"].items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
