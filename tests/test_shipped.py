"""The trained models in models/ are cells of the study, load by name and replay the
evaluation episodes their summaries recorded."""

import json
from pathlib import Path

import pytest

from socnav_mj import presets
from socnav_mj.evaluation import EvalTask
from socnav_mj.policies.checkpoint import shipped_models, shipped_models_dir
from socnav_mj.policies.value_policy import load_value_policy
from socnav_mj.recording import run_episode
from socnav_mj.study import PolicyKind, Regime, model_label

MODELS = shipped_models()
# Summaries record the physics their episodes ran with; those written before two humans
# got a contact margin (physics.human_margin, default 0.08 since) ran with margin 0.
BEFORE_THE_MARGIN = {"human_margin": 0.0}
STUDY = {model_label(r, p).lower() for r in Regime for p in PolicyKind}


def test_shipped_models_are_the_studys_twelve_cells():
    assert len(STUDY) == 12 and set(MODELS) == STUDY


REPO_RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
# models of the retrain (issue 14) waiting, beside their evaluations, to replace models/
RETRAINED = sorted(p.parent for p in (REPO_RESULTS / "retrain").glob("*/model.pt"))
FOLDERS = [shipped_models_dir() / name for name in MODELS] + RETRAINED


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_model_replays_its_first_recorded_episode(folder):
    name = folder.name
    config = json.loads((folder / "config.json").read_text())
    policy = load_value_policy(str(folder))
    assert policy.net.kind == config["policy"]
    summary = json.loads((folder / "eval_diverse-4.json").read_text())
    assert summary["episodes"] >= 200 and "per_episode" not in summary
    original = json.loads((folder / "eval_original.json").read_text())
    (label, outcomes), *_ = original["outcomes"].items()
    assert len(outcomes) == original["episodes"]
    recorded = {"physics": original.get("physics", BEFORE_THE_MARGIN)}
    (task,) = [
        t for t in (EvalTask(*p, recorded) for p in presets.suite("original")) if t.label == label
    ]
    traj = run_episode(task.make_env(), policy, original["seed"])
    assert traj.outcome[0].upper() == outcomes[0], (name, traj.outcome, outcomes[:5])


SHIPPED_SUMMARIES = sorted(shipped_models_dir().glob("*/eval_*.json"))
RESULT_SUMMARIES = sorted(REPO_RESULTS.glob("*.json"))
RETRAINED_SUMMARIES = sorted(REPO_RESULTS.glob("retrain/*/eval_*.json"))
SUMMARIES = SHIPPED_SUMMARIES + RESULT_SUMMARIES + RETRAINED_SUMMARIES


def test_summary_globs_find_the_committed_files():
    # the sweep's four evaluation summaries beside every shipped model, and the docs' own
    assert len(SHIPPED_SUMMARIES) == 4 * len(MODELS) and RESULT_SUMMARIES
    assert RETRAINED and len(RETRAINED_SUMMARIES) >= 3 * len(RETRAINED)


@pytest.mark.parametrize("path", SUMMARIES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_committed_summaries_agree_with_their_episode_outcomes(path):
    """Every rate in a shipped summary is the share of its recorded episode outcomes."""
    doc = json.loads(path.read_text())
    assert set(doc["outcomes"]) == set(doc["envs"])
    for env, letters in doc["outcomes"].items():
        assert len(letters) == doc["episodes"] and set(letters) <= set("SCT")
        for key, letter in (("success", "S"), ("collision", "C"), ("timeout", "T")):
            assert doc["envs"][env][key] == pytest.approx(letters.count(letter) / len(letters))
