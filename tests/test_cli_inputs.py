"""Bad input to socnav-eval, socnav-train and socnav-sweep and to the Python API: one line,
exit status 2, before any work; nothing created or changed on disk."""

import os
import pickle
import re

import gymnasium as gym
import numpy as np
import pytest
import torch

import socnav_mj  # noqa: F401  (registers the ids)
from socnav_mj.cli import eval as eval_cli
from socnav_mj.cli import sweep as sweep_cli
from socnav_mj.cli import train as train_cli
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError, InvalidActionError
from socnav_mj.policies.checkpoint import CheckpointError, load_model
from socnav_mj.vector import SocNavVectorEnv
from socnav_mj.wrappers import RobotFrame


def refused(main, argv, capsys, message: str) -> str:
    """Run a CLI in-process; it must exit 2 and name ``message`` on stderr."""
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert message in err and "Traceback" not in err, err
    return err


def one_line(err: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err


@pytest.mark.parametrize("seed", ["-1", "x", "1.5"])
def test_seeds_are_integers_from_zero_in_every_command(seed, capsys, tmp_path):
    run = ["--episodes", "1", "--workers", "1", "--no-progress"]
    refused(eval_cli.main, ["--env", "SimpleCircle", "--seed", seed, *run], capsys, "--seed")
    out = tmp_path / "t"
    train = ["--policy", "cadrl", "--out", str(out), "--episodes", "1", "--il-episodes", "1"]
    refused(train_cli.main, [*train, "--seed", seed], capsys, "invalid seed")
    sweep = ["--out", str(tmp_path / "s"), "--policies", "cadrl", "--regimes", "baseline"]
    refused(sweep_cli.main, [*sweep, "--seeds", "0", seed], capsys, "invalid seed")
    refused(sweep_cli.main, [*sweep, "--eval-seed", seed], capsys, "invalid seed")
    assert list(tmp_path.iterdir()) == []


def test_eval_output_paths_are_checked_before_work(capsys, tmp_path):
    run = ["--env", "SimpleCircle", "--episodes", "1", "--workers", "1", "--no-progress"]
    one_line(refused(eval_cli.main, [*run, "--json", ""], capsys, "--json needs a file name"))
    one_line(refused(eval_cli.main, [*run, "--video", ""], capsys, "--video needs a directory"))
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    one_line(refused(eval_cli.main, [*run, "--json", str(fifo)], capsys, "not a regular file"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.json"]


def test_a_policy_of_other_kinematics_is_refused_before_work_and_outputs(capsys, tmp_path):
    """A holonomic model on a unicycle robot: one line (no progress bar before it), and
    neither the --json folder nor the --video folder is made."""
    run = ["--model", "cd-sarl", "--env", "SimpleCircle", "--episodes", "1", "--workers", "1"]
    run += ["--set", "robot.kinematics=unicycle"]
    out = ["--json", str(tmp_path / "j" / "x.json"), "--video", str(tmp_path / "v")]
    err = refused(eval_cli.main, [*run, *out], capsys, "drives a holonomic robot")
    one_line(err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--regime", "baseline", "--curriculum", "SimpleCircle:orca:1"], "give --regime or it"),
        (["--curriculum", " "], "--curriculum needs stages"),
        (["--resume"], "nothing to resume"),
    ],
)
def test_train_refuses_contradictions_and_creates_nothing(extra, message, capsys, tmp_path):
    argv = ["--policy", "cadrl", "--out", str(tmp_path / "run"), "--episodes", "1", *extra]
    one_line(refused(train_cli.main, argv, capsys, message))
    assert list(tmp_path.iterdir()) == []


def test_train_without_a_regime_is_the_baseline():
    args = train_cli.build_parser().parse_args(["--policy", "cadrl", "--out", "x"])
    assert train_cli.resolve_config(args) == train_cli.resolve_config(
        train_cli.build_parser().parse_args(
            ["--policy", "cadrl", "--out", "x", "--regime", "baseline"]
        )
    )


@pytest.mark.parametrize("horizon", ["0", "-2", "nan", "inf"])
def test_sweep_goal_horizons_are_positive_numbers(horizon, capsys, tmp_path):
    argv = ["--out", str(tmp_path / "s"), "--eval-only", "--goal-horizon", "8", horizon]
    refused(sweep_cli.main, argv, capsys, "--goal-horizon")
    assert list(tmp_path.iterdir()) == []


def test_sweep_export_needs_an_existing_sweep(capsys, tmp_path):
    argv = ["--out", str(tmp_path / "none"), "--export", str(tmp_path / "models")]
    one_line(refused(sweep_cli.main, argv, capsys, "--export: no sweep in"))
    assert list(tmp_path.iterdir()) == []


def test_foreign_pickles_are_one_line_checkpoint_errors(tmp_path, recwarn):
    tensor, proto4, nokind, listkind = (tmp_path / f"{n}.pt" for n in ("t", "p4", "nk", "lk"))
    torch.save(torch.zeros(3), tensor)
    proto4.write_bytes(pickle.dumps({"kind": "sarl"}, protocol=4))
    torch.save({"state_dict": {}}, nokind)
    torch.save({"kind": ["sarl"]}, listkind)
    for path, what in [
        (tensor, "(a Tensor)"),
        (proto4, "(UnpicklingError)"),
        (nokind, "no policy 'kind' name"),
        (listkind, "no policy 'kind' name"),
    ]:
        with pytest.raises(CheckpointError, match=f"{path.name}.*{re.escape(what)}"):
            load_model(path)
    assert not [w for w in recwarn if issubclass(w.category, UserWarning)]  # one stderr line


@pytest.mark.parametrize(
    "action",
    [
        [0.5 + 1j, 0.0],
        ["0", "1"],
        [0, "1"],
        [True, False],
        [None, 1.0],
        {"v": 1},
        [[1.0], [2.0, 3.0]],
    ],
)
def test_actions_must_be_real_numbers(action):
    env = SocNavEnv("SimpleCircle", n_humans=1)
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"2\) numbers|2 numbers"):
        env.step(action)
    venv = SocNavVectorEnv("SimpleCircle", num_envs=2, n_humans=1)
    venv.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"2\) numbers|2 numbers"):
        venv.step([action, action])


