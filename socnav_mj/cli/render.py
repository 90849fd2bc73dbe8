"""``socnav-render``: episode videos (mp4) and scene stills, headless.

    socnav-render --policy orca --env socnav_mj/DenseSquare-v0 --seed 1000 --episodes 2 --out videos
    socnav-render --model runs/cd-sarl --env LargeCircle --human-model diverse --seed 1003 \\
                  --out videos --camera follow --size 800x600 --fps 8
    socnav-render --replay videos/DenseSquare_orca_seed1000_collision.npz --out videos

Each episode is run once, saved as a trajectory (.npz, replayable without the
policy) and rendered from it, so a video never needs the policy again. Files are
named ``<env>_<policy>_seed<seed>_<outcome>.mp4``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from socnav_mj.cli.common import (
    MODEL_HELP,
    Parser,
    add_goal_horizon,
    check_episode_seeds,
    check_kinematics,
    do_not_apply,
    env_name_from_id,
    finite_float,
    nonempty,
    one_line_errors,
    refuse_with_replay,
    seed_arg,
)
from socnav_mj.errors import ConfigError
from socnav_mj.files import (
    atomic_output,
    check_writable_dir,
    check_writable_file,
    folders_undone_on_error,
)
from socnav_mj.types import CrowdMix

if TYPE_CHECKING:
    from socnav_mj.trajectory import Trajectory

# What imageio writes as a still image through Pillow (TIFF would go through its deprecated
# tifffile); the writer picks the format by the name, so another extension would fail only
# after the frame was rendered.
STILL_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".webp")
EPISODE_OPTIONS = ("model", "env", "human_model", "seed", "episodes", "scene", "goal_horizon")
"""Options that choose a new episode, none of which a --replay takes."""
SCENE_STILL_IGNORES = ("policy", "model", "env", "human_model", "seed", "episodes", "out")
"""Options a --scene --still preview has no use for: it draws the scene, not an episode."""


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-render", description=__doc__.split("\n")[0])
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--policy", type=nonempty, help="orca (default), or with --model the expected kind"
    )
    src.add_argument(
        "--replay", type=nonempty, metavar="NPZ", help="render a saved trajectory instead"
    )
    p.add_argument(
        "--model",
        type=nonempty,
        metavar="DIR",
        help=MODEL_HELP,
    )
    p.add_argument("--env", type=nonempty, help="environment id or name (default SimpleCircle)")
    p.add_argument("--human-model", choices=[m.value for m in CrowdMix])
    p.add_argument("--seed", type=seed_arg, help="the first episode's seed (default 1000)")
    p.add_argument("--episodes", type=int, help="seeds SEED .. SEED + K - 1 (default 1)")
    p.add_argument("--out", type=nonempty, help="output directory for videos")
    p.add_argument("--camera", choices=["top", "follow"], default="top")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (even numbers)")
    p.add_argument("--fps", type=int, default=8, help="frames per second (4 = real time)")
    p.add_argument(
        "--scene", type=nonempty, help="an MJCF scene (path or packaged name) for the env"
    )
    p.add_argument(
        "--still",
        metavar="PNG",
        help="write one image (PNG, JPEG, ...) instead of a video: the --scene preview, or "
        "the frame of --replay at --time",
    )
    p.add_argument(
        "--draw-lidar",
        action="store_true",
        help="draw the robot's lidar beams in the top view (new episodes record the scan)",
    )
    p.add_argument(
        "--time", type=finite_float, help="with --replay --still: seconds into the episode"
    )
    add_goal_horizon(p)
    return p


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco
    args = build_parser().parse_args(argv)
    from socnav_mj import trajectory
    from socnav_mj.recording import video as render

    # every check first (options, then the inputs, then the output), so bad input is one
    # line before any rendering or episode and before an output folder is made
    width, height = render.parse_size(args.size)
    refuse_with_replay(args, EPISODE_OPTIONS, "renders")
    refuse_with_scene_still(args)
    args.env = args.env or "SimpleCircle"
    args.seed = 1000 if args.seed is None else args.seed
    args.episodes = 1 if args.episodes is None else args.episodes
    if not 1 <= args.fps <= 60:
        raise ConfigError(f"--fps must be in 1..60, got {args.fps}")
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    check_episode_seeds(args.seed, args.episodes)
    if args.time is not None and (args.replay is None or args.still is None):
        raise ConfigError("--time picks the frame of a --still from a --replay: give both")
    if args.still is None and args.out is None:
        raise ConfigError("--out DIR is required for videos (or --still FILE for an image)")
    if args.draw_lidar and args.camera != "top":
        raise ConfigError(
            f"--draw-lidar draws the beams in the top view: leave --camera {args.camera} out"
        )
    traj = None if args.replay is None else trajectory.load(args.replay)
    if traj is not None and args.draw_lidar and "lidar" not in traj.extras:
        raise ConfigError(
            f"--draw-lidar: {args.replay} holds no lidar scan; record the episode with the "
            "lidar on (socnav-render --draw-lidar, or sensors.lidar.enabled)"
        )
    if args.still is not None:
        return still(args, traj, render, width, height)
    out = Path(args.out)

    def video(traj, name: str, title: str) -> Path:
        frames = render.replay_frames(
            traj, width=width, height=height, camera=args.camera, title=title,
            draw_lidar=args.draw_lidar,
        )  # fmt: skip
        return render.write_video(frames, out / f"{name}.mp4", fps=args.fps)

    if traj is not None:
        check_writable_dir(out, "--out")
        name = Path(args.replay).stem
        print(f"wrote {video(traj, name, name)}")
        return 0
    from socnav_mj.evaluation import EvalTask
    from socnav_mj.policies.factory import policy_factory
    from socnav_mj.recording import run_episode

    updates: dict = {"scene": args.scene} if args.scene else {}
    if args.draw_lidar:
        updates["sensors"] = {"lidar": {"enabled": True}}
    task = EvalTask(env_name_from_id(args.env), args.human_model, updates)
    task.validate()
    policy = policy_factory(args.policy, args.model, args.goal_horizon)()
    task = check_kinematics([policy], task)
    with folders_undone_on_error(out):
        check_writable_dir(out, "--out")
        env = task.make_env()
        env.reset(seed=args.seed)  # a scene with no room for the crowd: one line, no --out
    for seed in range(args.seed, args.seed + args.episodes):
        traj = run_episode(env, policy, seed)
        traj.meta["policy"] = policy.name
        name = trajectory.file_stem(task.env_name, policy.name, seed, traj.outcome)
        traj.save(out / f"{name}.npz")
        path = video(traj, name, f"{task.label}  {policy.name}  seed {seed}")
        print(f"wrote {path} ({traj.n_steps} steps, {traj.outcome})")
    return 0


def refuse_with_scene_still(args: argparse.Namespace) -> None:
    """A ``--scene --still`` preview draws the scene alone: options for an episode beside it
    would be ignored, so they are a one-line error (checked before defaults fill them in)."""
    if args.still is None or args.replay is not None or args.scene is None:
        return
    given = [f"--{k.replace('_', '-')}" for k in SCENE_STILL_IGNORES if getattr(args, k)]
    given += ["--goal-horizon"] * (args.goal_horizon is not None)
    given += ["--draw-lidar"] * args.draw_lidar
    if given:
        raise ConfigError(
            f"--scene --still draws the scene, not an episode: {do_not_apply(given)} "
            "(render an episode with --out DIR, then one frame with --replay NPZ --still PNG)"
        )


def still(
    args: argparse.Namespace, traj: Trajectory | None, render: ModuleType, width: int, height: int
) -> int:
    """``--still``: one frame of a replay at ``--time`` (default: half way), or a scene."""
    if traj is None:
        if args.scene is None:
            raise ConfigError("--still needs --scene PATH (or --replay NPZ)")
        from socnav_mj.world.scene import Scene, scene_path

        scene = Scene.load(scene_path(args.scene))
        check_writable_file(args.still, "--still", STILL_SUFFIXES)
        print(f"wrote {render.scene_still(scene, args.still, width=width, height=height)}")
        return 0
    import imageio.v3 as iio

    if args.time is not None and not 0 <= args.time <= traj.duration:  # before round(): inf
        raise ConfigError(f"--time must be within 0..{traj.duration:.2f} s, got {args.time:g}")
    t = traj.n_steps // 2 if args.time is None else round(args.time / traj.dt)
    check_writable_file(args.still, "--still", STILL_SUFFIXES)
    frames = render.replay_frames(
        traj,
        width=width,
        height=height,
        camera=args.camera,
        title=Path(args.replay).stem,
        draw_lidar=args.draw_lidar,
    )
    try:
        for _ in range(t):
            next(frames)
        with atomic_output(args.still) as tmp:
            iio.imwrite(tmp, next(frames))
    finally:
        frames.close()
    print(f"wrote {args.still}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
