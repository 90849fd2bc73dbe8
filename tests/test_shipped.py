"""The trained models in models/ load by name and drive an episode."""

import json

import pytest

from socnav_mj.env import SocNavEnv
from socnav_mj.policies.checkpoint import shipped_models, shipped_models_dir
from socnav_mj.policies.value_policy import load_value_policy
from socnav_mj.recording import Recorder, run_episode

MODELS = shipped_models()


def test_the_study_models_are_shipped():
    assert {"bl-sarl", "cd-sarl"} <= set(MODELS)


@pytest.mark.parametrize("name", MODELS)
def test_shipped_model_runs_an_episode(name):
    folder = shipped_models_dir() / name
    config = json.loads((folder / "config.json").read_text())
    policy = load_value_policy(name)
    assert policy.net.kind == config["policy"]
    summary = json.loads((folder / "eval_diverse-4.json").read_text())
    assert summary["episodes"] >= 200 and "per_episode" not in summary
    traj = run_episode(Recorder(SocNavEnv("SimpleCircle")), policy, 1000)
    assert traj.n_steps > 0 and traj.outcome in ("success", "collision", "timeout")
