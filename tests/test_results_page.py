"""docs/results.md shows the committed sweep results, and those results are the shipped
models' own evaluations: a regenerated table cannot drift from the page unnoticed."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from socnav_mj import sweep
from socnav_mj.policies.checkpoint import shipped_models_dir
from socnav_mj.sweep.plan import shipped_dir

DOCS = Path(__file__).resolve().parents[1] / "docs"
SWEEP_DOCS = DOCS / "results" / "sweep"
TABLE = (SWEEP_DOCS / "table.md").read_text()
RESULTS = json.loads((SWEEP_DOCS / "results.json").read_text())
ROWS, REFERENCE_ROWS = RESULTS["rows"], RESULTS["references"]
KEYS = ("success", "collision", "timeout", "time_to_goal_mean", "discomfort_rate")


def _section(name: str) -> str:
    m = re.search(rf"^## {re.escape(name)}\n\n(.*?)(?=\n## |\Z)", TABLE, re.S | re.M)
    assert m, name
    return m.group(1).strip()


@pytest.mark.parametrize("name", ["diverse-4", "original", "Generalization"])
def test_results_page_quotes_the_committed_tables(name):
    assert _section(name) in (DOCS / "results.md").read_text()


def _shipped_summary(trial: sweep.Trial, suite: str, horizon: float | None) -> dict:
    folder = shipped_dir(trial, shipped_models_dir())
    tag = "" if horizon is None else f"_gh{horizon:g}"
    return json.loads((folder / f"eval_{suite}{tag}.json").read_text())


def test_committed_rows_are_the_shipped_models_evaluations():
    assert len({sweep.Trial(r["policy"], r["regime"]).cell for r in ROWS}) == 12
    multi = 0
    for r in ROWS:
        trials = [sweep.Trial(r["policy"], r["regime"], s) for s in r["seeds"]]
        docs = [_shipped_summary(t, r["suite"], r["goal_horizon"]) for t in trials]
        multi += len(docs) > 1
        assert r["episodes_per_env"] == 200 and all(d["episodes"] == 200 for d in docs)
        assert r["per_seed_success"] == pytest.approx([d["aggregate"]["success"] for d in docs])
        for key in KEYS:  # the row is the mean over the cell's seeds
            mean = sum(d["aggregate"][key] for d in docs) / len(docs)
            assert r[key] == pytest.approx(mean), (trials[0].cell, r["suite"], key)
    assert multi >= 2 * 3  # BL-SARL and CD-SARL over three seeds, on every suite
    suites = {(r["suite"], r["goal_horizon"]) for r in ROWS}
    assert {("original", None), ("diverse-4", None), ("simple", None)} <= suites


def test_reference_rows_are_the_committed_reference_evaluations():
    assert {(r["model"], r["suite"]) for r in REFERENCE_ROWS} >= {
        (REFERENCE_ROWS[0]["model"], "diverse-4"),
        (REFERENCE_ROWS[0]["model"], "original"),
    }
    for r in REFERENCE_ROWS:
        trial = sweep.Trial(r["policy"], r["regime"])
        path = SWEEP_DOCS / "reference" / trial.cell / f"eval_{r['suite']}.json"
        doc = json.loads(path.read_text())
        assert doc["reference"]["path"] == r["path"] and doc["goal_horizon"] is None
        for key in KEYS:
            assert r[key] == pytest.approx(doc["aggregate"][key]), (r["suite"], key)


def _script(relative: str):
    """A script of the repository (not a package module) loaded as a module."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / relative
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _wall_clock_script():
    return _script("bench/sweep_wall_clock.py")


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


def test_readme_headline_is_the_committed_diverse4_rows():
    readme = (DOCS.parent / "README.md").read_text()
    headline = readme.split("## Results: the study's Table 2")[1].split("![Figure 3]")[0]
    got = {}
    for line in headline.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 6 and cells[1].isdigit():
            got[cells[0]] = [float(c.split(" ± ")[0]) for c in cells[2:5]]
    ours = [r for r in ROWS if r["suite"] == "diverse-4" and r["goal_horizon"] is None]
    assert len(got) == 12 and len(ours) == 12
    for r in ours:
        want = [round(r[k], 2) for k in ("success", "collision", "timeout")]
        assert got[r["model"]] == pytest.approx(want, abs=0.0051), r["model"]


