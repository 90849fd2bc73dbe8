"""Videos, replays and figures (skipped cleanly without a GL backend)."""

import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from socnav_mj import trajectory
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import SocNavError
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.recording import Recorder, run_episode


@pytest.fixture(scope="module")
def traj():
    return run_episode(
        Recorder(SocNavEnv("SimpleCircle", human_model="diverse")), OrcaRobotPolicy(), 1000
    )


@pytest.fixture(scope="module")
def gl():
    from socnav_mj.recording import video as render

    env = SocNavEnv("SimpleCircle", render_mode="rgb_array")
    env.reset(seed=0)
    try:
        env.render()
    except SocNavError as exc:
        pytest.skip(f"no GL backend here: {exc}")
    env.close()
    return render


def yellow_centroid(frame):
    m = (frame[..., 0] > 200) & (frame[..., 1] > 150) & (frame[..., 2] < 90)
    ys, xs = np.nonzero(m)
    return np.array([xs.mean(), ys.mean()]), m.sum()


def test_trajectory_round_trip_without_mujoco(tmp_path, traj):
    path = traj.save(tmp_path / "t.npz")
    code = (
        "import sys; from socnav_mj.trajectory import load; "
        f"t = load({str(path)!r}); assert 'mujoco' not in sys.modules; print(t.n_steps)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout) == traj.n_steps
    back = trajectory.load(path)
    for k in ("robot_pos", "human_pos", "human_vel", "d_min", "human_models", "standing"):
        np.testing.assert_array_equal(getattr(back, k), getattr(traj, k))
    assert back.outcome == traj.outcome and back.meta["config"]["name"] == "SimpleCircle"
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(SocNavError, match="not a socnav_mj trajectory"):
        trajectory.load(tmp_path / "bad.npz")


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("human_pos", np.nan, "human_pos holds NaN or infinite values"),
        ("human_models", 9, r"human_models holds codes other than \[0, 1\]"),
        ("human_radii", -0.3, "radii must be positive"),
    ],
)
def test_a_file_with_impossible_values_is_refused_on_load(tmp_path, traj, field, value, message):
    """They loaded, then crashed a replay (PIL's NaN to int, 'not a valid HumanModel') or
    drew discs of negative radius."""
    import dataclasses

    bad = getattr(traj, field).copy()
    bad.flat[-1] = value
    path = dataclasses.replace(traj, **{field: bad}).save(tmp_path / "bad.npz")
    with pytest.raises(SocNavError, match=message):
        trajectory.load(path)
    (tmp_path / "video.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42")  # no npz at all
    with pytest.raises(SocNavError, match=r"not a socnav_mj trajectory file \(not an .npz"):
        trajectory.load(tmp_path / "video.mp4")


