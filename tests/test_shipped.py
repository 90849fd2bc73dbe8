"""The trained models in models/ are the study's twelve, load by name and replay the
evaluation episodes their summaries recorded."""

import json

import pytest

from socnav_mj import presets
from socnav_mj.evaluation import EvalTask
from socnav_mj.learning.regimes import REGIMES
from socnav_mj.policies.checkpoint import shipped_models, shipped_models_dir
from socnav_mj.policies.value_policy import load_value_policy
from socnav_mj.recording import run_episode

MODELS = shipped_models()
STUDY = {
    f"{prefix.lower()}-{policy}"
    for prefix, _ in REGIMES.values()
    for policy in ("cadrl", "lstm-rl", "sarl")
}


def test_the_twelve_study_models_are_shipped():
    assert len(STUDY) == 12
    assert sorted(STUDY - set(MODELS)) == []


@pytest.mark.parametrize("name", MODELS)
def test_shipped_model_replays_its_first_recorded_episode(name):
    folder = shipped_models_dir() / name
    config = json.loads((folder / "config.json").read_text())
    policy = load_value_policy(name)
    assert policy.net.kind == config["policy"]
    summary = json.loads((folder / "eval_diverse-4.json").read_text())
    assert summary["episodes"] >= 200 and "per_episode" not in summary
    original = json.loads((folder / "eval_original.json").read_text())
    (label, outcomes), *_ = original["outcomes"].items()
    assert len(outcomes) == original["episodes"]
    (task,) = [EvalTask(e, m) for e, m in presets.suite("original") if EvalTask(e, m).label == label]
    traj = run_episode(task.make_env(), policy, original["seed"])
    assert traj.outcome[0].upper() == outcomes[0], (name, traj.outcome, outcomes[:5])