def test_generalization_page_shows_the_cross_simulator_table():
    """docs/generalization.md (H9) quotes eval/crossval_table.py's output of the committed
    JSONs, whose runs played the shipped models (same seeds, episodes and planner rule)."""
    table = _script("eval/crossval_table.py")
    page = (DOCS / "generalization.md").read_text()
    rows, refs = table.rows(), table.references()
    assert len(rows) >= 2 + 6 and len(refs) == 4  # the six cells > 0.10 off, at least
    assert "\n".join(rows) in page and "\n".join(refs) in page
    runs = sorted(table.SNT_DIR.glob("*.json")) + sorted(table.CELLS_SNT_DIR.glob("*.json"))
    assert len(runs) >= 2 + 12
    for path in runs:
        doc = json.loads(path.read_text())
        assert (doc["seed"], doc["humans"]) == (1000, "multi"), path.name
        assert doc["model"] is None or doc["planner_test"] == "crowdnav", path.name
        assert set(doc["envs"]) == {"LargeCircle", "LargeSquare", "DenseCircle", "DenseSquare"}
        for env in doc["envs"].values():
            n, letters = env["episodes"], env["outcomes"]
            assert len(letters) == n and env["success"] == letters.count("S") / n


def test_cross_simulator_rows_of_models_staged_elsewhere(tmp_path):
    """``--models``/``--snt``: a staged cell's row, gaps hand-computed against the study's
    BL-SARL (0.83 / 0.17 / 0.00); cells without a cross-evaluation are left out."""
    table = _script("eval/crossval_table.py")
    models, snt = tmp_path / "models", tmp_path / "snt"
    (models / "bl-sarl").mkdir(parents=True)
    snt.mkdir()
    here = {"aggregate": {"success": 0.9, "collision": 0.1, "timeout": 0.0}}
    (models / "bl-sarl" / "eval_diverse-4.json").write_text(json.dumps(here))
    there = {"mean": {"success": 0.8, "collision": 0.15, "timeout": 0.05}}
    (snt / "bl-sarl.json").write_text(json.dumps(there))
    rows = table.rows(models, snt)
    assert rows[2:] == [
        "| BL-SARL | 0.90 / 0.10 / 0.00 | 0.80 / 0.15 / 0.05 | 0.83 / 0.17 / 0.00 "
        "| +0.07 | +0.10 | -0.03 |"
    ]
    assert table.main(["--snt", str(tmp_path / "missing")]) == 2
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit) as empty:
        table.main(["--models", str(models), "--snt", str(tmp_path / "empty")])
    assert empty.value.code == 2


def test_generalization_page_shows_the_retrain_table():
    """docs/generalization.md quotes eval/retrain_table.py's rows of the shipped models."""
    table = _script("eval/retrain_table.py")
    rows = table.rows()
    assert len(rows) == 2 + 12
    assert "\n".join(rows) in (DOCS / "generalization.md").read_text()


def test_retrain_table_means_a_cells_seeds_and_splits_its_gap(tmp_path):
    """eval/retrain_table.py: two seed folders of BL-SARL averaged, the gap to the study's
    BL-SARL (0.83 / 0.17 / 0.00) split into collisions and timeouts by hand; a folder of
    another cell's name (bl-sarl-old) is not a seed; no summaries at all exits 2."""
    table = _script("eval/retrain_table.py")
    models, before = tmp_path / "models", tmp_path / "before"
    for folder, agg in (
        (models / "bl-sarl", (0.9, 0.1, 0.0)),
        (models / "bl-sarl-s1", (0.8, 0.1, 0.1)),
        (models / "bl-sarl-old", (0.0, 1.0, 0.0)),
        (before / "bl-sarl", (0.5, 0.0, 0.5)),
    ):
        folder.mkdir(parents=True)
        doc = {"aggregate": dict(zip(("success", "collision", "timeout"), agg, strict=True))}
        (folder / "eval_diverse-4.json").write_text(json.dumps(doc))
    assert table.rows(models, before)[2:] == [
        "| BL-SARL | 2 | 0.85 / 0.10 / 0.05 | 0.50 / 0.00 / 0.50 | 0.83 / 0.17 / 0.00 "
        "| +0.02 | +0.07 | -0.05 |"
    ]
    (tmp_path / "empty").mkdir()
    assert table.main(["--models", str(tmp_path / "missing")]) == 2
    with pytest.raises(SystemExit) as empty:
        table.main(["--models", str(tmp_path / "empty"), "--before", str(before)])
    assert empty.value.code == 2


