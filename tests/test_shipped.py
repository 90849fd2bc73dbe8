"""The trained models in models/ are cells of the study, load by name and replay the
evaluation episodes their summaries recorded."""

import json
import re
from pathlib import Path

import pytest

from socnav_mj import presets
from socnav_mj.evaluation import EvalTask
from socnav_mj.policies.checkpoint import shipped_models, shipped_models_dir
from socnav_mj.policies.value_policy import load_value_policy
from socnav_mj.recording import run_episode
from socnav_mj.study import PolicyKind, Regime, model_label
from socnav_mj.sweep import Trial

MODELS = shipped_models()
STUDY = {model_label(r, p).lower() for r in Regime for p in PolicyKind}
FOLDERS = [shipped_models_dir() / name for name in MODELS]


def test_shipped_models_are_the_studys_twelve_cells_and_their_extra_seeds():
    cells = {re.sub(r"-s\d+$", "", name) for name in MODELS}
    assert len(STUDY) == 12 and cells == STUDY
    for folder in FOLDERS:  # a further seed's folder says its seed; each cell's first ships
        config = json.loads((folder / "config.json").read_text())
        trial = Trial(config["policy"], config["regime"], int(config["seed"]))
        assert folder.name in (trial.cell, trial.name), folder.name


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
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
    recorded = {"physics": original["physics"]}
    (task,) = [
        t for t in (EvalTask(*p, recorded) for p in presets.suite("original")) if t.label == label
    ]
    traj = run_episode(task.make_env(), policy, original["seed"])
    assert traj.outcome[0].upper() == outcomes[0], (name, traj.outcome, outcomes[:5])


SHIPPED_SUMMARIES = sorted(shipped_models_dir().glob("*/eval_*.json"))
REPO_RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
# the docs' own summaries (of the models shipped before the retrain too), and the reference
# weights' evaluations beside the sweep's table
RESULT_SUMMARIES = sorted(REPO_RESULTS.glob("*.json")) + sorted(
    REPO_RESULTS.glob("previous_models/*.json")
)
REFERENCE_SUMMARIES = sorted(REPO_RESULTS.glob("sweep/reference/*/eval_*.json"))
SUMMARIES = SHIPPED_SUMMARIES + RESULT_SUMMARIES + REFERENCE_SUMMARIES


def test_summary_globs_find_the_committed_files():
    # the sweep's summaries beside every shipped model (original, simple, Diverse-4), the docs' own
    assert len(SHIPPED_SUMMARIES) >= 3 * len(MODELS) and len(MODELS) >= 12
    assert RESULT_SUMMARIES and len(REFERENCE_SUMMARIES) >= 2


@pytest.mark.parametrize("path", SUMMARIES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_committed_summaries_agree_with_their_episode_outcomes(path):
    """Every rate in a shipped summary is the share of its recorded episode outcomes."""
    doc = json.loads(path.read_text())
    assert set(doc["outcomes"]) == set(doc["envs"])
    for env, letters in doc["outcomes"].items():
        assert len(letters) == doc["episodes"] and set(letters) <= set("SCT")
        for key, letter in (("success", "S"), ("collision", "C"), ("timeout", "T")):
            assert doc["envs"][env][key] == pytest.approx(letters.count(letter) / len(letters))


def test_a_wheel_ships_every_data_file_of_the_package():
    """pyproject's package-data globs cover every non-Python file git tracks inside the
    package (models' curves and summaries, scenes): a wheel once dropped val.csv and
    probe.csv. Python files and __pycache__ are packaged as modules, not data."""
    import fnmatch
    import subprocess
    import tomllib

    root = Path(__file__).resolve().parents[1]
    globs = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]
    listed = subprocess.run(
        ["git", "ls-files", "socnav_mj"], cwd=root, capture_output=True, text=True
    )
    tracked = listed.stdout.split() if listed.returncode == 0 else []
    if not tracked:  # an unpacked sdist or an archive: git lists nothing or fails
        pytest.skip("not a git checkout")
    data = [f for f in tracked if not f.endswith(".py")]
    assert any(f.endswith("val.csv") for f in data) and any(f.endswith(".xml") for f in data)
    for f in data:
        shipped = False
        for package, patterns in globs.items():
            prefix = package.replace(".", "/") + "/"
            if f.startswith(prefix):
                rest = f[len(prefix) :]
                shipped |= any(fnmatch.fnmatchcase(rest, pat) for pat in patterns)
        assert shipped, f"{f} is tracked but no package-data glob ships it"
