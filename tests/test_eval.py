import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from socnav_mj.env import SocNavEnv
from socnav_mj.evaluation import EvalTask, evaluate
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.recording import Recorder, run_episode

KEYS = (
    "success",
    "collision",
    "timeout",
    "time_to_goal_mean",
    "time_to_goal_std",
    "discomfort_rate",
    "closest_distance_mean",
    "closest_distance_std",
    "danger_distance_mean",
    "success_ci95",
    "collision_ci95",
    "timeout_ci95",
)


ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.eval", *args], capture_output=True, text=True
    )


def test_orca_robot_reaches_goal_among_orca_humans():
    env = Recorder(SocNavEnv("SimpleCircle"))
    outcomes = [run_episode(env, OrcaRobotPolicy(), 1000 + i).outcome for i in range(8)]
    assert outcomes.count("success") >= 7


def test_recorded_trajectory_is_consistent_with_the_env():
    env = Recorder(SocNavEnv("SimpleSquare", human_model="diverse"))
    traj = run_episode(env, OrcaRobotPolicy(), 1003)
    t = traj.n_steps
    assert traj.robot_pos.shape == (t + 1, 2) and traj.human_pos.shape == (t + 1, 10, 2)
    np.testing.assert_array_equal(traj.robot_pos[0], [0, -4])
    np.testing.assert_array_equal(traj.human_pos[0], env.unwrapped.scenario.human_starts)
    assert traj.outcome in ("success", "collision", "timeout")
    assert np.all(np.hypot(*traj.actions.T) <= 1.0 + 1e-9)


def test_an_empty_crowd_records_and_the_orca_robot_drives_straight():
    env = Recorder(SocNavEnv("LargeSquare", config={"scenario": {"n_humans": 0}}))
    traj = run_episode(env, OrcaRobotPolicy(), 1000)
    t = traj.n_steps
    assert traj.human_pos.shape == (t + 1, 0, 2) and traj.standing.shape == (t + 1, 0)
    assert traj.outcome == "success"
    # 12 m at v_pref 1 m/s with 0.25 s steps: 48 steps plus the last partial approach
    assert 48 <= t <= 50 and np.all(np.abs(traj.robot_pos[:, 0]) < 1e-6)


def test_evaluate_is_deterministic_and_parallel_equals_serial():
    tasks = [EvalTask("SimpleCircle", "diverse")]
    a = evaluate(tasks, OrcaRobotPolicy, episodes=4, seed=1000, workers=1, chunk=2, progress=False)
    b = evaluate(tasks, OrcaRobotPolicy, episodes=4, seed=1000, workers=2, chunk=2, progress=False)
    assert a["episodes"] == b["episodes"]
    assert a["envs"] == b["envs"]


def test_socnav_eval_cli_writes_table_and_json(tmp_path):
    out = tmp_path / "m.json"
    r = cli(
        "--policy",
        "orca",
        "--env",
        "socnav_mj/DenseCircle-v0",
        "--human-model",
        "diverse",
        "--episodes",
        "3",
        "--seed",
        "1000",
        "--workers",
        "1",
        "--json",
        str(out),
        "--no-progress",
    )
    assert r.returncode == 0, r.stderr
    assert "| DenseCircle/diverse | orca |" in r.stdout
    doc = json.loads(out.read_text())
    assert doc["policy"] == "orca" and doc["episodes"] == 3
    assert doc["configs"]["DenseCircle/diverse"]["scenario"]["human_model"] == "diverse"
    m = doc["envs"]["DenseCircle/diverse"]
    for k in KEYS:
        assert k in m and k in doc["aggregate"]
    assert m["success"] + m["collision"] + m["timeout"] == pytest.approx(1.0)
    assert [e["seed"] for e in doc["per_episode"]["DenseCircle/diverse"]] == [1000, 1001, 1002]


def test_socnav_eval_outcomes_only_keeps_the_metrics_and_one_letter_per_episode(tmp_path):
    args = ["--policy", "orca", "--env", "socnav_mj/DenseCircle-v0", "--human-model", "diverse"]
    args += ["--episodes", "3", "--workers", "1", "--no-progress", "--json"]
    full, compact = tmp_path / "full.json", tmp_path / "compact.json"
    for r in (cli(*args, str(full)), cli(*args, str(compact), "--outcomes-only")):
        assert r.returncode == 0, r.stderr
    a, b = json.loads(full.read_text()), json.loads(compact.read_text())
    letters = "".join(e["outcome"][0].upper() for e in a["per_episode"]["DenseCircle/diverse"])
    assert "per_episode" not in b and b["outcomes"] == {"DenseCircle/diverse": letters}
    assert len(letters) == 3 and set(letters) <= set("SCT")
    assert b["envs"] == a["envs"] and b["aggregate"] == a["aggregate"]


@pytest.mark.parametrize(
    "args,message",
    [
        (["--env", "SimpleCirc"], "unknown environment 'SimpleCirc' (did you mean 'SimpleCircle'"),
        (["--policy", "sarl"], "policy 'sarl' is learned: give its weights with --model"),
        (["--policy", "sarll"], "unknown policy 'sarll'"),
        (["--set", "scenario.n_humens=3"], "did you mean 'scenario.n_humans'"),
        (["--env", "SimpleCircle", "--set", "scenario.n_humans=-4"], "n_humans must be >= 0"),
        (
            ["--env", "SimpleCircle", "--set", "scenario.n_humans=150", "--episodes", "1"],
            "could not place human",
        ),
        (["--episodes", "0"], "--episodes must be >= 1"),
        (["--outcomes-only"], "--outcomes-only needs --json PATH"),
        (["--goal-horizon", "8"], "--goal-horizon applies to trained models"),
        # output paths are checked before any episode runs (README is a file, not a folder)
        (["--json", f"{README}/x.json"], f"--json {README}/x.json: cannot write into"),
        (["--json", str(ROOT / "docs")], "is a directory"),
        (["--video", f"{README}/v"], f"--video {README}/v: cannot write into"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(args, message):
    r = cli(*args, "--no-progress", "--workers", "1")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.slow
def test_orca_success_on_original_suite_is_at_least_0_9():
    res = evaluate(
        [EvalTask("SimpleCircle", "orca")],
        OrcaRobotPolicy,
        episodes=100,
        seed=1000,
        workers=2,
        progress=False,
    )
    assert res["envs"]["SimpleCircle/orca"]["success"] >= 0.9


@pytest.mark.slow
def test_orca_is_fragile_among_social_force_humans_on_diverse_4():
    from socnav_mj.presets import suite

    tasks = [EvalTask(e, m) for e, m in suite("diverse-4")]
    res = evaluate(tasks, OrcaRobotPolicy, episodes=50, seed=1000, workers=2, progress=False)
    agg = res["aggregate"]
    assert agg["success"] < 0.8 and agg["collision"] > 0.2


def test_socnav_eval_prints_the_social_metrics_table(tmp_path):
    out = tmp_path / "m.json"
    r = cli("--env", "SimpleCircle", "--episodes", "3", "--workers", "1", "--metrics", "social",
            "--json", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "| env | policy | path efficiency | irregularity (rad/m) |" in r.stdout
    agg = json.loads(out.read_text())["aggregate"]
    assert 0.5 < agg["path_efficiency_mean"] <= 1.0 and agg["personal_share_mean"] >= 0
    episode = json.loads(out.read_text())["per_episode"]["SimpleCircle"][0]
    assert {"min_ttc", "rms_jerk", "disturbance_speed_near"} <= set(episode)