def test_beyond_diverse4_table_rows_are_the_suites_aggregates(tmp_path):
    """eval/general_table.py: a cell's sparse and far aggregates beside its Diverse-4 row,
    the far suite's worst environment named; cells with neither suite are left out."""
    table = _script("eval/general_table.py")
    models, general = tmp_path / "models", tmp_path / "general"
    for cell in ("d-sarl", "bl-cadrl"):
        (models / cell).mkdir(parents=True)
        agg = {"success": 0.9, "collision": 0.05, "timeout": 0.05}
        (models / cell / "eval_diverse-4.json").write_text(json.dumps({"aggregate": agg}))
    general.mkdir()
    far = {
        "aggregate": {"success": 0.75, "collision": 0.2, "timeout": 0.05},
        "envs": {"FarCircle/diverse": {"success": 0.9}, "FarSquare/diverse": {"success": 0.6}},
    }
    (general / "d-sarl_far.json").write_text(json.dumps(far))
    assert table.rows(models, general)[2:] == [
        "| D-SARL | 0.90 / 0.05 / 0.05 |  | 0.75 / 0.20 / 0.05 | FarSquare 0.60 |"
    ]
    assert table.main(["--models", str(models), "--general", str(models)]) == 2  # no suites


def test_lstm_nearest_k_diagnostic_replays_the_model_when_k_covers_the_crowd(capsys):
    """eval/lstm_nearest_k.py: K at least the crowd's size changes nothing (SimpleCircle's
    5 humans), the patched network is restored, and a non-LSTM model is refused."""
    from socnav_mj.policies import networks

    script = _script("eval/lstm_nearest_k.py")
    model = str(shipped_models_dir() / "bl-lstm-rl")
    args = ["--model", model, "--env", "SimpleCircle", "--human-model", "orca"]
    assert script.main([*args, "--episodes", "2", "--k", "5", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split(":")[0].split()[-2:] for line in lines] == [
        ["all", "humans"], ["nearest", "5"], ["nearest", "1"]
    ]  # fmt: skip
    assert lines[0].split(":")[1] == lines[1].split(":")[1]
    assert networks.LSTMRL.forward is script._forward
    with pytest.raises(SystemExit) as exit_:
        script.main(["--model", str(shipped_models_dir() / "bl-sarl"), "--episodes", "1"])
    assert exit_.value.code == 2 and "is not an LSTM-RL model" in capsys.readouterr().err


def test_lstm_diagnostic_hides_the_humans_who_stand(capsys):
    """--hide-standing S: a human observed slower than S m/s is not read at all (the value
    equals the network's on the moving human alone); S = 0 hides nobody."""
    import torch

    from socnav_mj.policies import networks

    script = _script("eval/lstm_nearest_k.py")
    torch.manual_seed(0)
    net = networks.LSTMRL().eval()
    x = torch.randn(3, 2, 13)
    x[:, 1, :6] = x[:, 0, :6]  # every row carries the same robot state
    x[:, 0, script.HUMAN_VELOCITY] = torch.tensor([0.03, -0.04])  # 0.05 m/s: standing
    x[:, 1, script.HUMAN_VELOCITY] = torch.tensor([0.6, 0.8])
    mask = torch.ones(3, 2, dtype=torch.bool)
    try:
        script._min_speed = 0.1
        seen = script._forward_seen(net, x, mask)
    finally:
        script._min_speed = None
    alone = net(x[:, 1:], mask[:, 1:])  # equal up to the float order of a masked step
    torch.testing.assert_close(seen, alone, rtol=1e-5, atol=1e-6)
    assert (seen - net(x, mask)).abs().min() > 1e-5  # reading the standing human differs
    model = str(shipped_models_dir() / "bl-lstm-rl")
    args = ["--model", model, "--env", "SimpleCircle", "--human-model", "orca", "--episodes", "2"]
    assert script.main([*args, "--k", "--hide-standing", "0"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and "moving >= 0 m/s" in lines[1]
    assert lines[0].split(":")[1] == lines[1].split(":")[1]
    assert networks.LSTMRL.forward is script._forward and script._min_speed is None


def _timeout_traj(robot_path, human_path, human_vel):
    """A 140-step (35 s) recorded timeout with one human, from per-step arrays."""
    from socnav_mj.trajectory import Trajectory

    t = len(robot_path) - 1
    return Trajectory(
        env_name="DenseSquare", seed=0, dt=0.25, time_limit=35.0, robot_radius=0.3,
        robot_v_pref=1.0, robot_start=np.array([0.0, -4.0]), robot_goal=np.array([0.0, 4.0]),
        human_radii=np.array([0.3]), human_goals=np.zeros((1, 2)),
        human_models=np.zeros(1, np.int8), robot_pos=np.asarray(robot_path, float),
        robot_vel=np.zeros((t + 1, 2)), human_pos=np.asarray(human_path, float)[:, None],
        human_vel=np.asarray(human_vel, float)[:, None], standing=np.zeros((t + 1, 1), bool),
        actions=np.zeros((t, 2)), rewards=np.zeros(t), d_min=np.zeros(t),
        collision=np.zeros(t, bool), pair_steps=np.zeros(0, int), pair_codes=np.zeros(0, int),
        outcome="timeout",
    )  # fmt: skip


def test_timeout_kinds_sorts_stalled_among_people_in_the_open_and_roaming():
    """eval/timeout_kinds.py by hand: the robot's last 10 s (41 states at dt 0.25) decide."""
    script = _script("eval/timeout_kinds.py")
    n = 141
    ys = np.concatenate([np.linspace(-4.0, 0.0, n - 41), np.zeros(41)])
    stalled = np.stack([np.zeros(n), ys], axis=1)  # drives 4 m up (half way), then stops
    stand = np.tile([0.0, 1.2], (n, 1))  # 1.2 m centre to centre: 0.6 m surface gap
    kind, reach, nearest, standing = script.kind_of(
        _timeout_traj(stalled, stand, np.zeros((n, 2))), 1.0
    )
    assert (kind, standing) == ("stalled among people", 1.0)
    assert reach == pytest.approx(0.5) and nearest == pytest.approx(0.6)
    walking = np.tile([0.0, 1.2], (n, 1)), np.tile([0.5, 0.0], (n, 1))  # 0.5 m/s: not standing
    assert script.kind_of(_timeout_traj(stalled, *walking), 1.0)[3] == 0.0
    far = np.tile([5.0, 5.0], (n, 1))
    assert script.kind_of(_timeout_traj(stalled, far, np.zeros((n, 2))), 1.0)[0] == (
        "stalled in the open"
    )
    circling = stalled.copy()
    circling[-41:, 0] = np.linspace(0.0, 2.5, 41)  # 2.5 m sideways in the last 10 s
    assert script.kind_of(_timeout_traj(circling, far, np.zeros((n, 2))), 1.0)[0] == "roaming"
    assert script.kind_of(_timeout_traj(stalled, stand, np.zeros((n, 2))), 0.5)[0] == (
        "stalled in the open"  # 0.6 m is not within --near 0.5
    )


def test_timeout_kinds_replays_each_timeout_of_an_evaluation(tmp_path, capsys):
    """main: every 'T' of the JSON's letters is replayed under the JSON's overrides (a
    replay that does not time out is an error), and the summary counts them."""
    from socnav_mj import evaluation
    from socnav_mj.policies.factory import policy_factory

    script = _script("eval/timeout_kinds.py")
    model = str(shipped_models_dir() / "bl-lstm-rl")
    task = evaluation.EvalTask("SimpleCircle", "orca", {"time_limit": 4.0})
    res = evaluation.evaluate(
        [task], policy_factory(None, model, None), episodes=3, seed=1000, workers=1,
        progress=False,
    )  # fmt: skip
    letters = "".join(e["outcome"][0].upper() for e in res["episodes"][task.label])
    assert letters == "TTT"  # 4 s: no robot reaches a goal 8 m away
    doc = {"seed": 1000, "overrides": {"time_limit": 4.0}, "outcomes": {task.label: letters}}
    (tmp_path / "e.json").write_text(json.dumps(doc))
    assert script.main(["--json", str(tmp_path / "e.json"), "--model", model]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert "3 timeouts of 3 episodes" in out[0] and len(out) == 2 + 3 + 1
    assert [row.split()[0] for row in out[2:5]] == ["1000", "1001", "1002"]
    assert out[-1].startswith("stalled") or out[-1].startswith("roaming")
    doc["outcomes"][task.label] = "STT"  # only the letters 'T' are replayed
    (tmp_path / "e.json").write_text(json.dumps(doc))
    assert script.main(["--json", str(tmp_path / "e.json"), "--model", model]) == 0
    assert "2 timeouts of 3 episodes" in capsys.readouterr().out
    task = evaluation.EvalTask("SimpleCircle", "orca")  # 25 s: most episodes end otherwise
    res = evaluation.evaluate(
        [task], policy_factory(None, model, None), episodes=3, seed=1000, workers=1,
        progress=False,
    )  # fmt: skip
    ended = [(e["seed"], e["outcome"]) for e in res["episodes"][task.label]]
    seed, outcome = next((s, o) for s, o in ended if o != "timeout")
    doc["overrides"], doc["outcomes"][task.label] = {}, "TTT"  # a wrong 'T' at that seed
    (tmp_path / "e.json").write_text(json.dumps(doc))
    with pytest.raises(SystemExit, match=f"seed {seed} replayed as {outcome}"):
        script.main(["--json", str(tmp_path / "e.json"), "--model", model])


def _cell(folder: Path, net, letters: str, wall: float, sgd: float) -> Path:
    from socnav_mj.policies.checkpoint import save_model

    folder.mkdir(parents=True)
    save_model(folder / "model.pt", net, {"name": folder.name})
    train = {"rl_episodes": 10, "train_batches": 100}
    (folder / "config.json").write_text(json.dumps({"train": train}))
    timing = {"il_sampling": 30.0, "il_sgd": 30.0, "rl_sampling": 60.0, "rl_sgd": sgd}
    (folder / "timing.json").write_text(json.dumps(timing))
    summary = {"wall_s": wall, "outcomes": {"SimpleCircle": letters}}
    (folder / "eval_original.json").write_text(json.dumps(summary))
    return folder


def test_clean_run_check_tells_the_shipped_model_from_another(tmp_path, capsys):
    import torch

    from socnav_mj.policies.networks import make_network

    script = _script("bench/clean_run.py")
    torch.manual_seed(0)
    net = make_network("cadrl")
    _cell(tmp_path / "models" / "bl-cadrl", net, "SSCT", 120.0, 1200.0)
    _cell(tmp_path / "rerun" / "bl-cadrl", net, "SSCT", 60.0, 300.0)
    sweep.record_sitting(tmp_path / "rerun", 0.0, 900.0, 2, ["bl-cadrl-s0"])
    args = ["clean_run.py", str(tmp_path / "rerun"), "--models", str(tmp_path / "models")]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("sys.argv", args)
        assert script.main() == 0
        # (30 + 30 + 60 + 300) s = 7.0 min; 300 s / (10 x 100) minibatches = 300 ms
        out = capsys.readouterr().out
        assert "| bl-cadrl | yes | 7.0 | 22.0 | 300.00 / 1200.00 | 1.0 |" in out
        assert "(union of its sittings): 15.0 min" in out
        # one more letter off, and weights that differ in one element
        _cell(tmp_path / "other" / "bl-cadrl", net, "SSCC", 60.0, 300.0)
        with torch.no_grad():
            net.value[0].bias[0] += 1.0
        _cell(tmp_path / "other2" / "bl-cadrl", net, "SSCT", 60.0, 300.0)
        for folder, what in (("other", "eval_original.json outcomes"), ("other2", "weights")):
            mp.setattr("sys.argv", ["clean_run.py", str(tmp_path / folder), *args[2:]])
            assert script.main() == 1
            assert f"| bl-cadrl | NO: {what} |" in capsys.readouterr().out
        # both recorded their machines: the row says what differed between them
        for folder, cpu in (("models", "Intel Xeon"), ("other2", "AMD EPYC")):
            rec = [{"cpu": cpu, "torch_cpu_capability": "AVX2", "versions": {"torch": "2.13.0"}}]
            (tmp_path / folder / "bl-cadrl" / "machines.json").write_text(json.dumps(rec))
        mp.setattr("sys.argv", ["clean_run.py", str(tmp_path / "other2"), *args[2:]])
        assert script.main() == 1
        out = capsys.readouterr().out
        assert "| bl-cadrl | NO: weights (trained on another machine: cpu) |" in out
        mp.setattr("sys.argv", ["clean_run.py", str(tmp_path / "models" / "bl-cadrl"), *args[2:]])
        assert script.main() == 2  # no cell folder inside


def test_clean_run_page_is_what_the_check_prints_for_the_committed_cells(capsys):
    """docs/results/clean/README.md quotes ``bench/clean_run.py docs/results/clean``: each
    committed re-run cell's row (the shipped model or what differs) and the sittings' total."""
    script = _script("bench/clean_run.py")
    clean = DOCS / "results" / "clean"
    cells = sorted(p.name for p in clean.iterdir() if (p / "timing.json").exists())
    assert len(cells) >= 4
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("sys.argv", ["clean_run.py", str(clean)])
        code = script.main()
    out = capsys.readouterr().out
    assert code == (1 if "| NO: " in out else 0)
    lstm = [c for c in cells if c.endswith("lstm-rl")]
    assert len(lstm) == 4 and all(f"| {c} | yes |" in out for c in lstm)
    page = (clean / "README.md").read_text()
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) == len(cells) + 1  # the header and one row per cell
    for row in rows:
        assert row in page, row
    wall = float(re.search(r"union of its sittings\): ([\d.]+) min", out).group(1))
    assert f"{wall:.1f} min" in page


def test_kernel_bits_check_compares_each_kernel_settings_weights_with_the_default(
    tmp_path, capsys, monkeypatch
):
    import torch

    from socnav_mj.policies.checkpoint import save_model
    from socnav_mj.policies.networks import make_network

    script = _script("bench/kernel_bits.py")
    torch.manual_seed(0)
    net = make_network("sarl")
    save_model(tmp_path / "a.pt", net, {"name": "a"})
    save_model(tmp_path / "b.pt", net, {"name": "b"})  # other meta, same weights
    with torch.no_grad():
        next(net.parameters()).view(-1)[0] += 1e-7  # one element, one ulp-sized step
    save_model(tmp_path / "c.pt", net, {"name": "c"})
    a, b, c = (script.weights_md5(tmp_path / f"{n}.pt") for n in "abc")
    assert a == b != c
    # each setting trains in its own process with only its own kernel variables set
    seen = []

    def fake_imitate(out, policy, il_episodes, env_vars):
        seen.append((policy, il_episodes, env_vars))
        return c if env_vars.get("MKL_CBWR") else a

    monkeypatch.setattr(script, "imitate", fake_imitate)
    monkeypatch.setattr("sys.argv", ["kernel_bits.py", "--il-episodes", "5"])
    assert script.main() == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    assert rows == [
        f"| default | {a} | yes |",
        f"| MKL_CBWR=COMPATIBLE | {c} | NO |",
        f"| ATEN_CPU_CAPABILITY=default | {a} | yes |",
        f"| NPY_DISABLE_CPU_FEATURES=X86_V3 X86_V4 | {a} | yes |",
    ]
    assert [s[:2] for s in seen] == [("sarl", 5)] * 4 and seen[0][2] == {}
    monkeypatch.setattr("sys.argv", ["kernel_bits.py", "--il-episodes", "0"])
    assert script.main() == 2


def test_rvo2_build_bench_hashes_the_same_solves_and_refuses_bad_input(tmp_path, capsys):
    script = _script("bench/bench_rvo2_build.py")
    a, b = script.workload(3), script.workload(3)
    assert a["digest"] == b["digest"] and len(a["digest"]) == 64  # seeded crowds
    assert {k for k in a if k not in ("digest", "module")} == {"6", "6w", "21", "21w"}
    assert script.workload(4)["digest"] != a["digest"]
    doc = {"wall_s": 1.0, "envs": [{"wall_s": 2.0, "success": 0.5}], "per_episode": {"x": [1]}}
    assert script.without_walls(doc) == {"envs": [{"success": 0.5}], "per_episode": {"x": [1]}}
    (tmp_path / "o0").mkdir()
    (tmp_path / "rel").mkdir()
    with pytest.MonkeyPatch.context() as mp:
        argv = ["bench_rvo2_build.py", "--builds", str(tmp_path / "o0"), str(tmp_path / "rel")]
        mp.setattr("sys.argv", argv)
        assert script.main() == 2
        assert "no rvo2 extension in" in capsys.readouterr().err
        mp.setattr("sys.argv", [*argv, "--rounds", "0"])
        assert script.main() == 2


def test_shell_bench_finds_the_same_contacts_both_ways(capsys):
    """bench/bench_shells.py's claim rests on both vector worlds touching alike: its
    walked DenseSquare state has contacts, the same with pairs as with shells."""
    script = _script("bench/bench_shells.py")
    script.compare("DenseSquare", 2, blocks=1, reps=10)
    out = capsys.readouterr().out
    head = out.splitlines()[0]
    assert "(same)" in head, out
    assert int(head.split("contacts ")[1].split(" /")[0]) > 0, out
    assert "mj_step" in out and "pairs/shells" in out


def test_world_layout_bench_finds_the_same_contacts_in_a_row_and_a_grid(capsys):
    """bench/bench_world_layout.py compares layouts that touch alike: 5 worlds are a 3 x 2
    grid or a row out to 400 m, with the same contacts."""
    script = _script("bench/bench_world_layout.py")
    script.compare("DenseSquare", 5, blocks=1, reps=10)
    out = capsys.readouterr().out
    head = out.splitlines()[0]
    assert "out to 200 m (grid) / 400 m (row)" in head and "(same)" in head, out
    assert int(head.split("contacts ")[1].split(" /")[0]) > 0, out
    assert "mj_collision" in out and "grid/row" in out


def test_actuation_bench_checks_both_worlds_end_bit_for_bit_alike(capsys):
    """bench/bench_actuation.py times the actuated and the damped vector world only after
    a control step from the walked state ends in the same floats in both."""
    script = _script("bench/bench_actuation.py")
    assert script.compare("DenseSquare", 3, blocks=1, reps=10) is True
    out = capsys.readouterr().out
    head = out.splitlines()[0]
    assert "126 actuators / 0" in head and "bit for bit the same" in head, out
    assert int(head.split("; ")[1].split()[0]) > 0, out  # contacts in the walked state
    assert "actuators/damping" in out


def test_rvo2_native_bench_runs_both_paths_on_the_same_floats(capsys):
    """bench/bench_rvo2_native.py prints a row per crowd size after checking that the
    compiled path and rvo2's Python calls give the same velocities."""
    script = _script("bench/bench_rvo2_native.py")
    argv = ["bench_rvo2_native.py", "--worlds", "2", "--agents", "3", "7"]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("sys.argv", [*argv, "--rounds", "1", "--steps", "4"])
        script.main()
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert [r[:2] for r in rows] == [["2", "3"], ["2", "7"]]
    assert all(r[6].endswith("x") and float(r[6][:-1]) > 0 for r in rows), rows
