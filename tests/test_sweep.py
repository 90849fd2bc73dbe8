import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from socnav_mj import sweep
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.metrics import wilson_interval

TINY = [
    "--episodes", "4", "--il-episodes", "3", "--set", "train.val_episodes=2",
    "--set", "train.checkpoint_interval=2", "--set", "train.il_epochs=1",
    "--eval-episodes", "2", "--suites", "original", "--no-progress",
]  # fmt: skip


def cli(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.sweep", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_trials_names_and_order():
    ts = sweep.trials(["cadrl", "sarl"], ["baseline", "curriculum_diverse"], [0, 1])
    assert [t.name for t in ts[:4]] == ["bl-sarl-s0", "cd-sarl-s0", "bl-cadrl-s0", "cd-cadrl-s0"]
    assert ts[0].label == "BL-SARL" and ts[-1].name == "cd-cadrl-s1"
    assert sweep.Trial("lstm_rl", "diverse").cell == "d-lstm-rl"
    with pytest.raises(ConfigError, match="unknown regime 'curriculm'"):
        sweep.Trial("sarl", "curriculm")


def _fake_eval(settings, trial, success, episodes=10, suite="diverse-4", horizon=None):
    agg = {
        "episodes": 2 * episodes,
        "success": success,
        "collision": 1.0 - success,
        "timeout": 0.0,
        "time_to_goal_mean": 10.0 + trial.seed,
        "time_to_goal_std": 1.0,
        "discomfort_rate": 0.1,
        "danger_distance_mean": 0.12,
        "danger_distance_std": 0.05,
        "path_length_mean": 9.0,
    }
    doc = {"episodes": episodes, "seed": 1000, "aggregate": agg, "envs": {"A": agg, "B": agg}}
    path = sweep.eval_path(trial, settings, suite, horizon)
    path.parent.mkdir(parents=True, exist_ok=True)
    per_episode = {"A": [{"outcome": "success"}, {"outcome": "timeout"}], "B": []}
    path.write_text(json.dumps({**doc, "per_episode": per_episode}))


def test_collect_means_over_seeds_with_pooled_wilson_intervals(tmp_path):
    settings = sweep.Settings(out=str(tmp_path), suites=("diverse-4",))
    ts = sweep.trials(["sarl"], ["curriculum_diverse"], [0, 1, 2])
    for t, s in zip(ts, (0.9, 0.8, 1.0), strict=True):
        _fake_eval(settings, t, s)
    (row,) = sweep.collect(ts, settings)
    assert row["seeds"] == [0, 1, 2]
    assert row["success"] == pytest.approx(0.9)
    assert row["success_std"] == pytest.approx(0.1)  # sample std of 0.9, 0.8, 1.0
    assert row["success_ci95"] == pytest.approx(list(wilson_interval(54, 60)))
    assert row["time_to_goal_mean"] == pytest.approx(11.0)
    table = sweep.table_markdown([row], "diverse-4")
    assert "| CD | SARL | ours (3 seeds) | 0.90 ± 0.10 [" in table
    assert "| | | study | 0.95 | 0.04 | 0.01 | 12.56 ± 2 |" in table


def test_reference_weights_sit_beside_their_cell(tmp_path):
    settings = sweep.Settings(out=str(tmp_path), suites=("diverse-4",))
    ts = sweep.trials(["sarl"], ["baseline", "curriculum_diverse"], [0])
    for t in ts:
        _fake_eval(settings, t, 0.5)
    ref = sweep.Reference.parse(f"CD-SARL={tmp_path / 'study' / 'rl_model.pth'}")
    assert ref.trial == sweep.Trial("sarl", "curriculum_diverse") and ref.cell == "cd-sarl"
    agg = {"episodes": 100, "success": 0.95, "collision": 0.04, "timeout": 0.01,
           "time_to_goal_mean": 12.0, "time_to_goal_std": 2.0, "discomfort_rate": 0.17,
           "danger_distance_mean": 0.15, "path_length_mean": 12.1}  # fmt: skip
    path = sweep.reference_eval_path(ref, settings, "diverse-4")
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"episodes": 10, "seed": 1000, "aggregate": agg, "envs": {}}))
    (row,) = sweep.collect_references([ref], settings)
    assert row["reference"] == "study/rl_model.pth" and row["success"] == 0.95
    table = sweep.table_markdown(sweep.collect(ts, settings), "diverse-4", references=[row])
    lines = table.splitlines()
    i = lines.index("| | | study | 0.95 | 0.04 | 0.01 | 12.56 ± 2 | 0.13 | 0.14 ± 0.05 |")
    assert lines[i - 1].startswith("| CD | SARL | ours (1 seed) | 0.50 [")
    ci = [f"[{lo:.2f}, {hi:.2f}]" for lo, hi in (wilson_interval(k, 100) for k in (95, 4, 1))]
    assert lines[i + 1] == (
        f"| | | `study/rl_model.pth`, this simulator | 0.95 {ci[0]} | "
        f"0.04 {ci[1]} | 0.01 {ci[2]} | 12.00 ± 2.0 | 0.17 | 0.15 |"
    )
    assert table.count("this simulator") == 1  # not beside BL-SARL, not in other suites
    assert (
        sweep.table_markdown(sweep.collect(ts, settings), "diverse-4", 8.0, [row]).count(
            "this simulator"
        )
        == 0
    )  # the reference plays CrowdNav's planner only


