"""docs/results.md shows the committed sweep results, and those results are the shipped
models' own evaluations: a regenerated table cannot drift from the page unnoticed."""

import json
import re
from pathlib import Path

import pytest

from socnav_mj import sweep
from socnav_mj.policies.checkpoint import shipped_models_dir

DOCS = Path(__file__).resolve().parents[1] / "docs"
TABLE = (DOCS / "results" / "sweep" / "table.md").read_text()
ROWS = json.loads((DOCS / "results" / "sweep" / "results.json").read_text())["rows"]


def _section(name: str) -> str:
    m = re.search(rf"^## {re.escape(name)}\n\n(.*?)(?=\n## |\Z)", TABLE, re.S | re.M)
    assert m, name
    return m.group(1).strip()


@pytest.mark.parametrize(
    "name", ["diverse-4", "diverse-4 (goal horizon 8 m)", "original", "Generalization"]
)
def test_results_page_quotes_the_committed_tables(name):
    assert _section(name) in (DOCS / "results.md").read_text()


def test_committed_rows_are_the_shipped_models_evaluations():
    assert len({sweep.Trial(r["policy"], r["regime"]).cell for r in ROWS}) == 12
    for r in ROWS:
        cell = sweep.Trial(r["policy"], r["regime"]).cell
        tag = "" if r["goal_horizon"] is None else f"_gh{r['goal_horizon']:g}"
        shipped = json.loads(
            (shipped_models_dir() / cell / f"eval_{r['suite']}{tag}.json").read_text()
        )
        assert r["episodes_per_env"] == shipped["episodes"] == 200
        for key in ("success", "collision", "timeout", "time_to_goal_mean", "discomfort_rate"):
            assert r[key] == pytest.approx(shipped["aggregate"][key]), (cell, r["suite"], key)
    suites = {(r["suite"], r["goal_horizon"]) for r in ROWS}
    assert suites == {("original", None), ("diverse-4", None), ("simple", None), ("diverse-4", 8.0)}


def _wall_clock_script():
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "bench" / "sweep_wall_clock.py"
    spec = importlib.util.spec_from_file_location("sweep_wall_clock", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_wall_clock_replay_hands_each_trial_to_the_first_free_worker():
    makespan = _wall_clock_script().makespan
    # 10 | 7 -> worker 2 free at 7 takes 5 (12), worker 1 free at 10 takes 4 (14)
    assert makespan([10, 7, 5, 4], 2) == 14
    assert makespan([10, 7, 5, 4], 1) == 26 and makespan([3], 4) == 3
