"""eval/snt_crosseval.py: the bridge that plays socnav_mj policies in the study's simulator.

The study's simulator itself is not installed in CI; these tests pin the parent's side: the
worker's states become the same observation and prediction the planner gets from our env,
the summary is the hand-computed one, and bad input is a one-line exit 2 before any work.
"""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from socnav_mj.env import SocNavEnv
from socnav_mj.policies.value_policy import load_value_policy

SCRIPT = Path(__file__).resolve().parents[1] / "eval" / "snt_crosseval.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("snt_crosseval", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _ask(obs: dict, predicted: dict) -> dict:
    """What the worker sends: plain lists of the present humans, as JSON would carry them."""
    sel = obs["humans_mask"] > 0.5
    nxt = obs["humans"][sel].copy()
    nxt[:, 0:2] = predicted["positions"][predicted["mask"] > 0.5]
    nxt[:, 2:4] = predicted["velocities"][predicted["mask"] > 0.5]
    ask = {"robot": obs["robot"].tolist(), "humans": obs["humans"][sel].tolist()}
    ask["next"] = nxt.tolist()
    return json.loads(json.dumps(ask))


@pytest.mark.parametrize("model", ["cd-sarl", "bl-lstm-rl", "bl-cadrl"])
def test_the_bridge_chooses_what_the_policy_chooses_in_our_env(script, model):
    env = SocNavEnv("DenseCircle", human_model="diverse")
    policy = load_value_policy(model)
    act = script.planner_actor(policy)
    obs, _ = env.reset(seed=3)
    compared = 0
    for _ in range(12):
        predicted = env.predict_humans()
        ours = policy.act(obs, predicted)
        np.testing.assert_allclose(act(_ask(obs, predicted)), ours, atol=1e-12)
        compared += 1
        obs, _, terminated, truncated, _ = env.step(ours)
        if terminated or truncated:
            break
    assert compared >= 4


def test_summary_is_the_hand_computed_one(script):
    s = script.summarise("SSCT", [10.0, 12.0, 3.0, 34.0])
    assert (s["success"], s["collision"], s["timeout"]) == (0.5, 0.25, 0.25)
    assert s["time_to_goal"] == 11.0 and s["episodes"] == 4 and s["outcomes"] == "SSCT"
    assert 0 < s["success_ci95"][0] < 0.5 < s["success_ci95"][1] < 1
    assert "simulator_errors" not in s


def test_episodes_the_study_simulator_could_not_finish_are_counted_apart(script):
    s = script.summarise("SESCT", [10.0, 4.0, 12.0, 3.0, 34.0], moved="SESXT")
    assert (s["success"], s["collision"], s["timeout"]) == (0.5, 0.25, 0.25)
    assert s["episodes"] == 4 and s["simulator_errors"] == 1 and s["time_to_goal"] == 11.0
    assert s["outcomes"] == "SSCT" and s["outcomes_with_errors"] == "SESCT"
    assert s["moved_outcomes"] == "SSXT" and s["collisions_without_contact"] == 1.0
    error = {"outcome": "E", "steps": 7, "moved_contact_steps": [2], "time": 1.75}
    assert script.moved_outcome(error) == "E"
    assert "1 stopped" in script.errors_note(s) and script.errors_note({}) == ""


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policy", "orca", "--envs", "Corridor"], "unknown env 'Corridor'"),
        (["--policy", "orca", "--snt-repo", "/nonexistent"], "no SNT checkout at /nonexistent"),
        (["--episodes", "0", "--policy", "orca"], "--episodes must be >= 1"),
        ([], "name a policy"),
        (["--crowdnav-model", "/nonexistent"], "has no policy.config"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(script, capsys, argv, message):
    assert script.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_an_unknown_model_fails_before_the_worker_starts(script, capsys, tmp_path):
    repo = tmp_path / "snt"
    (repo / "crowd_sim").mkdir(parents=True)
    argv = ["--model", "no-such-model", "--snt-repo", str(repo), "--snt-python", "/bin/true"]
    assert script.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "no-such-model" in err and "\n" not in err


def test_json_lines_worker_round_trips_and_reports_a_dying_worker():
    import sys

    from socnav_mj.foreign import JsonLinesWorker, WorkerError

    echo = "import json,sys\nfor l in sys.stdin: print(json.dumps({'got': json.loads(l)}),"
    echo += " flush=True)"
    worker = JsonLinesWorker("echo", [sys.executable, "-c", echo])
    worker.send({"x": [1, 2.5]})
    assert worker.receive() == {"got": {"x": [1, 2.5]}}
    worker.close()
    dying = "import sys; print('warming up', file=sys.stderr); sys.exit('no crowd_sim here')"
    with pytest.raises(WorkerError, match="the SNT worker failed: no crowd_sim here"):
        JsonLinesWorker("SNT", [sys.executable, "-c", dying]).receive()
