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


def test_wall_clock_replay_starts_a_fork_once_its_donor_reached_the_shared_checkpoint():
    script = _wall_clock_script()
    job = script.Job
    jobs = [
        job("bl", 10),
        job("c", 6, donor="bl", after=5),  # waits for bl's checkpoint at t = 5
        job("cd", 4, donor="bl", after=5),
        job("d", 8),  # not a fork: takes the second worker at once
    ]
    # t=0: bl, d (c, cd wait); t=8: d ends, bl at 8 >= 5: c starts (8-14); t=10: bl ends,
    # cd starts (10-14)
    assert script.replay(jobs, 2) == {"bl": (0, 10), "d": (0, 8), "c": (8, 14), "cd": (10, 14)}
    # three workers: c starts when bl reaches 5, while d still runs; cd at 8 when d ends
    assert script.replay(jobs, 3) == {"bl": (0, 10), "d": (0, 8), "c": (5, 11), "cd": (8, 12)}
    # a fork whose donor is not in the sweep trains from scratch at once
    assert script.replay([job("c", 6, donor="bl", after=5)], 1) == {"c": (0, 6)}
