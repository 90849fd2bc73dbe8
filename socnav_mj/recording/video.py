"""Videos and stills: frames of a recorded Trajectory replayed in a fresh world, written
atomically as H.264 mp4 or PNG (imageio)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from socnav_mj.errors import ConfigError
from socnav_mj.files import atomic_output
from socnav_mj.world.rays import beam_angles
from socnav_mj.world.render import TRAIL_STEPS, FrameState, SceneRenderer, scenario_extent


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' -> (640, 480); even sizes only (H.264 needs them)."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--size must look like 640x480, got {text!r}") from None
    if w < 16 or h < 16 or w > 1920 or h > 1080 or w % 2 or h % 2:
        raise ConfigError(f"--size {text}: width and height must be even, 16..1920 x 16..1080")
    return w, h


def frame_states(traj, *, attention: bool = True, lidar: bool = False) -> Iterator[FrameState]:
    """One FrameState per recorded state (T + 1) of a Trajectory; with ``lidar`` each carries
    the recorded scan (a trajectory recorded without one is a one-line error)."""
    att = traj.extras.get("attention") if attention else None
    scan = None
    if lidar:
        if "lidar" not in traj.extras:
            raise ConfigError(
                "this trajectory holds no lidar scan: record the episode with the lidar on "
                "(socnav-render --draw-lidar, or sensors.lidar.enabled)"
            )
        cfg = traj.meta["config"]["sensors"]["lidar"]
        scans = traj.extras["lidar"]
        # the beams' world angle offset at each scan (files from before it: world +x)
        reference = traj.extras.get("lidar_reference", np.zeros(len(scans)))
        scan = (beam_angles(cfg["beams"], cfg["fov_deg"]), scans, cfg["range"], reference)
    for t in range(traj.n_steps + 1):
        lo = max(0, t - TRAIL_STEPS + 1)
        a = None
        if att is not None and len(att):
            a = att[min(t, len(att) - 1)]
        yield FrameState(
            traj.robot_pos[t],
            traj.human_pos[t],
            traj.human_models,
            traj.standing[t],
            t * traj.dt,
            traj.robot_pos[lo : t + 1],
            traj.human_pos[lo : t + 1],
            a,
            None if scan is None else (scan[0] + scan[3][t], scan[1][t], scan[2]),
        )


def replay_frames(
    traj,
    *,
    width: int = 640,
    height: int = 480,
    camera: str = "top",
    title: str = "",
    draw_lidar: bool = False,
) -> Iterator[np.ndarray]:
    """Frames of a recorded trajectory, rebuilt in a fresh world (no policy needed)."""
    from socnav_mj.config import PhysicsConfig
    from socnav_mj.world import build_world

    n = traj.n_humans
    scene = None
    if traj.meta.get("scene_xml"):
        from socnav_mj.world.scene import Scene

        scene = Scene.from_string(traj.meta["scene_xml"])
    world = build_world(n, PhysicsConfig(), arena=scene.spec if scene else None)
    radii = np.append(traj.robot_radius, traj.human_radii)
    pos = np.vstack([traj.robot_pos[0], traj.human_pos[0]])
    world.state.reset(pos, radii, np.ones(n + 1, dtype=bool))
    extent = scenario_extent(
        traj.human_pos[0],
        traj.human_goals,
        [traj.robot_start, traj.robot_goal],
        scene.obstacles() if scene else (),
    )
    renderer = SceneRenderer(world, width=width, height=height, camera=camera, extent=extent)
    try:
        for s in frame_states(traj, lidar=draw_lidar):
            world.state.place(np.vstack([s.robot, s.humans]))
            yield renderer.render(s, goal=traj.robot_goal, radii=traj.human_radii, title=title)
    finally:
        renderer.close()


def write_video(frames: Iterable[np.ndarray], path: str | os.PathLike, *, fps: int = 8) -> Path:
    """Encode frames to an H.264 mp4, atomically."""
    import imageio.v2 as imageio

    with atomic_output(path) as tmp:
        writer = imageio.get_writer(
            tmp, fps=fps, codec="libx264", quality=7, macro_block_size=1, ffmpeg_log_level="error"
        )
        try:
            for f in frames:
                writer.append_data(f)
        finally:
            writer.close()
    return Path(path)


def scene_still(scene, out: str | os.PathLike, *, width: int = 640, height: int = 480) -> Path:
    """A top-down PNG of a scene (obstacles, robot start and goal sites) with no crowd; a
    scene without those sites leaves the robot's start and goal to the env, and the still
    draws neither."""
    import imageio.v3 as iio

    from socnav_mj.config import AGENT_RADIUS, PhysicsConfig
    from socnav_mj.world import build_world

    world = build_world(0, PhysicsConfig(), arena=scene.spec)
    start, goal = scene.site("robot_start"), scene.site("robot_goal")
    sited = [p for p in (start, goal) if p is not None]
    robot_visible = start is not None
    start = np.zeros(2) if start is None else start
    world.state.reset(start[None], np.array([AGENT_RADIUS]), np.ones(1, dtype=bool))
    pts = sited + [o.polygon() for o in scene.obstacles()] or [np.full(2, 5.0)]  # 10 m
    extent = 1.05 * max(float(np.abs(p).max()) for p in pts) + 0.5
    renderer = SceneRenderer(world, width=width, height=height, extent=extent)
    try:
        s = FrameState(
            start,
            np.zeros((0, 2)),
            np.zeros(0, np.int8),
            np.zeros(0, bool),
            0.0,
            start[None],
            np.zeros((1, 0, 2)),
        )
        frame = renderer.render(
            s,
            goal=goal,
            radii=np.zeros(0),
            title=Path(scene.source).name,
            robot_visible=robot_visible,
        )
    finally:
        renderer.close()
    with atomic_output(out) as tmp:
        iio.imwrite(tmp, frame)
    return Path(out)