def test_timing_table_sums_training_phases_and_evaluations(tmp_path):
    settings = sweep.Settings(out=str(tmp_path), suites=("diverse-4",))
    ts = sweep.trials(["sarl"], ["baseline"], [0, 1])
    for t, minutes in zip(ts, (60, 120), strict=True):
        _fake_eval(settings, t, 0.9)
        phases = dict.fromkeys(sweep.TIMING_PHASES, minutes * 60 / len(sweep.TIMING_PHASES))
        timing = {**phases, "cpu": 1.0, "wall_this_process_s": 5.0}  # neither is a phase
        (sweep.model_dir(t, settings) / "timing.json").write_text(json.dumps(timing))
        doc = json.loads(sweep.eval_path(t, settings, "diverse-4", None).read_text())
        sweep.eval_path(t, settings, "diverse-4", None).write_text(
            json.dumps({**doc, "wall_s": 300.0})
        )
    rows = sweep.collect(ts, settings)
    assert rows[0]["train_s"] == pytest.approx([3600.0, 7200.0])
    # 90 min mean training per seed; evaluation 2 x 5 min summed over the seeds
    assert "| BL-SARL | 2 | 90 per seed | 10 |" in sweep.timing_markdown(rows)


def test_the_sweep_wall_clock_is_its_sittings_with_overlaps_counted_once(tmp_path):
    assert sweep.sittings_wall_s(tmp_path) == 0.0
    day = time.mktime((2026, 12, 16, 9, 0, 0, 0, 0, -1))
    sweep.record_sitting(tmp_path, day, 3600.0, 2, ["bl-sarl-s0"])  # 09:00-10:00
    sweep.record_sitting(tmp_path, day + 1800, 3600.0, 2, ["bl-lstm-rl-s0"])  # 09:30-10:30
    sweep.record_sitting(tmp_path, day + 4 * 3600, 600.0, 1, ["d-sarl-s0"])  # 13:00-13:10
    rows = (tmp_path / "sittings.csv").read_text().splitlines()
    assert rows[0] == "started,wall_s,workers,trials"
    assert rows[1] == "2026-12-16 09:00:00,3600.0,2,bl-sarl-s0"
    assert sweep.sittings_wall_s(tmp_path) == pytest.approx(5400.0 + 600.0)


def test_results_files_and_figure3_with_a_goal_horizon(tmp_path):
    import imageio.v3 as iio

    settings = sweep.Settings(
        out=str(tmp_path), suites=("original", "diverse-4"), goal_horizons=(None, 8.0)
    )
    ts = sweep.trials(["cadrl", "sarl"], ["baseline", "diverse"], [0])
    for t in ts:
        _fake_eval(settings, t, 0.9, suite="original")
        _fake_eval(settings, t, 0.5, suite="diverse-4")
        _fake_eval(settings, t, 0.8, suite="diverse-4", horizon=8.0)
    rows = sweep.collect(ts, settings)
    assert len(rows) == 12  # 4 models x (original, diverse-4, diverse-4 with the horizon)
    paths = {p.name for p in sweep.write_results(rows, settings)}
    assert paths == {"results.json", "results.csv", "table.md", "figure3.png"}
    table = (tmp_path / "table.md").read_text()
    assert "## diverse-4 (goal horizon 8 m)" in table and "| D-SARL | 0.90 |" in table
    image = iio.imread(tmp_path / "figure3.png")
    assert image.shape[1] == round(3.6 * 2 * 110)  # one panel per regime
    red = (np.abs(image[..., :3].astype(int) - (0xC0, 0x39, 0x2B)).sum(-1) < 30).sum()
    assert red == 0  # no reference weights: no red diamond
    # weights trained elsewhere, beside D-SARL: a row in the table, a diamond in the figure
    ref = next(r for r in rows if r["suite"] == "diverse-4" and r["goal_horizon"] is None)
    ref = {**ref, "regime": "diverse", "policy": "sarl", "reference": "x/rl_model.pth"}
    sweep.write_results(rows, settings, [ref])
    assert "| | | `x/rl_model.pth`, this simulator | 0.50" in (tmp_path / "table.md").read_text()
    assert json.loads((tmp_path / "results.json").read_text())["references"] == [ref]
    image = iio.imread(tmp_path / "figure3.png")
    assert (np.abs(image[..., :3].astype(int) - (0xC0, 0x39, 0x2B)).sum(-1) < 30).sum() > 10