def test_replay_puts_bodies_where_they_were(gl, traj):
    frames = gl.replay_frames(traj, width=320, height=240)
    first = next(frames)
    assert first.shape == (240, 320, 3)
    frames.close()
    # replaying sets the world to the recorded state: the robot's pixel is its recorded place
    from socnav_mj.config import PhysicsConfig
    from socnav_mj.world import build_world

    world = build_world(traj.n_humans, PhysicsConfig())
    r = gl.SceneRenderer(world, width=320, height=240, extent=5.0)
    states = list(gl.frame_states(traj))
    for t in (0, traj.n_steps // 2, traj.n_steps):
        world.state.reset(
            np.vstack([traj.robot_pos[t], traj.human_pos[t]]),
            np.append(traj.robot_radius, traj.human_radii),
            np.ones(traj.n_humans + 1, bool),
        )
        img = r.render(states[t], goal=traj.robot_goal, radii=traj.human_radii)
        c, _ = yellow_centroid(img)
        np.testing.assert_allclose(c, r.to_pixels(traj.robot_pos[t]), atol=3.0)
    r.close()


def test_video_has_expected_frames_and_moves_toward_goal(gl, traj, tmp_path):
    path = gl.write_video(gl.replay_frames(traj, width=320, height=240), tmp_path / "v.mp4")
    frames = np.stack(list(iio.imiter(path)))
    assert frames.shape == (traj.n_steps + 1, 240, 320, 3)
    assert all(f.std() > 5 for f in frames[::5])  # not blank
    # the robot (yellow) and its goal (green) are in the picture in every frame
    r, g, b = (frames[..., i].astype(int) for i in range(3))
    assert ((r > 200) & (g > 150) & (b < 90)).sum(axis=(1, 2)).min() > 30
    assert ((g > 150) & (r < 100) & (b < 120)).sum(axis=(1, 2)).min() > 10
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5  # changes
    (y0, _), (y1, _) = yellow_centroid(frames[0]), yellow_centroid(frames[-1])
    assert y1[1] < y0[1] - 50  # the robot rose toward its goal at the top of the picture


def test_render_cli_names_files_and_rejects_bad_sizes(gl, tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "socnav_mj.cli.render",
            "--policy",
            "orca",
            "--env",
            "SimpleCircle",
            "--seed",
            "1000",
            "--out",
            str(tmp_path),
            "--size",
            "320x240",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "SimpleCircle_orca_seed1000_success.mp4").exists()
    assert (tmp_path / "SimpleCircle_orca_seed1000_success.npz").exists()
    r = subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.render", "--out", str(tmp_path), "--size", "321x240"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "even" in r.stderr


def test_heatmap_has_80_cells_of_real_planner_values(tmp_path, staged):
    import torch

    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner
    from socnav_mj.recording.figures import value_grid, value_heatmap

    torch.manual_seed(0)
    env = SocNavEnv("SimpleCircle")
    obs, _ = env.reset(seed=1000)
    values = [
        Planner(make_network("sarl")).evaluate(obs, env.predict_humans())[0] for _ in range(2)
    ]
    assert np.all(np.isfinite(values[0])) and not np.allclose(values[0], values[1])
    out, cells = value_heatmap([("A", values[0]), ("B", values[1])], tmp_path / "hm.png")
    assert cells == [80, 80] and out.stat().st_size > 10_000
    g = value_grid(values[0])
    assert g.shape == (16, 5) and g[4, 4] == values[0][1 + 4 * 5 + 4]


def test_trajectory_figure(tmp_path, traj):
    from socnav_mj.recording.figures import trajectory_figure

    out = trajectory_figure(traj, tmp_path / "traj.png")
    assert out.stat().st_size > 10_000


def test_a_trajectory_figure_shows_a_goal_the_episode_never_neared(tmp_path, traj):
    """The axes came from the recorded positions alone: an episode that ended early left
    its goal star outside them."""
    import dataclasses

    import imageio.v3 as iio

    from socnav_mj.recording.figures import trajectory_figure

    def green_star(t):
        img = iio.imread(trajectory_figure(t, tmp_path / "f.png")).astype(int)
        return ((img[..., 1] > 100) & (img[..., 0] < 60) & (img[..., 2] < 60)).sum()

    far = float(np.abs(np.concatenate([traj.robot_pos, traj.human_pos.reshape(-1, 2)])).max())
    assert green_star(traj) > 20
    assert green_star(dataclasses.replace(traj, robot_goal=np.array([0.0, far + 3.0]))) > 20


def test_trajectory_figures_draw_the_last_state_and_exact_times():
    from socnav_mj.recording.figures import disc_steps

    assert disc_steps(79, 0.25, 1.0) == [
        0,
        4,
        8,
        12,
        16,
        20,
        24,
        28,
        32,
        36,
        40,
        44,
        48,
        52,
        56,
        60,
        64,
        68,
        72,
        76,
        79,
    ]
    assert disc_steps(8, 0.25, 1.0) == [0, 4, 8]
    assert [f"{t * 0.25:g}" for t in disc_steps(7, 0.25, 0.5)] == ["0", "0.5", "1", "1.5", "1.75"]


def _grey(image: np.ndarray) -> np.ndarray:
    """Pixels of the figures' obstacle grey (#9a9a9a)."""
    return np.all(np.abs(image[..., :3].astype(int) - 0x9A) <= 3, axis=-1)


def test_trajectory_figure_draws_the_scene(tmp_path):
    """Doorway's six walls in grey, at the data coordinates of their centres; none in an
    open arena."""
    from socnav_mj.recording.figures import _scene_obstacles, trajectory_figure

    env = SocNavEnv("Doorway", n_humans=1)
    walled = run_episode(Recorder(env), OrcaRobotPolicy(), 0)
    walls = _scene_obstacles(walled)
    assert sorted(o.name for o in walls) == sorted(o.name for o in env.obstacles)
    image = iio.imread(trajectory_figure(walled, tmp_path / "door.png"))
    assert _grey(image).mean() > 0.02
    open_arena = run_episode(Recorder(SocNavEnv("SimpleCircle", n_humans=1)), OrcaRobotPolicy(), 0)
    assert _scene_obstacles(open_arena) == []
    share = _grey(iio.imread(trajectory_figure(open_arena, tmp_path / "open.png"))).mean()
    assert share < 0.002  # antialiased text only


def test_figure_cli_takes_env_overrides(tmp_path):
    import subprocess
    import sys

    def figure(*extra):
        args = ["trajectory", "--policy", "orca", "--env", "LargeSquare", *extra]
        return subprocess.run(
            [sys.executable, "-m", "socnav_mj.cli.figure", *args],
            capture_output=True,
            text=True,
        )

    ok = figure("--set", "scenario.n_humans=1", "--out", str(tmp_path / "one.png"))
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "one.png").stat().st_size > 10_000
    bad = figure("--set", "scenario.n_humanz=1", "--out", str(tmp_path / "bad.png"))
    assert bad.returncode == 2 and "did you mean 'scenario.n_humans'" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad.png").exists()