def test_integer_and_float32_actions_still_drive_the_robot():
    a, b = SocNavEnv("SimpleCircle", n_humans=1), SocNavEnv("SimpleCircle", n_humans=1)
    a.reset(seed=4)
    b.reset(seed=4)
    oa = a.step(np.array([1, 0], dtype=np.int64))[0]
    ob = b.step([1.0, 0.0])[0]
    np.testing.assert_array_equal(oa["robot"], ob["robot"])
    assert oa["robot"][2] == pytest.approx(1.0, abs=1e-3)  # vx reached within the step
    a.step(np.array([0.25, 0.5], dtype=np.float32))


@pytest.mark.parametrize(
    "options,message",
    [
        ("x", "reset options must be a dict, got str"),
        ({"foo": 1}, "unknown reset option 'foo'"),
        ({"scenaro": None}, "did you mean 'scenario'"),
        ({"scenario": "x"}, "must be a socnav_mj.scenarios.Scenario, got str"),
    ],
)
def test_reset_options_are_checked(options, message):
    env = SocNavEnv("SimpleCircle", n_humans=1)
    with pytest.raises(ConfigError, match=message):
        env.reset(seed=0, options=options)
    obs, _ = env.reset(seed=0, options={})
    again, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs["robot"], again["robot"])


def test_vector_reset_options_must_be_a_dict():
    venv = SocNavVectorEnv("SimpleCircle", num_envs=2, n_humans=1)
    with pytest.raises(ConfigError, match="must be a dict"):
        venv.reset(seed=0, options="x")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"config": "x"}, "config must be a dict of config values or an EnvConfig, got str"),
        ({"config": [("crowd", 5)]}, "got list"),
        ({"scene": 123}, "scene must be a scene file path, a Scene or an MjSpec, got int"),
    ],
)
def test_make_refuses_config_and_scene_of_the_wrong_type(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        gym.make("socnav_mj/SimpleCircle-v0", **kwargs)


@pytest.mark.parametrize("slots", [-1, 1.5, True, "3"])
def test_robot_frame_slots_are_counts(slots):
    with pytest.raises(ConfigError, match="slots must be an integer >= 0"):
        RobotFrame(SocNavEnv("SimpleCircle", n_humans=1), slots=slots)
    assert RobotFrame(SocNavEnv("SimpleCircle", n_humans=1), slots=np.int64(3)).slots == 3


def test_a_run_stopped_before_rl_points_to_overwrite_only(capsys, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.json").write_text("{}")
    argv = ["--policy", "cadrl", "--out", str(out), "--episodes", "1"]
    refused(train_cli.main, argv, capsys, "no checkpoint to resume (stopped before RL began?)")
    one_line(refused(train_cli.main, [*argv, "--resume"], capsys, "rerun with --overwrite"))
    assert sorted(p.name for p in out.iterdir()) == ["config.json"]


def test_a_sweep_refuses_to_table_a_model_trained_with_other_arguments(capsys, tmp_path):
    """A finished trial is never retrained; rerun with other arguments, its results would
    pass for theirs."""
    from socnav_mj.config import to_dict
    from socnav_mj.files import write_json_atomic
    from socnav_mj.learning.run_config import make_run_config

    run_dir = tmp_path / "s" / "bl-cadrl-s0"
    run_dir.mkdir(parents=True)
    write_json_atomic(run_dir / "config.json", to_dict(make_run_config("cadrl", episodes=20)))
    (run_dir / "model.pt").write_bytes(b"finished")
    base = ["--out", str(tmp_path / "s"), "--policies", "cadrl", "--regimes", "baseline"]
    err = refused(sweep_cli.main, [*base, "--episodes", "40"], capsys, "finished with other")
    one_line(err)
    assert "train.rl_episodes=20 there" in err and "socnav-train --resume" in err
    err = refused(
        sweep_cli.main,
        [*base, "--episodes", "20", "--set", "train.rl_lr=0.01"],
        capsys,
        "train.rl_lr=",
    )
    assert "socnav-train --resume" not in err  # another learning rate cannot carry on
    assert sorted(p.name for p in run_dir.iterdir()) == ["config.json", "model.pt"]


def test_an_evaluation_of_other_weights_is_not_current(tmp_path):
    from dataclasses import asdict

    from socnav_mj.files import write_json_atomic
    from socnav_mj.sweep import Settings, Trial
    from socnav_mj.sweep.run import _eval_is_current, _trial_summaries, weights_digest

    models = tmp_path / "models" / "bl-cadrl"
    models.mkdir(parents=True)
    (models / "model.pt").write_bytes(b"weights A")
    settings = Settings(out=str(tmp_path / "out"), models=str(tmp_path / "models"))
    trial = Trial("cadrl", "baseline", 0)
    (_, paths, head), *_ = _trial_summaries(trial, settings)
    assert head["weights"] == weights_digest(models / "model.pt") is not None
    path = next(iter(paths.values()))
    episodes = {"episodes": settings.eval_episodes, "seed": settings.eval_seed}
    write_json_atomic(path, {**head, **episodes, "trial": asdict(trial)})
    assert _eval_is_current(path, settings, head)
    (models / "model.pt").write_bytes(b"weights B")  # other weights in the same place
    (_, _, head_b), *_ = _trial_summaries(trial, settings)
    assert not _eval_is_current(path, settings, head_b)


@pytest.mark.parametrize("name", ["eval", "train", "sweep", "render", "figure", "scene"])
def test_an_unknown_option_is_one_line_in_every_command(name, capsys):
    """argparse would print its usage block first (cli.common.Parser)."""
    import importlib

    main = importlib.import_module(f"socnav_mj.cli.{name}").main
    one_line(refused(main, ["--bogus"], capsys, "(see socnav-"))


def test_help_shows_every_options_default():
    """--help names each option's default (argparse shows none by itself), once."""
    import re

    from socnav_mj.cli import render as render_cli
    from socnav_mj.cli import scene as scene_cli

    def flat(text: str) -> str:
        return re.sub(r"\s+", " ", text)

    render = flat(render_cli.build_parser().format_help())
    assert "(default: 8)" in render and "(default: 640x480)" in render
    assert "(default: top)" in render  # an option without help text of its own
    sweep = flat(sweep_cli.build_parser().format_help())
    assert "per environment (default: 200)" in sweep and "training seeds (default: 0)" in sweep
    assert "trials at a time (default 2)" in sweep and "(default 2) (default" not in sweep
    wall = scene_cli.build_parser()._subparsers._group_actions[0].choices["add-wall"]
    assert "(default: 0.2)" in flat(wall.format_help())
    assert "--draw-lidar draw" in render  # store_true flags get no "(default: False)"
    from socnav_mj.cli.common import Parser

    p = Parser(prog="x")
    p.add_argument("--zero", type=int, default=0, help="a count")  # 0 == False in Python
    p.add_argument("--bare", type=float, default=0.0)
    p.add_argument("--many", nargs="*", default=[])
    text = flat(p.format_help())
    assert "a count (default: 0)" in text and "(default: 0.0)" in text
    assert "(default: [])" not in text  # an empty list is no default worth naming


def test_scripts_refuse_a_bad_option_in_one_line():
    """The scripts under train/, eval/ and bench/ print one error line and exit 2 (plain
    argparse printed its usage block first), and describe themselves in whole sentences."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for script in ("train/sb3_ppo.py", "eval/general_table.py", "bench/episode_digest.py"):
        r = subprocess.run(
            [sys.executable, str(root / script), "--no-such-option"],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 2 and r.stderr.strip().count("\n") == 0, (script, r.stderr)
        assert r.stderr.startswith("error: ") and "--help" in r.stderr
    from socnav_mj.cli.common import script_parser

    p = script_parser("First line\nstill the first paragraph.\n\nDetails.")
    assert p.description == "First line still the first paragraph."


@pytest.mark.parametrize(
    "args, message",
    [
        (["--suite", "nope", "--steps", "64"], "unknown suite 'nope'"),
        (["--env", "Nope", "--steps", "64"], "unknown environment 'Nope'"),
        (["--steps", "0"], "--steps 0 evaluates"),
    ],
)
def test_sb3_ppo_refuses_bad_input_before_training_or_output(args, message, tmp_path):
    """A bad suite used to fail after the whole PPO run; a missing model left an empty
    --out behind."""
    pytest.importorskip("stable_baselines3")
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "ppo"
    r = subprocess.run(
        [sys.executable, str(root / "train/sb3_ppo.py"), "--out", str(out), *args],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0, r.stderr
    assert message in r.stderr and not out.exists()


def test_a_scene_without_room_for_the_crowd_fails_before_the_bar_and_outputs(capsys, tmp_path):
    """The placement error came from the first episode, after the progress bar had started
    and the output folders existed."""
    from socnav_mj.cli import render as render_cli

    scene = tmp_path / "blocked.xml"
    scene.write_text(
        '<mujoco><worldbody><geom name="floor" type="plane" size="20 20 0.1"/>'
        '<geom name="west" type="box" pos="-5.6 0 0.5" size="5 8 0.5"/>'
        '<geom name="east" type="box" pos="5.6 0 0.5" size="5 8 0.5"/></worldbody></mujoco>'
    )
    out = tmp_path / "out"
    message = "smaller radii (in a scene: or fewer obstacles in the crowd's area)"
    run = ["--env", "SimpleCircle", "--episodes", "1", "--workers", "1", "--seed", "77"]
    outputs = ["--video", str(out / "v"), "--json", str(out / "e.json")]
    err = refused(eval_cli.main, [*run, "--set", f"scene={scene}", *outputs], capsys, message)
    one_line(err)
    assert "evaluating" not in err
    render = ["--scene", str(scene), "--seed", "77", "--out", str(out / "r")]
    one_line(refused(render_cli.main, render, capsys, message))
    assert not out.exists()


TRAIN = ["--policy", "cadrl", "--episodes", "1", "--il-episodes", "1", "--no-progress"]


@pytest.mark.parametrize("flags", [[], ["--resume"], ["--overwrite"]])
def test_train_never_clears_a_folder_that_is_not_a_run(flags, capsys, tmp_path):
    """--overwrite deleted any folder, and the refusals without it advised it."""
    out = tmp_path / "data"
    (out / "sub").mkdir(parents=True)
    (out / "notes.txt").write_text("keep me")
    (out / "checkpoint.pt").write_bytes(b"")  # run-like names do not make it a run
    message = "holds 'notes.txt', which no training run writes"
    err = refused(train_cli.main, ["--out", str(out), *TRAIN, *flags], capsys, message)
    one_line(err)
    assert "--overwrite" not in err
    assert sorted(p.name for p in out.iterdir()) == ["checkpoint.pt", "notes.txt", "sub"]
    # a real run's folder with the user's own files in it keeps them too
    (out / "config.json").write_text('{"policy": "cadrl", "train": {}, "stages": []}')
    one_line(refused(train_cli.main, ["--out", str(out), *TRAIN, *flags], capsys, message))
    assert (out / "notes.txt").read_text() == "keep me" and (out / "sub").is_dir()


@pytest.mark.parametrize(
    "sets, message",
    [
        (["train.cadrl_humans=-1"], "train.cadrl_humans must be >= 1"),
        (["train.cadrl_humans=0"], "train.cadrl_humans must be >= 1"),  # was a traceback
        (["train.val_episodes=0"], "train.val_episodes must be >= 1"),
        (["train.capacity=10"], "train.capacity (10) must be at least train.batch_size (100)"),
        (["train.rl_episodes=5"], "--episodes and --set train.rl_episodes both give the count"),
        (["train.init_model=bl-sarl"], "train.init_model: "),
    ],
)
def test_overwrite_keeps_a_run_when_the_arguments_are_bad(sets, message, capsys, tmp_path):
    """A late check (the env's n_humans) came after --overwrite had cleared the run."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.json").write_text('{"policy": "cadrl", "train": {}, "stages": []}')
    (out / "model.pt").write_bytes(b"weights")
    argv = ["--out", str(out), *TRAIN, "--overwrite"] + [a for s in sets for a in ("--set", s)]
    err = refused(train_cli.main, argv, capsys, message)
    one_line(err)
    assert "--policy out" not in err
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "model.pt"]


def test_train_refuses_episodes_beside_a_curriculum_and_huge_seeds(capsys, tmp_path):
    out = ["--out", str(tmp_path / "run")]
    stages = ["--curriculum", "SimpleCircle:orca:3"]
    one_line(refused(train_cli.main, [*out, *TRAIN, *stages], capsys, "leave --episodes out"))
    count = ["--set", "train.rl_episodes=2", "--policy", "cadrl"]
    one_line(refused(train_cli.main, [*out, *count, *stages], capsys, "leave train.rl_episodes"))
    big = ["--seed", str(2**64)]  # torch.manual_seed overflowed, after the run folder was made
    one_line(refused(train_cli.main, [*out, *TRAIN, *big], capsys, "integers from 0 to 2**32 - 1"))
    assert list(tmp_path.iterdir()) == []


def _run_to_resume(tmp_path):
    """A run folder whose config.json is these arguments' (checkpoint.pt is the test's)."""
    from socnav_mj.config import to_dict
    from socnav_mj.files import write_json_atomic

    out = tmp_path / "run"
    out.mkdir()
    args = train_cli.build_parser().parse_args(["--out", str(out), *TRAIN])
    write_json_atomic(out / "config.json", to_dict(train_cli.resolve_config(args)))
    return out


@pytest.mark.parametrize(
    "kind", ["truncated", "other network", "no config.json", "bad config", "config folder"]
)
def test_resume_from_a_broken_run_is_one_line(kind, capsys, tmp_path):
    out = _run_to_resume(tmp_path)
    if kind == "truncated":
        (out / "checkpoint.pt").write_bytes(b"PK\x03\x04 cut short")
        message = "checkpoint.pt is unreadable"
    else:
        memory = {"states": torch.zeros(1)}
        foreign = {"embed.0.weight": torch.zeros(3, 3)}  # a SARL layer in a CADRL run
        ck = {"net": foreign, "target": foreign, "memory": memory, "optimizer": {}}
        torch.save({**ck, "episode": 1, "numpy_rng": {}}, out / "checkpoint.pt")
        message = "holds weights of another network than this run's cadrl"
    if kind == "no config.json":
        (out / "config.json").unlink()
        message = "has checkpoint.pt but no config.json"
    if kind == "bad config":
        (out / "config.json").write_text("{")
        message = "config.json cannot be read"
    if kind == "config folder":
        (out / "config.json").unlink()
        (out / "config.json").mkdir()
        message = "has checkpoint.pt but no config.json"
    one_line(refused(train_cli.main, ["--out", str(out), *TRAIN, "--resume"], capsys, message))


def test_a_second_trainer_in_a_run_folder_is_refused(capsys, tmp_path):
    """Two trainers on one --out interleaved train.csv and both wrote the checkpoint."""
    from socnav_mj.learning.training import exclusive_run_dir

    out = tmp_path / "run"
    out.mkdir()
    with exclusive_run_dir(out):  # the first trainer, holding the folder
        err = refused(train_cli.main, ["--out", str(out), *TRAIN], capsys, "another trainer")
    one_line(err)
    assert list(out.iterdir()) == []


def test_an_unfinished_run_folder_is_named_as_one(tmp_path):
    """It said 'no model at DIR/model.pt: train one with socnav-train'."""
    from socnav_mj.policies.checkpoint import resolve_model_path

    (tmp_path / "config.json").write_text("{}")  # stopped during imitation
    with pytest.raises(CheckpointError, match="unfinished socnav-train run .*--resume") as err:
        resolve_model_path(tmp_path)
    assert "il_model" not in str(err.value)
    (tmp_path / "il_model.pt").write_bytes(b"")
    with pytest.raises(CheckpointError, match="unfinished socnav-train run .*--resume.*il_model"):
        resolve_model_path(tmp_path)


def test_eval_names_learned_policies_huge_episode_seeds_and_file_parents(capsys, tmp_path):
    run = ["--env", "SimpleCircle", "--episodes", "1", "--workers", "1", "--no-progress"]
    one_line(
        refused(eval_cli.main, ["--policy", "sarl", *run], capsys, "give its weights with --model")
    )
    seeds = [
        "--policy",
        "orca",
        "--env",
        "SimpleCircle",
        "--episodes",
        "2",
        "--seed",
        str(2**32 - 1),
    ]
    one_line(refused(eval_cli.main, seeds, capsys, "reaches seed 4294967296"))
    (tmp_path / "afile").write_text("")
    target = ["--json", str(tmp_path / "afile" / "y.json"), "--policy", "orca", *run]
    one_line(refused(eval_cli.main, target, capsys, "afile is a file"))  # said "File exists"


def test_table_cells_never_show_minus_zero():
    from socnav_mj.evaluation import _fmt

    assert (_fmt(-0.001), _fmt(-0.004), _fmt(-0.006), _fmt(None)) == ("0.00", "0.00", "-0.01", "—")


def test_render_and_sweep_refuse_episode_seeds_past_the_limit(capsys, tmp_path):
    from socnav_mj.cli import render as render_cli

    last = str(2**32 - 1)
    out = ["--out", str(tmp_path / "o")]
    message = "reaches seed 4294967296"
    one_line(refused(render_cli.main, ["--seed", last, "--episodes", "2", *out], capsys, message))
    sweep = ["--eval-only", "--eval-seed", last, "--eval-episodes", "2", *out]
    one_line(refused(sweep_cli.main, sweep, capsys, message))
    assert list(tmp_path.iterdir()) == []