def test_export_copies_models_without_per_episode_lists(tmp_path):
    settings = sweep.Settings(out=str(tmp_path / "runs"), suites=("diverse-4",))
    (t,) = sweep.trials(["sarl"], ["baseline"], [0])
    run = sweep.model_dir(t, settings)
    run.mkdir(parents=True)
    (run / "model.pt").write_bytes(b"weights")
    (run / "config.json").write_text(json.dumps({"policy": "sarl", "regime": "baseline"}))
    (run / "val.csv").write_text("episode,success\n1000,0.9\n")
    (run / "machines.json").write_text('[{"cpu": "x"}]\n')
    (run / "train.csv").write_text("episode,outcome\n")  # large and noisy: stays behind
    assert sweep.export_models([t], settings, tmp_path / "models") == []  # not evaluated yet
    _fake_eval(settings, t, 0.5)
    (dst,) = sweep.export_models([t], settings, tmp_path / "models")
    assert dst.name == "bl-sarl" and (dst / "model.pt").read_bytes() == b"weights"
    assert (dst / "val.csv").read_text() == (run / "val.csv").read_text()
    assert (dst / "machines.json").read_text() == '[{"cpu": "x"}]\n'
    assert not (dst / "train.csv").exists() and not (dst / "probe.csv").exists()
    doc = json.loads((dst / "eval_diverse-4.json").read_text())
    assert "per_episode" not in doc and doc["aggregate"]["success"] == 0.5
    assert doc["outcomes"] == {"A": "ST", "B": ""}
    assert sweep.shipped_trials(tmp_path / "models") == [t]


def test_a_cells_first_seed_ships_under_the_cells_name(tmp_path):
    """C-SARL trained only with seed 1 still ships as c-sarl (what users load); a later
    seed 0 of it ships beside, as c-sarl-s0, and --eval-only finds each by its config."""
    runs = sweep.Settings(out=str(tmp_path / "runs"), suites=("diverse-4",))
    ts = sweep.trials(["sarl"], ["curriculum"], [1, 2])
    for t in ts:
        run = sweep.model_dir(t, runs)
        run.mkdir(parents=True)
        (run / "model.pt").write_bytes(f"seed {t.seed}".encode())
        config = {"policy": "sarl", "regime": "curriculum", "seed": t.seed}
        (run / "config.json").write_text(json.dumps(config))
        _fake_eval(runs, t, 0.5)
    models = tmp_path / "models"
    assert [d.name for d in sweep.export_models(ts, runs, models)] == ["c-sarl", "c-sarl-s2"]
    assert (models / "c-sarl" / "model.pt").read_bytes() == b"seed 1"
    shipped = sweep.Settings(out=str(tmp_path / "again"), models=str(models))
    assert sweep.shipped_trials(models) == ts
    assert [sweep.model_dir(t, shipped).name for t in ts] == ["c-sarl", "c-sarl-s2"]
    (t0,) = sweep.trials(["sarl"], ["curriculum"], [0])
    run = sweep.model_dir(t0, runs)
    run.mkdir(parents=True)
    (run / "model.pt").write_bytes(b"seed 0")
    (run / "config.json").write_text(json.dumps({"policy": "sarl", "regime": "curriculum"}))
    _fake_eval(runs, t0, 0.5)
    assert [d.name for d in sweep.export_models([t0], runs, models)] == ["c-sarl-s0"]
    assert (models / "c-sarl" / "model.pt").read_bytes() == b"seed 1"  # kept
    assert sweep.model_dir(t0, shipped).name == "c-sarl-s0"


