"""Bad input to ``socnav-render`` and ``socnav-figure`` is refused in one line (or by
argparse, naming the option) with exit status 2, before any episode, rendering or figure,
and leaves no file behind."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from socnav_mj import trajectory as tr
from socnav_mj.cli import figure, render
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.recording import Recorder, run_episode


@pytest.fixture(scope="module")
def replay(tmp_path_factory) -> Path:
    """One short recorded ORCA episode (no rendering), plus a truncated copy beside it."""
    folder = tmp_path_factory.mktemp("replay")
    traj = run_episode(Recorder(SocNavEnv("SimpleCircle")), OrcaRobotPolicy(), 1000)
    path = traj.save(folder / "X.npz")
    (folder / "trunc.npz").write_bytes(path.read_bytes()[:500])
    return path


@pytest.fixture(scope="module")
def unicycle_model(tmp_path_factory) -> Path:
    """The shipped cd-sarl weights, declared a unicycle policy."""
    import torch

    from socnav_mj.policies.checkpoint import resolve_model_path

    blob = torch.load(resolve_model_path("cd-sarl"), map_location="cpu", weights_only=True)
    blob["meta"]["planner"]["kinematics"] = "unicycle"
    blob["meta"]["name"] = "U-SARL"
    path = tmp_path_factory.mktemp("unicycle") / "u.pt"
    torch.save(blob, path)
    return path


@pytest.fixture
def no_work(monkeypatch):
    """Any episode, env, frame or figure is a test failure: bad input must stop before."""

    def forbidden(*args, **kwargs):
        raise AssertionError("work began before the input was checked")

    import socnav_mj.recording
    import socnav_mj.recording.figures
    import socnav_mj.recording.video
    from socnav_mj.evaluation import EvalTask

    for name in ("replay_frames", "scene_still", "write_video"):
        monkeypatch.setattr(socnav_mj.recording.video, name, forbidden)
    for name in ("value_heatmap", "trajectory_figure"):
        monkeypatch.setattr(socnav_mj.recording.figures, name, forbidden)
    monkeypatch.setattr(socnav_mj.recording, "run_episode", forbidden)
    monkeypatch.setattr(EvalTask, "make_env", forbidden)


def files(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*"))


def refused(main, argv: list[str], folder: Path, capsys) -> str:
    """Run ``main(argv)``; it must exit with 2 and leave ``folder`` as it was. Returns stderr."""
    before = files(folder)
    with pytest.raises(SystemExit) as exit_:
        main([str(a) for a in argv])
    assert exit_.value.code == 2
    assert files(folder) == before, "a file or folder was created"
    return capsys.readouterr().err


def one_line(main, argv: list[str], folder: Path, capsys) -> str:
    err = refused(main, argv, folder, capsys)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def by_argparse(main, argv: list[str], folder: Path, capsys, option: str) -> None:
    err = refused(main, argv, folder, capsys)
    assert f"argument {option}" in err, err
    assert "Traceback" not in err


# --- socnav-render ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--policy", "orca", "--seed", "-1", "--episodes", "1", "--out", "{d}/vids"], "--seed"),
        (["--seed", "x", "--out", "{d}/vids"], "--seed"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "nan"], "--time"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "inf"], "--time"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "-inf"], "--time"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "soon"], "--time"),
        (["--model", "cd-sarl", "--goal-horizon", "0", "--out", "{d}/vids"], "--goal-horizon"),
        (["--model", "cd-sarl", "--goal-horizon", "nan", "--out", "{d}/vids"], "--goal-horizon"),
        (["--fps", "8.5", "--out", "{d}/vids"], "--fps"),
        (["--episodes", "two", "--out", "{d}/vids"], "--episodes"),
        (["--policy", "", "--out", "{d}/vids"], "--policy"),
        (["--model", "", "--out", "{d}/vids"], "--model"),
        (["--replay", "", "--out", "{d}/vids"], "--replay"),
        (["--scene", "", "--still", "{d}/s.png"], "--scene"),
        (["--env", "", "--out", "{d}/vids"], "--env"),
        (["--out", ""], "--out"),
        (["--camera", "side", "--out", "{d}/vids"], "--camera"),
    ],
)
def test_render_refuses_bad_option_values(argv, option, tmp_path, replay, no_work, capsys):
    argv = [a.format(d=tmp_path, x=replay) for a in argv]
    by_argparse(render.main, argv, tmp_path, capsys, option)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--replay", "{t}", "--still", "{d}/r.png"], "not a socnav_mj trajectory file"),
        (["--replay", "{t}", "--out", "{d}/v"], "not a socnav_mj trajectory file"),
        (["--replay", "{d}/missing.npz", "--out", "{d}/v"], "not a socnav_mj trajectory file"),
        (["--replay", "{d}", "--out", "{d}/v"], "not a socnav_mj trajectory file"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "-1"], "--time must be within"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "1000"], "--time must be within"),
        (["--replay", "{x}", "--still", "{d}/r.png", "--time", "1e308"], "--time must be within"),
        (["--time", "3", "--out", "{d}/v"], "--time picks the frame"),
        (["--replay", "{x}", "--time", "1", "--out", "{d}/v"], "--time picks the frame"),
        (["--scene", "doorway", "--still", "{d}/st.txt"], "unsupported file type ('.txt')"),
        (["--scene", "doorway", "--still", "{d}/st"], "unsupported file type (no extension)"),
        (["--replay", "{x}", "--still", "{d}/r.mp4"], "unsupported file type ('.mp4')"),
        (["--scene", "doorway", "--still", "{d}/adir"], "is a directory"),
        (["--replay", "{x}", "--still", ""], "--still needs a file name"),
        (["--scene", "no-such-scene", "--still", "{d}/s.png"], "does not exist"),
        (["--still", "{d}/s.png"], "--still needs --scene"),
        (["--scene", "no-such-scene", "--out", "{d}/v"], "does not exist"),
        (["--out", "{d}/afile"], "cannot write into"),
        (["--replay", "{x}", "--out", "{d}/afile"], "cannot write into"),
        (["--replay", "{x}", "--out", "{d}/v", "--draw-lidar"], "holds no lidar scan"),
        (  # drew no beams and exited 0
            ["--replay", "{x}", "--out", "{d}/v", "--draw-lidar", "--camera", "follow"],
            "--draw-lidar draws the beams in the top view",
        ),
        (["--replay", "{x}", "--out", "{d}/v", "--model", "cd-sarl"], "--model does not apply"),
        (
            ["--replay", "{x}", "--still", "{d}/r.png", "--seed", "5", "--env", "LargeCircle"],
            "--env, --seed do not apply",
        ),
        (
            ["--scene", "doorway", "--still", "{d}/s.png", "--policy", "orca", "--seed", "3"],
            "--policy, --seed do not apply",
        ),
        (
            ["--scene", "doorway", "--still", "{d}/s.png", "--draw-lidar"],
            "--draw-lidar does not apply",
        ),
        (["--policy", "bogus", "--out", "{d}/v"], "unknown policy"),
        (["--model", "no-such-model", "--out", "{d}/v"], "no model at"),
        (["--env", "Nowhere", "--out", "{d}/v"], "unknown environment"),
        (["--goal-horizon", "8", "--out", "{d}/v"], "--goal-horizon applies to trained models"),
        (["--fps", "0", "--out", "{d}/v"], "--fps must be in 1..60"),
        (["--fps", "-8", "--out", "{d}/v"], "--fps must be in 1..60"),
        (["--episodes", "0", "--out", "{d}/v"], "--episodes must be >= 1"),
        (["--episodes", "-2", "--out", "{d}/v"], "--episodes must be >= 1"),
        (["--size", "0x0", "--out", "{d}/v"], "--size"),
        (["--size", "640x", "--out", "{d}/v"], "--size"),
        (["--size", "", "--out", "{d}/v"], "--size"),
        ([], "--out DIR is required"),
    ],
)
def test_render_refuses_bad_input_in_one_line(argv, message, tmp_path, replay, no_work, capsys):
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("keep me")
    argv = [a.format(d=tmp_path, x=replay, t=replay.parent / "trunc.npz") for a in argv]
    assert message in one_line(render.main, argv, tmp_path, capsys)
    assert (tmp_path / "afile").read_text() == "keep me"


def test_still_suffixes_are_what_imageio_writes(tmp_path):
    """Every extension --still accepts really is written as an image by imageio."""
    import imageio.v3 as iio

    frame = np.zeros((32, 48, 3), np.uint8)
    frame[8:24, 8:40] = (250, 200, 30)
    for suffix in render.STILL_SUFFIXES:
        path = tmp_path / f"still{suffix}"
        iio.imwrite(path, frame)
        assert iio.imread(path).shape[-3:-1] == (32, 48), suffix  # a GIF reads as frames


# --- socnav-figure ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, option",
    [
        (["trajectory", "--policy", "orca", "--seed", "-3", "--out", "{d}/t.png"], "--seed"),
        (["heatmap", "--models", "cd-sarl", "--seed", "-1", "--out", "{d}/h.png"], "--seed"),
        (["heatmap", "--models", "cd-sarl", "--seed", "1e3", "--out", "{d}/h.png"], "--seed"),
        (["heatmap", "--models", "cd-sarl", "--time", "nan", "--out", "{d}/h.png"], "--time"),
        (["heatmap", "--models", "cd-sarl", "--time", "inf", "--out", "{d}/h.png"], "--time"),
        (["heatmap", "--models", "cd-sarl", "--time", "x", "--out", "{d}/h.png"], "--time"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--every", "nan"], "--every"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--every", "inf"], "--every"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--every", "0"], "--every"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--every", "-1"], "--every"),
        (["heatmap", "--models", "cd-sarl", "--goal-horizon", "0", "--out", "{d}/h.png"],
         "--goal-horizon"),
        (["heatmap", "--models", "cd-sarl", "--goal-horizon", "-inf", "--out", "{d}/h.png"],
         "--goal-horizon"),
        (["heatmap", "--models", "", "--out", "{d}/h.png"], "--models"),
        (["heatmap", "--models", "cd-sarl", "--labels", "", "--out", "{d}/h.png"], "--labels"),
        (["trajectory", "--replay", "", "--out", "{d}/t.png"], "--replay"),
        (["trajectory", "--policy", "", "--out", "{d}/t.png"], "--policy"),
        (["trajectory", "--model", "", "--out", "{d}/t.png"], "--model"),
        (["trajectory", "--env", "", "--out", "{d}/t.png"], "--env"),
        (["heatmap", "--models", "cd-sarl", "--human-model", "x", "--out", "{d}/h.png"],
         "--human-model"),
    ],
)  # fmt: skip
def test_figure_refuses_bad_option_values(argv, option, tmp_path, replay, no_work, capsys):
    argv = [a.format(d=tmp_path, x=replay) for a in argv]
    by_argparse(figure.main, argv, tmp_path, capsys, option)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["trajectory", "--replay", "{t}", "--out", "{d}/t.png"],
         "not a socnav_mj trajectory file"),
        (["trajectory", "--replay", "{d}/missing.npz", "--out", "{d}/t.png"],
         "not a socnav_mj trajectory file"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.txt"], "unsupported file type"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t"], "unsupported file type"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/adir"], "is a directory"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--policy", "orca"],
         "--policy does not apply"),
        (["trajectory", "--replay", "{x}", "--out", "{d}/t.png", "--set", "time_limit=5"],
         "--set does not apply"),
        (["trajectory", "--replay", "{x}", "--out", ""], "--out needs a file name"),
        (["trajectory", "--policy", "orca", "--out", "{d}/t.txt"], "unsupported file type"),
        (["trajectory", "--policy", "bogus", "--out", "{d}/t.png"], "unknown policy"),
        (["trajectory", "--goal-horizon", "8", "--out", "{d}/t.png"],
         "--goal-horizon applies to trained models"),
        (["trajectory", "--model", "cd-sarl", "--set", "robot.kinematics=unicycle",
          "--out", "{d}/t.png"], "drives a holonomic robot, the env's robot is unicycle"),
        (["trajectory", "--set", "scenario.n_humanz=1", "--out", "{d}/t.png"], "did you mean"),
        (["heatmap", "--models", "cd-sarl", "--out", "{d}/h.txt"], "unsupported file type"),
        (["heatmap", "--models", "cd-sarl", "--out", "{d}/adir"], "is a directory"),
        (["heatmap", "--models", "cd-sarl", "--out", "{d}/j.png"], "j.png.json is a directory"),
        (["heatmap", "--models", "cd-sarl", "--set", "robot.kinematics=unicycle",
          "--out", "{d}/h.png"], "drives a holonomic robot, the env's robot is unicycle"),
        (["heatmap", "--models", "cd-sarl", "{u}", "--out", "{d}/h.png"],
         "different kinematics"),
        (["heatmap", "--models", "cd-sarl", "--time", "-1", "--out", "{d}/h.png"],
         "--time must be >= 0"),
        (["heatmap", "--models", "cd-sarl", "--time", "30", "--out", "{d}/h.png"],
         "past the episode's 25 s time limit"),
        (["heatmap", "--models", "cd-sarl", "--time", "1e308", "--out", "{d}/h.png"],
         "past the episode's"),
        (["heatmap", "--models", "cd-sarl", "bl-sarl", "--labels", "a", "--out", "{d}/h.png"],
         "--labels needs 2 names, got 1"),
        (["heatmap", "--models", "no-such-model", "--out", "{d}/h.png"], "no model at"),
        (["heatmap", "--models", "cd-sarl", "--env", "Nowhere", "--out", "{d}/h.png"],
         "unknown environment"),
    ],
)  # fmt: skip
def test_figure_refuses_bad_input_in_one_line(
    argv, message, tmp_path, replay, unicycle_model, no_work, capsys
):
    (tmp_path / "adir").mkdir()
    (tmp_path / "j.png.json").mkdir()
    subs = {"d": tmp_path, "x": replay, "t": replay.parent / "trunc.npz", "u": unicycle_model}
    argv = [a.format(**subs) for a in argv]
    assert message in one_line(figure.main, argv, tmp_path, capsys)


def test_figure_suffixes_are_what_matplotlib_saves(tmp_path):
    """Every extension --out accepts is saved by matplotlib; .pgf only with its TeX."""
    import shutil

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suffixes = figure.figure_suffixes()
    assert {".png", ".pdf", ".svg", ".jpg"} <= suffixes and ".txt" not in suffixes
    tex = shutil.which(matplotlib.rcParams["pgf.texsystem"])
    assert (".pgf" in suffixes) == (tex is not None)
    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1], [1, 0])
    ax.set_title("t")
    for suffix in sorted(suffixes):
        fig.savefig(tmp_path / f"f{suffix}", dpi=20)
        assert (tmp_path / f"f{suffix}").stat().st_size > 0, suffix
    plt.close(fig)


def test_figure_writes_atomically_and_keeps_the_old_file_on_bad_input(tmp_path, replay, capsys):
    """A good figure replaces the old one with no temp file left; bad input keeps it."""
    out = tmp_path / "t.PDF"  # the writer goes by the name, case aside
    out.write_bytes(b"old")
    bad = ["trajectory", "--replay", str(replay), "--out", str(out), "--every", "nan"]
    with pytest.raises(SystemExit):
        figure.main(bad)
    assert out.read_bytes() == b"old"
    huge = ["trajectory", "--replay", str(replay), "--out", str(out), "--every", "1e308"]
    assert figure.main(huge) == 0
    assert out.read_bytes().startswith(b"%PDF") and files(tmp_path) == [out]
    assert capsys.readouterr().out.strip() == f"wrote {out}"


# --- the replay loader --------------------------------------------------------------------


def test_damaged_replays_are_one_line_config_errors(tmp_path, replay):
    data = replay.read_bytes()
    rng = np.random.default_rng(0)
    damaged = [data[:n] for n in (0, 30, 500, len(data) // 2, len(data) - 1)]
    for _ in range(40):
        b = bytearray(data)
        b[int(rng.integers(len(b)))] ^= int(rng.integers(1, 256))
        damaged.append(bytes(b))
    path = tmp_path / "d.npz"
    for blob in damaged:
        path.write_bytes(blob)
        try:
            tr.load(path)  # a flip in an unused byte (a zip name field) may still load
        except ConfigError as exc:
            assert "not a socnav_mj trajectory file" in str(exc) and "\n" not in str(exc)
    # valid zip and numpy, wrong metadata: the constructor's TypeError is reported too
    z = dict(np.load(replay))
    z["__meta__"] = np.array('{"env_name": "X"}')
    np.savez(path, **z)
    with pytest.raises(ConfigError, match="not a socnav_mj trajectory file"):
        tr.load(path)
    assert math.isclose(tr.load(replay).dt, 0.25)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda z: z.update(human_pos=z["human_pos"][:-1]), "human_pos has shape"),
        (lambda z: z.update(robot_vel=z["robot_vel"][:, :1]), "robot_vel has shape"),
        (lambda z: z.update(actions=z["actions"][1:]), "actions has shape"),
        (lambda z: z.update(human_radii=z["human_radii"][:2]), "has shape"),
        (lambda z: z.update(pair_codes=np.zeros(3, dtype=np.int64)), "pair_steps and pair_codes"),
        (lambda z: z.update(pair_steps=np.array([10**6]), pair_codes=np.array([1])), "outside"),
        (lambda z: z.update(robot_trace=z["robot_trace"][:2]), "robot_trace has shape"),
    ],
)
def test_replay_with_inconsistent_arrays_is_refused_in_one_line(
    edit, message, replay, tmp_path, capsys
):
    """A file whose arrays disagree (edited, or written by other code) fails on load with the
    array named, not deep in a video or figure."""
    z = dict(np.load(replay))
    edit(z)
    path = tmp_path / "x.npz"
    np.savez(path, **z)
    with pytest.raises(ConfigError, match=f"not a socnav_mj trajectory file.*{message}"):
        tr.load(path)
    assert message in one_line(
        render.main, ["--replay", path, "--still", tmp_path / "x.png"], tmp_path, capsys
    )