def test_eval_saves_videos_of_collisions_and_every_nth(gl, tmp_path):
    from socnav_mj.evaluation import EvalTask, VideoPlan, evaluate

    plan = VideoPlan(str(tmp_path), every=2, first_seed=1000)
    assert plan.wants(1000, "success") and not plan.wants(1001, "success")
    assert plan.wants(1001, "collision")
    res = evaluate(
        [EvalTask("DenseCircle", "diverse")],
        OrcaRobotPolicy,
        episodes=3,
        seed=1000,
        videos=plan,
        progress=False,
    )
    eps = res["episodes"]["DenseCircle/diverse"]
    expected = {
        f"DenseCircle_orca_seed{e['seed']}_{e['outcome']}.mp4"
        for e in eps
        if (e["seed"] - 1000) % 2 == 0 or e["outcome"] == "collision"
    }
    assert {p.name for p in tmp_path.glob("*.mp4")} == expected
    recordings = sorted(tmp_path.glob("*.npz"))
    assert len(recordings) == len(expected)  # each video's recording names its policy
    assert all(trajectory.load(p).meta["policy"] == "orca" for p in recordings)


def test_lidar_beams_are_drawn_from_the_recorded_scan(gl, traj):
    lidar = {"sensors": {"lidar": {"enabled": True, "beams": 90}}}
    scanned = run_episode(Recorder(SocNavEnv("SimpleCircle", config=lidar)), OrcaRobotPolicy(), 7)
    assert scanned.extras["lidar"].shape == (scanned.n_steps + 1, 90)
    plain = next(gl.replay_frames(scanned, width=320, height=240))
    drawn = next(gl.replay_frames(scanned, width=320, height=240, draw_lidar=True))
    changed = np.any(plain != drawn, axis=-1)
    assert changed.sum() > 500  # beams and hit dots
    reddish = (drawn[..., 0].astype(int) - drawn[..., 2]) > 60
    assert (changed & reddish).sum() > 20  # the hit dots
    with pytest.raises(SocNavError, match="holds no lidar scan"):
        next(gl.replay_frames(traj, draw_lidar=True))


def test_learning_curves_of_shipped_models_and_of_runs(tmp_path):
    """A shipped model keeps val.csv only: the figure is its validation panel alone (it
    used to draw an empty training panel beside it); a run with train.csv gets both; a
    folder with neither is a one-line error."""
    import imageio.v3 as iio

    from socnav_mj.errors import ConfigError
    from socnav_mj.policies.checkpoint import shipped_models_dir
    from socnav_mj.recording.curves import plot_runs

    shipped = shipped_models_dir() / "cd-sarl"
    one = iio.imread(plot_runs([shipped], tmp_path / "one.png"))
    run = tmp_path / "run"
    run.mkdir()
    (run / "val.csv").write_text((shipped / "val.csv").read_text())
    rows = ["episode,outcome"] + [f"{i},{'success' if i % 3 else 'timeout'}" for i in range(400)]
    (run / "train.csv").write_text("\n".join(rows) + "\n")
    two = iio.imread(plot_runs([run, shipped], tmp_path / "two.png"))
    assert one.shape[1] == 660 and two.shape[1] == 1210  # 6 and 11 inches at 110 dpi
    with pytest.raises(ConfigError, match="holds no val.csv or train.csv"):
        plot_runs([tmp_path], tmp_path / "none.png")
    assert not (tmp_path / "none.png").exists()