def test_replay_check_counts_differing_outcome_letters(tmp_path):
    (t,) = sweep.trials(["sarl"], ["baseline"], [0])
    settings = sweep.Settings(out=str(tmp_path / "again"), models=str(tmp_path / "models"))
    _fake_eval(settings, t, 0.5)  # per-episode A: success, timeout
    shipped = sweep.model_dir(t, settings)
    shipped.mkdir(parents=True)
    ref = {"episodes": 10, "seed": 1000, "outcomes": {"A": "ST", "B": ""}}
    (shipped / "eval_diverse-4.json").write_text(json.dumps(ref))
    assert sweep.replay_check(t, settings) == (1, [], [])
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**ref, "outcomes": {"A": "CT"}}))
    one = ["eval_diverse-4.json A: 1 of 2 episodes differ"]
    assert sweep.replay_check(t, settings) == (1, one, [])
    # 20 shipped, 10 played again: the shipped ones' first test cases are compared
    longer = {**ref, "episodes": 20, "outcomes": {"A": "STSSCS"}}
    (shipped / "eval_diverse-4.json").write_text(json.dumps(longer))
    first = ["eval_diverse-4.json: the first 10 of 20 episodes"]
    assert sweep.replay_check(t, settings) == (1, [], first)
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**longer, "outcomes": {"A": "SS"}}))
    assert sweep.replay_check(t, settings) == (1, one, first)
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**ref, "episodes": 5}))
    assert sweep.replay_check(t, settings) == (0, [], [])  # more played than shipped
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**ref, "seed": 7}))
    assert sweep.replay_check(t, settings) == (0, [], [])  # other episodes: nothing to compare
    # the shipped summary copied back (same evaluation, same wall_s) is no replay
    again = sweep.eval_path(t, settings, "diverse-4", None)
    doc = json.loads(again.read_text())
    again.write_text(json.dumps({**doc, "wall_s": 3.5}))
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**ref, "wall_s": 3.5}))
    assert sweep.replay_check(t, settings) == (0, [], [])
    (shipped / "eval_diverse-4.json").write_text(json.dumps({**ref, "wall_s": 4.0}))
    assert sweep.replay_check(t, settings) == (1, [], [])


def _stoppable_sweep_args(out: Path) -> list[str]:
    return ["--out", str(out), "--policies", "cadrl", "--regimes", "baseline", "diverse",
            "--workers", "1", *TINY, "--episodes", "80",
            "--set", "train.checkpoint_interval=1000"]  # fmt: skip


def _sweep_running_rl(out: Path, args: list[str], *, new_session: bool) -> subprocess.Popen:
    """The sweep of ``args``, returned once its first trial has logged two RL episodes."""
    import csv

    proc = subprocess.Popen(
        [sys.executable, "-m", "socnav_mj.cli.sweep", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=new_session,
    )
    log = out / "bl-cadrl-s0" / "train.csv"
    while proc.poll() is None:
        rows = list(csv.DictReader(log.open())) if log.exists() else []
        if sum(int(r["episode"]) >= 0 for r in rows) >= 2:
            break
        time.sleep(0.05)
    return proc


def _stopped_cleanly(proc: subprocess.Popen) -> int:
    """The RL episode the stopped sweep's one-line exit names (exit status checked)."""
    import signal

    stderr = proc.communicate(timeout=300)[1]
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("stopped on request (bl-cadrl-s0 stopped at RL episode "), line
    assert line.endswith("of 80, checkpoint written); run the same command to resume"), line
    episode = int(line.split("RL episode ")[1].split()[0])
    assert 2 <= episode < 80
    return episode


def test_sigterm_as_gnu_timeout_sends_it_stops_the_sweep_and_its_worker_cleanly(tmp_path):
    """``timeout -s TERM`` signals the sweep, then its whole process group (the worker
    too) within microseconds: one request, not a second "stop now" (which had killed the
    sweep and a worker that had already heard the request from it, with no checkpoint)."""
    import os
    import signal

    import torch

    out = tmp_path / "sweep"
    proc = _sweep_running_rl(out, _stoppable_sweep_args(out), new_session=True)
    os.kill(proc.pid, signal.SIGTERM)
    os.killpg(proc.pid, signal.SIGTERM)
    episode = _stopped_cleanly(proc)
    checkpoint = torch.load(out / "bl-cadrl-s0" / "checkpoint.pt", weights_only=False)
    assert checkpoint["episode"] == episode
    assert f"stopped at RL episode {episode} of 80" in (out / "bl-cadrl-s0.log").read_text()


def _spawned_worker_of(pid: int, proc: subprocess.Popen) -> int | None:
    """The pid of the first pool worker ``pid`` spawns (not its resource tracker), polled
    from /proc; None if the process ends first."""
    while proc.poll() is None:
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
                cmdline = (stat.parent / "cmdline").read_bytes()
            except (OSError, ValueError, IndexError):
                continue  # gone meanwhile
            if ppid == pid and b"spawn_main" in cmdline:
                return int(stat.parent.name)
        time.sleep(0.005)
    return None


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds the worker in /proc")
def test_a_group_signal_while_the_sweeps_worker_imports_is_a_clean_stop(tmp_path):
    """A worker needs seconds of imports before it can catch a signal; a Ctrl-C or TERM to
    the group in that window had killed it (a broken pool, the sweep's traceback). Held
    until the worker installs its handler, it is the sweep's one stop request."""
    import os
    import signal

    out = tmp_path / "sweep"
    proc = subprocess.Popen(
        [sys.executable, "-m", "socnav_mj.cli.sweep", *_stoppable_sweep_args(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    worker = _spawned_worker_of(proc.pid, proc)
    assert worker is not None, proc.communicate()[1]
    os.killpg(proc.pid, signal.SIGTERM)  # the worker is still importing
    stderr = proc.communicate(timeout=300)[1]
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert "Traceback" not in stderr and "BrokenProcessPool" not in stderr, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("stopped on request (bl-cadrl-s0 stopped "), line
    assert not (out / "d-cadrl-s0").exists()  # the second trial never started


def test_sigterm_stops_the_sweep_cleanly_and_the_same_command_resumes(tmp_path):
    """SIGTERM to the sweep alone: no trial starts after it, the running one checkpoints
    after its current episode (its worker hears it through the sweep), the sitting's
    wall clock is recorded, and the exit says how to go on; the same command resumes."""
    import signal

    out = tmp_path / "sweep"
    args = _stoppable_sweep_args(out)
    proc = _sweep_running_rl(out, args, new_session=False)
    proc.send_signal(signal.SIGTERM)
    episode = _stopped_cleanly(proc)
    assert not (out / "bl-cadrl-s0" / "model.pt").exists()
    assert not (out / "d-cadrl-s0").exists()  # the second trial never started
    sitting = (out / "sittings.csv").read_text().splitlines()[1].split(",")
    assert float(sitting[1]) > 0 and sitting[3] == "bl-cadrl-s0 d-cadrl-s0"
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    said = r.stdout + r.stderr
    assert "bl-cadrl-s0: resumed" in said and "d-cadrl-s0: trained" in said
    assert f"stopped at RL episode {episode} of 80" in (out / "bl-cadrl-s0.log").read_text()
    assert all((out / name / "model.pt").exists() for name in ("bl-cadrl-s0", "d-cadrl-s0"))


def test_a_stop_request_leaves_a_trained_models_evaluation_for_the_next_run(tmp_path):
    """Evaluation suites are not resumable: a stop request ends a trial between them, and
    the trial says its evaluation is not done (nothing half-written)."""
    from socnav_mj.learning import stopping

    settings = sweep.Settings(out=str(tmp_path), suites=("original", "simple"))
    trial = sweep.Trial("cadrl", "baseline")
    sweep.model_dir(trial, settings).mkdir(parents=True)
    (sweep.model_dir(trial, settings) / "model.pt").write_bytes(b"")  # trained: not loaded
    stopping.request_stop()
    try:
        res = sweep.run_trial(trial, settings)
    finally:
        stopping.clear()
    assert res["state"] == "stopped before its evaluation was done (the model is trained)"
    assert not list(tmp_path.rglob("eval_*.json"))
    assert not sweep.is_evaluated(trial, settings)


def test_sweep_trains_evaluates_and_never_retrains(tmp_path):
    out = tmp_path / "sweep"
    args = ["--out", str(out), "--policies", "cadrl", "--regimes", "baseline", "diverse"]
    r = cli(*args, "--workers", "2", *TINY)
    assert r.returncode == 0, r.stderr
    for name in ("bl-cadrl-s0", "d-cadrl-s0"):
        assert (out / name / "model.pt").exists()
        doc = json.loads((out / name / "eval_original.json").read_text())
        assert doc["episodes"] == 2 and len(doc["per_episode"]["SimpleCircle/orca"]) == 2
        assert doc["physics"]["human_margin"] == 0.08  # replays can use the same physics
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert {(x["prefix"], x["suite"]) for x in rows} == {("BL", "original"), ("D", "original")}
    assert "| D | CADRL | ours (1 seed) |" in (out / "table.md").read_text()
    # a second run trains nothing; a trial without model.pt resumes from its checkpoint
    stamp = (out / "bl-cadrl-s0" / "model.pt").stat().st_mtime_ns
    (out / "d-cadrl-s0" / "model.pt").unlink()
    r = cli(*args, "--workers", "1", *TINY)
    assert r.returncode == 0, r.stderr
    assert (out / "bl-cadrl-s0" / "model.pt").stat().st_mtime_ns == stamp
    said = r.stdout + r.stderr
    assert "bl-cadrl-s0: done" in said and "d-cadrl-s0: resumed" in said
    assert (out / "d-cadrl-s0" / "model.pt").exists()
    # ship them, then regenerate the table from the shipped weights alone
    r = cli(*args, "--export", str(tmp_path / "models"))  # not evaluated on simple, diverse-4
    gap = "0 models exported; trained models not evaluated on suite(s) diverse-4 simple"
    assert r.returncode == 0 and gap in r.stdout, r.stdout
    r = cli(*args, "--export", str(tmp_path / "models"), "--suites", "original")
    assert r.returncode == 0 and "2 models exported" in r.stdout, r.stderr
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == ["bl-cadrl", "d-cadrl"]
    ev = tmp_path / "shipped"
    r = cli("--eval-only", "--models", str(tmp_path / "models"), "--out", str(ev),
            "--eval-episodes", "2", "--suites", "original", "--workers", "2",
            "--reference", f"bl-cadrl={tmp_path / 'models' / 'd-cadrl'}",
            "--no-progress")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "bl-cadrl-s0: evaluated, 1 suite(s) replay the shipped outcomes" in r.stdout
    table = (ev / "table.md").read_text()
    assert "| BL | CADRL | ours (1 seed) |" in table
    assert "| | | `models/d-cadrl`, this simulator |" in table
    # the reference (here D-CADRL's weights beside BL-CADRL) plays the trials' episodes
    ref = json.loads((ev / "reference" / "bl-cadrl" / "eval_original.json").read_text())
    own = json.loads((ev / "d-cadrl-s0" / "eval_original.json").read_text())
    assert ref["per_episode"] == own["per_episode"] and ref["reference"]["cell"] == "bl-cadrl"
    assert json.loads((ev / "results.json").read_text())["references"][0]["model"] == (
        "models/d-cadrl"
    )
    # other weights beside the same cell are evaluated again, not read from the old summary
    r = cli("--eval-only", "--models", str(tmp_path / "models"), "--out", str(ev),
            "--eval-episodes", "2", "--suites", "original", "--workers", "1",
            "--reference", f"bl-cadrl={tmp_path / 'models' / 'bl-cadrl'}",
            "--no-progress")  # fmt: skip
    assert r.returncode == 0, r.stderr
    ref = json.loads((ev / "reference" / "bl-cadrl" / "eval_original.json").read_text())
    own = json.loads((ev / "bl-cadrl-s0" / "eval_original.json").read_text())
    assert ref["reference"]["path"].endswith("bl-cadrl")
    assert ref["per_episode"] == own["per_episode"]
    assert not (ev / "bl-cadrl-s0" / "model.pt").exists()  # evaluated, not trained
    # the shared worker pool plays the sweep's own episodes
    name = "bl-cadrl-s0"
    ours, theirs = (json.loads((d / name / "eval_original.json").read_text()) for d in (ev, out))
    assert ours["per_episode"] == theirs["per_episode"]


@pytest.mark.parametrize(
    "args,message",
    [
        (["--workers", "0"], "--workers must be >= 1"),
        (["--set", "lr=3"], "--set keys must start with 'train.'"),
        (["--set", "train.rl_lr=-1"], "train.rl_lr must be > 0"),
        (["--set", "train.nope=1"], "train.nope"),
        (["--address", "auto"], "--address goes with --backend ray"),
        (["--eval-only", "--models", "nowhere"], "no trained models under"),
        (["--reference", "cd-sarl"], "--reference takes CELL=PATH"),
        (["--reference", "x-sarl=models/cd-sarl"], "unknown cell 'x-sarl'"),
        (["--reference", "cd-sarl=models/bl-cadrl"], "holds a cadrl model, not sarl"),
        (["--reference", "cd-sarl=nowhere.pth"], "nowhere.pth"),
    ],
)
def test_bad_input_is_one_line(tmp_path, args, message):
    r = cli("--out", str(tmp_path / "s"), *args)
    assert r.returncode == 2 and not (tmp_path / "s").exists()  # nothing made, not even --out
    assert r.stderr.strip().splitlines()[-1].startswith("error: ") and message in r.stderr
    assert "trials ->" not in r.stdout


def test_the_ray_backend_without_ray_is_refused_before_any_work(tmp_path):
    try:
        import ray.tune  # noqa: F401

        pytest.skip("Ray Tune is installed here")
    except ImportError:
        pass
    r = cli("--out", str(tmp_path / "s"), "--backend", "ray", *TINY)
    assert r.returncode == 2 and not (tmp_path / "s").exists()  # no sittings.csv either
    assert r.stderr.strip().splitlines() == [
        "error: --backend ray needs Ray Tune: pip install 'socnav_mj[ray]'"
    ]


@pytest.mark.slow
def test_ray_backend_runs_the_same_trials_and_restores(tmp_path):
    pytest.importorskip("ray.tune")
    out = tmp_path / "ray"
    args = ["--out", str(out), "--policies", "cadrl", "--regimes", "baseline", "diverse"]
    r = cli(*args, "--backend", "ray", "--workers", "2", *TINY)
    assert r.returncode == 0, r.stderr
    assert (out / "bl-cadrl-s0" / "model.pt").exists() and (
        out / "d-cadrl-s0" / "model.pt"
    ).exists()
    assert any((out / "ray").iterdir())  # Tune's experiment state, restorable
    stamp = (out / "d-cadrl-s0" / "model.pt").stat().st_mtime_ns
    r = cli(*args, "--backend", "ray", "--workers", "2", *TINY)  # restores; trains nothing
    assert r.returncode == 0, r.stderr
    assert (out / "d-cadrl-s0" / "model.pt").stat().st_mtime_ns == stamp
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert len(rows) == 2 and all(not math.isnan(x["success"]) for x in rows)


def test_a_sweep_trial_is_the_run_socnav_train_makes(tmp_path):
    """The sweep trains through the library: same arguments, bitwise the same weights."""
    import torch

    sets = ["--set", "train.val_episodes=2", "--set", "train.checkpoint_interval=2",
            "--set", "train.il_epochs=1"]  # fmt: skip
    settings = sweep.Settings(
        out=str(tmp_path / "sweep"), suites=(), episodes=4, il_episodes=3,
        overrides=tuple(sets[1::2]),
    )  # fmt: skip
    trial = sweep.Trial("cadrl", "curriculum", seed=3)
    assert sweep.train_trial(trial, settings) == "trained"
    assert sweep.train_trial(trial, settings) == "done"
    log = (tmp_path / "sweep" / f"{trial.name}.log").read_text()
    assert "start" in log and "final validation" in log
    cli_run = tmp_path / "cli"
    r = subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.train", "--policy", "cadrl", "--regime",
         "curriculum", "--seed", "3", "--episodes", "4", "--il-episodes", "3", *sets,
         "--out", str(cli_run), "--no-progress"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    ours = torch.load(sweep.model_dir(trial, settings) / "model.pt", weights_only=False)
    theirs = torch.load(cli_run / "model.pt", weights_only=False)
    assert ours["state_dict"].keys() == theirs["state_dict"].keys()
    for k, v in ours["state_dict"].items():
        assert torch.equal(v, theirs["state_dict"][k]), k


def test_a_failed_sweep_training_is_one_line_with_its_log(tmp_path):
    settings = sweep.Settings(out=str(tmp_path), suites=(), overrides=("train.rl_lr=-1",))
    with pytest.raises(SocNavError) as e:
        sweep.train_trial(sweep.Trial("cadrl", "baseline"), settings)
    assert "training bl-cadrl-s0 failed (train.rl_lr must be > 0" in str(e.value)
    assert "rl_lr" in (tmp_path / "bl-cadrl-s0.log").read_text()


def test_the_sweep_trains_the_shared_first_half_once_and_ships_the_same_models(tmp_path):
    args = ["--policies", "cadrl", "--regimes", "baseline", "curriculum_diverse", "diverse",
            "--workers", "2", *TINY]  # fmt: skip
    r = cli("--out", str(tmp_path / "fork"), *args)
    assert r.returncode == 0, r.stderr
    said = r.stdout + r.stderr
    assert "cd-cadrl-s0: forked" in said and "d-cadrl-s0: trained" in said
    assert "bl-cadrl-s0: trained" in said
    fork = json.loads((tmp_path / "fork" / "cd-cadrl-s0" / "fork.json").read_text())
    assert fork["donor"] == "bl-cadrl-s0" and fork["episode"] == 2 and fork["inherited_s"] > 0
    assert (tmp_path / "fork" / "bl-cadrl-s0" / "checkpoint_2.pt").exists()
    assert "(+0 shared, forked)" in (tmp_path / "fork" / "table.md").read_text()
    sittings = (tmp_path / "fork" / "sittings.csv").read_text().splitlines()
    assert len(sittings) == 2 and sittings[1].endswith("bl-cadrl-s0 cd-cadrl-s0 d-cadrl-s0")
    r = cli("--out", str(tmp_path / "alone"), *args, "--no-fork")
    assert r.returncode == 0 and "forked" not in r.stdout + r.stderr, r.stderr
    import torch

    for name in ("bl-cadrl-s0", "cd-cadrl-s0", "d-cadrl-s0"):
        a, b = (torch.load(tmp_path / d / name / "model.pt", weights_only=False)["state_dict"]
                for d in ("fork", "alone"))  # fmt: skip
        assert all(torch.equal(a[k], b[k]) for k in a), name


def test_a_running_sweep_keeps_its_sitting_row_current(tmp_path):
    """The sitting's row exists from the start and its wall seconds grow while the sweep
    runs, so a sweep killed with its session still leaves its time; rows of other
    sittings are untouched."""
    import time

    sweep.record_sitting(tmp_path, 1_000_000.0, 60.0, 2, ["bl-sarl-s0"])
    before = (tmp_path / "sittings.csv").read_text().splitlines()
    with sweep.SittingClock(tmp_path, 2, ["d-sarl-s0"], every=0.05):
        time.sleep(0.3)
        rows = (tmp_path / "sittings.csv").read_text().splitlines()
        assert rows[:2] == before and rows[2].endswith(",2,d-sarl-s0")
        assert 0.1 < float(rows[2].split(",")[1]) < 5.0  # a kill here keeps this much
    rows = (tmp_path / "sittings.csv").read_text().splitlines()
    assert len(rows) == 3 and float(rows[2].split(",")[1]) >= 0.3
    assert sweep.sittings_wall_s(tmp_path) > 60.25  # both sittings (disjoint)


def test_an_undefined_time_is_one_dash_in_the_tables():
    """No success to time (every episode a collision or timeout): the time cell is "—",
    not "— ± —" (a QA pass)."""
    from socnav_mj.sweep.report import _measured

    row = {f"{k}_ci95": [0.0, 0.2] for k in ("success", "collision", "timeout")}
    row.update(success=0.0, collision=1.0, timeout=0.0, seeds=[0])
    row.update(time_to_goal_mean=None, time_to_goal_spread=None)
    row.update(discomfort_rate=0.1, danger_distance_mean=0.05, danger_distance_spread=0.021)
    cells = [c.strip() for c in _measured(row).split("|")]
    assert cells[3] == "—" and cells[4:6] == ["0.10", "0.05 ± 0.02"]  # danger as the study's
    row.update(time_to_goal_mean=12.5, time_to_goal_spread=1.25)
    assert "12.50 ± 1.2" in _measured(row)
    row.update(danger_distance_spread=None)  # summaries written before the spread existed
    assert [c.strip() for c in _measured(row).split("|")][5] == "0.05"


def test_a_trial_another_process_trains_is_skipped_untouched(tmp_path):
    """A second sweep on the same OUT resumed the first one's trial while it trained: two
    trainers appended to one train.csv (episodes 100-300 twice) and both wrote the
    checkpoint."""
    from socnav_mj.learning.training import exclusive_run_dir

    settings = sweep.Settings(out=str(tmp_path), suites=("original",), episodes=2, il_episodes=1)
    trial = sweep.Trial("cadrl", "baseline")
    folder = sweep.model_dir(trial, settings)
    folder.mkdir(parents=True)
    with exclusive_run_dir(folder):  # the first sweep's worker, training it
        res = sweep.run_trial(trial, settings)
    assert res == {"trial": trial.name, "state": "skipped: another process is training it"}
    assert list(folder.iterdir()) == []
