import csv
import json
import re
import shutil
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.learning.exploration import EpsilonRandom
from socnav_mj.learning.explorer import explore_episode
from socnav_mj.learning.memory import ReplayMemory
from socnav_mj.learning.regimes import parse_curriculum, regime_stages, stage_at
from socnav_mj.learning.schedule import epsilon
from socnav_mj.learning.value_learning import (
    ValueLearner,
    discounted_returns,
    push_imitation,
    push_td,
    td_targets,
)
from socnav_mj.policies.networks import make_network
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.policies.planner import Planner
from socnav_mj.policies.value_policy import ValuePolicy
from socnav_mj.rollout import run_episode


def test_targets_by_hand():
    g = 0.9**0.25
    np.testing.assert_allclose(
        discounted_returns(np.array([0.0, -0.01, 1.0]), g), [-0.01 * g + g * g, -0.01 + g, 1.0]
    )
    np.testing.assert_allclose(
        td_targets(np.array([0.0, -0.01, 1.0]), np.array([0.5, 0.6, 0.7]), g),
        [0.5 * g, -0.01 + 0.6 * g, 1.0],
    )
    # a timeout is truncated, not terminal: its last target bootstraps too
    np.testing.assert_allclose(
        td_targets(np.array([0.0, -0.01, 0.0]), np.array([0.5, 0.6, 0.7]), g, terminal=False),
        [0.5 * g, -0.01 + 0.6 * g, 0.7 * g],
    )


def test_epsilon_schedule():
    assert epsilon(0, 0.5, 0.1, 4000) == 0.5
    assert epsilon(2000, 0.5, 0.1, 4000) == pytest.approx(0.3)
    assert epsilon(4000, 0.5, 0.1, 4000) == epsilon(9999, 0.5, 0.1, 4000) == 0.1


def test_regimes_switch_at_half():
    st = regime_stages("curriculum_diverse", 10000)
    assert [(s.env, s.human_model, s.episodes) for s in st] == [
        ("SimpleCircle", "orca", 5000),
        ("SimpleSquare", "diverse", 5000),
    ]
    assert stage_at(st, 4999) == 0 and stage_at(st, 5000) == 1
    assert [s.episodes for s in regime_stages("baseline", 7)] == [7]
    assert parse_curriculum("SimpleCircle:sf:10,DenseSquare:diverse:5")[1].episodes == 5
    with pytest.raises(ConfigError, match="ENV:MODEL:EPISODES"):
        parse_curriculum("SimpleCircle:orca")


def test_memory_mixes_crowd_sizes_and_wraps():
    mem = ReplayMemory(5, 4)
    mem.push(torch.ones(3, 2, 13), torch.ones(3, 2, dtype=torch.bool), torch.arange(3.0))
    mem.push(torch.full((3, 4, 13), 2.0), torch.ones(3, 4, dtype=torch.bool), torch.arange(3.0, 6))
    assert len(mem) == 5 and mem.head == 1
    np.testing.assert_array_equal(mem.y.numpy(), [5, 1, 2, 3, 4])
    assert mem.mask[1].tolist() == [True, True, False, False]
    assert mem.mask[0].all()  # the newest sample overwrote the oldest, mask and all
    x, m, y = mem.sample(7, torch.Generator().manual_seed(0))
    assert x.shape == (7, 4, 13)


def test_trimming_keeps_perceived_humans_in_any_column():
    """With partial sensing a perceived human can sit after hidden ones (mask 0 1 0 1):
    the batch is cut after the last used column, not after as many columns as humans."""
    mem = ReplayMemory(4, 4)
    x = torch.arange(2 * 4 * 13, dtype=torch.float32).reshape(2, 4, 13)
    mask = torch.tensor([[False, True, False, True], [True, False, False, False]])
    mem.push(x, mask, torch.zeros(2))
    xs, ms, _ = mem.trimmed(torch.tensor([0, 1]))
    assert ms.shape == (2, 4) and ms.sum() == 3
    torch.testing.assert_close(xs[0, 3], x[0, 3])
    xs, ms, _ = mem.trimmed(torch.tensor([1]))  # one human, in column 0
    assert xs.shape == (1, 1, 13)


def test_pinned_samples_survive_the_ring_clears_and_checkpoints():
    """Pinned demonstrations are never overwritten; the ring turns over the rest, oldest
    first (also when the memory was already full and its head below the pinned ones)."""

    def push(mem, values):
        n = len(values)
        mem.push(torch.ones(n, 1, 13), torch.ones(n, 1, dtype=torch.bool), torch.tensor(values))

    mem = ReplayMemory(6, 1)
    push(mem, [0.0, 1, 2, 3])
    assert mem.pin(2) == 2 and mem.head == 4
    push(mem, [10.0, 11, 12, 13, 14])
    # 10, 11 fill slots 4, 5; 12, 13, 14 overwrite 2, 3 and 10 (the oldest unpinned)
    np.testing.assert_array_equal(mem.y.numpy(), [0, 1, 12, 13, 14, 11])
    assert len(mem) == 6 and mem.head == 5
    again = ReplayMemory(6, 1)
    again.load_state_dict(mem.state_dict())
    push(again, [15.0])
    np.testing.assert_array_equal(again.y.numpy(), [0, 1, 12, 13, 14, 15])
    again.clear()
    assert len(again) == 2 and again.head == 2
    full = ReplayMemory(4, 1)
    push(full, [0.0, 1, 2, 3, 4, 5])  # wrapped: [4, 5, 2, 3], oldest at index 2
    assert full.pin(3) == 3  # keeps 4, 5, 2; the ring is index 3 alone
    push(full, [6.0, 7])
    np.testing.assert_array_equal(full.y.numpy(), [4, 5, 2, 7])
    assert ReplayMemory(4, 1).pin(3) == 0  # nothing stored, nothing pinned
    with pytest.raises(ValueError, match="can pin 0 to 3"):
        full.pin(4)


def test_pinned_demonstrations_keep_imitation_samples_through_rl(tmp_path):
    """With ``train.pinned_demonstrations`` the first stored demonstrations stay in the
    memory after RL has pushed more than its capacity; a bad share is a one-line error."""
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.trainer import Trainer

    sets = ["train.il_epochs=1", "train.capacity=300", "train.pinned_demonstrations=0.5",
            "train.train_batches=1", "train.probe_interval=0"]  # fmt: skip
    run = make_run_config("cadrl", episodes=12, il_episodes=8, overrides=sets)
    trainer = Trainer(run, tmp_path, progress=False)
    trainer.imitate()
    assert trainer.memory.pinned == 150 and len(trainer.memory) == 300
    demos = trainer.memory.y[:150].clone()
    trainer.reinforce()
    rows = list(csv.DictReader((tmp_path / "train.csv").open()))
    assert sum(int(r["episode"]) >= 0 for r in rows) == 12
    assert trainer.memory.pinned == 150
    torch.testing.assert_close(trainer.memory.y[:150], demos, rtol=0, atol=0)
    bad = train("--policy", "sarl", "--out", str(tmp_path / "bad"), "--set",
                "train.pinned_demonstrations=1")  # fmt: skip
    assert bad.returncode == 2 and "train.pinned_demonstrations" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_learner_steps_equal_a_plain_per_parameter_sgd_loop():
    """The learner's foreach SGD is a speed choice only: bitwise the same weights as the
    per-parameter SGD + momentum loop over 20 minibatches, across a checkpoint round trip
    of the optimizer state after 10 of them."""
    torch.manual_seed(0)
    fast, slow = make_network("sarl"), make_network("sarl")
    slow.load_state_dict(fast.state_dict())
    learner = ValueLearner(fast, 0.01, 0.9)
    reference = torch.optim.SGD(slow.parameters(), lr=0.01, momentum=0.9, foreach=False)
    for i in range(20):
        x, m, y = torch.randn(32, 4, 13), torch.rand(32, 4) > 0.3, torch.randn(32)
        m[:, 0] = True
        learner.step(x, m, y)
        reference.zero_grad()
        torch.nn.functional.mse_loss(slow(x, m), y).backward()
        reference.step()
        if i == 9:
            saved = learner.optimizer_state()
            learner = ValueLearner(fast, 0.5, 0.0)  # wrong numbers: the state must restore them
            learner.load_optimizer_state(saved)
            assert learner.lr == 0.01 and learner.momentum == 0.9
    for a, b in zip(fast.parameters(), slow.parameters(), strict=True):
        assert torch.equal(a, b)
    assert torch.equal(
        learner.optimizer_state()["state"][0]["momentum_buffer"],
        reference.state_dict()["state"][0]["momentum_buffer"],
    )


class StaticHuman(gym.Wrapper):
    """One standing human near the robot's straight path, placed by the episode seed."""

    def __init__(self, env, make_scenario):
        super().__init__(env)
        self.make_scenario = make_scenario

    def reset(self, *, seed=None, options=None):
        rng = np.random.default_rng(seed)
        p = [rng.uniform(-0.4, 0.4), rng.uniform(-1.0, 1.0)]
        return self.env.reset(seed=seed, options={"scenario": self.make_scenario([p], [p])})


def test_v_learning_solves_one_static_human_in_seconds(staged):
    torch.manual_seed(0)
    env = StaticHuman(SocNavEnv("SimpleCircle", n_humans=1), staged)
    net = make_network("sarl")
    planner = Planner(net)
    greedy = ValuePolicy(net, planner)
    mem = ReplayMemory(10000, 1)
    learner = ValueLearner(net, 0.01, 0.9)
    gen = torch.Generator().manual_seed(0)
    g = 0.9**0.25
    orca = OrcaRobotPolicy()
    for k in range(30):
        ep = explore_episode(env, orca, 2000 + k)
        if ep.outcome != "timeout":
            push_imitation(mem, ep, g)
    learner.epochs(mem, 10, 100, gen)
    learner.reset_optimizer(0.001)
    target = make_network("sarl")
    target.load_state_dict(net.state_dict())
    rng = np.random.default_rng(0)
    for k in range(30):
        ep = explore_episode(env, EpsilonRandom(greedy, 0.2, rng), 3000 + k)
        if ep.outcome != "timeout":
            push_td(mem, ep, target, g)
        learner.optimize(mem, 20, 100, gen)
        if k % 10 == 0:
            target.load_state_dict(net.state_dict())
    outcomes = [run_episode(env, greedy, i).outcome for i in range(20)]
    assert outcomes.count("success") >= 18


TINY = [
    "--episodes",
    "12",
    "--il-episodes",
    "6",
    "--set",
    "train.il_epochs=2",
    "--set",
    "train.val_interval=6",
    "--set",
    "train.val_episodes=2",
    "--set",
    "train.checkpoint_interval=4",
    "--set",
    "train.train_batches=4",
    "--set",
    "train.probe_interval=4",
    "--no-progress",
]


def train(*args):
    return subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.train", *args], capture_output=True, text=True
    )


def test_train_then_eval_end_to_end_and_resume_equals_uninterrupted(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    r = train("--policy", "sarl", "--regime", "curriculum_diverse", "--out", str(a), *TINY)
    assert r.returncode == 0, r.stderr
    for f in ("config.json", "train.csv", "val.csv", "il_model.pt", "checkpoint.pt", "model.pt"):
        assert (a / f).exists(), f
    timing = json.loads((a / "timing.json").read_text())
    phases = ("il_sampling", "il_sgd", "rl_sampling", "rl_sgd", "validation")
    assert all(timing[k] >= 0 for k in phases) and 0 < timing["cpu"] < 600
    cfg = json.loads((a / "config.json").read_text())
    assert cfg["stages"][1] == {"env": "SimpleSquare", "human_model": "diverse", "episodes": 6}
    # an existing directory needs --resume or --overwrite
    r = train("--policy", "sarl", "--out", str(a), *TINY)
    assert r.returncode == 2 and "--resume" in r.stderr
    # interrupted run: stop after the first checkpoint (4 episodes), then resume
    _kill_after_first_checkpoint(b, "--policy", "sarl", "--regime", "curriculum_diverse", *TINY)
    r = train(
        "--policy", "sarl", "--regime", "curriculum_diverse", "--out", str(b), "--resume", *TINY
    )
    assert r.returncode == 0, r.stderr
    wa = torch.load(a / "model.pt")["state_dict"]
    wb = torch.load(b / "model.pt")["state_dict"]
    for k in wa:
        torch.testing.assert_close(wa[k], wb[k], rtol=0, atol=0)
    va = (a / "val.csv").read_text()
    assert va == (b / "val.csv").read_text()
    # the goal-distance probe: after imitation, every 4 RL episodes and at the end
    probe = list(csv.DictReader((a / "probe.csv").open()))
    assert [int(r["episode"]) for r in probe] == [-1, 4, 8, 12]
    keys = {f"{k}_{d}" for k in ("value", "toward") for d in (8, 10, 12, 14, "sparse")}
    assert keys < set(probe[0])
    assert all(-1.0 - 1e-6 <= float(r[k]) <= 1.0 + 1e-6 for r in probe for k in
               ("toward_12", "toward_sparse"))  # fmt: skip
    assert (a / "probe.csv").read_text() == (b / "probe.csv").read_text()
    # each start or resume records the machine it ran on
    machines = [json.loads((d / "machines.json").read_text()) for d in (a, b)]
    assert [m["resumed"] for m in machines[0]] == [False]
    assert [m["resumed"] for m in machines[1]] == [False, True]
    assert machines[1][1]["versions"]["torch"] == torch.__version__
    assert machines[1][0]["started"] <= machines[1][1]["started"]
    # the trained model evaluates through socnav-eval --model
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "socnav_mj.cli.eval",
            "--model",
            str(a),
            "--env",
            "SimpleCircle",
            "--episodes",
            "2",
            "--workers",
            "1",
            "--goal-horizon",
            "8",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "| SimpleCircle | CD-SARL-gh8 |" in r.stdout  # the planner option is in the name
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "socnav_mj.cli.eval",
            "--model",
            str(a),
            "--policy",
            "lstm_rl",
            "--episodes",
            "1",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "holds a sarl model" in r.stderr and "lstm_rl" in r.stderr


@pytest.mark.parametrize(
    "args,message",
    [
        (["--policy", "sarl", "--set", "train.rl_lrr=0.1"], "did you mean 'train.rl_lr'"),
        (["--policy", "sarl", "--curriculum", "SimpleCirle:orca:10"], "unknown environment"),
        (["--policy", "sarl", "--resume"], "nothing to resume"),
        (["--policy", "sarl", "--set", "train.il_goal_scale=[2,1]"], "0 < low <= high"),
        (["--policy", "sarl", "--set", "train.il_epsilon=1.5"], "il_epsilon must be in"),
        (["--policy", "sarl", "--set", "train.rl_far_share=2"], "rl_far_share must be in"),
        (["--policy", "sarl", "--set", "train.standing_share=-1"], "standing_share must be in"),
        (["--policy", "sarl", "--set", "train.rl_lr=-1"], "train.rl_lr must be > 0"),
        (["--policy", "sarl", "--set", "train.momentum=1"], "train.momentum must be in"),
    ],
)
def test_train_bad_input_is_one_line(tmp_path, args, message):
    r = train(*args, "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def _kill_after_first_checkpoint(out, *args):
    import time

    proc = subprocess.Popen(
        [sys.executable, "-m", "socnav_mj.cli.train", "--out", str(out), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    while not (out / "checkpoint.pt").exists() and proc.poll() is None:
        time.sleep(0.02)
    proc.kill()
    proc.wait()
    # it really was interrupted: killed by the signal, before it could write model.pt
    assert proc.returncode == -9 and not (out / "model.pt").exists(), proc.returncode


def _stop_once_rl_runs(out, sig, *args, group=False):
    """Start socnav-train, send ``sig`` once two RL episodes are logged (to its whole
    process group with ``group``: a terminal's Ctrl-C reaches the sampler too); the
    finished process and the RL episodes it had logged."""
    import os
    import time

    proc = subprocess.Popen(
        [sys.executable, "-m", "socnav_mj.cli.train", "--out", str(out), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=group,
    )
    log = out / "train.csv"
    while proc.poll() is None:
        rows = list(csv.DictReader(log.open())) if log.exists() else []
        if sum(int(r["episode"]) >= 0 for r in rows) >= 2:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, sig) if group else proc.send_signal(sig)
    stderr = proc.communicate(timeout=120)[1]
    assert not (out / "model.pt").exists(), "the run ended before the signal"
    return proc.returncode, stderr


def test_a_second_ctrl_c_stops_at_once_and_says_how_to_go_on(tmp_path):
    """The first Ctrl-C lands at the start of a long validation, which it waits for; the
    second, 1.2 s later, stops at once (exit 130) and names the way on: the run has a
    periodic checkpoint at episode 2, so --resume."""
    import signal
    import time

    args = ["--policy", "cadrl", *TINY, "--episodes", "30", "--set", "train.val_episodes=150"]
    args += ["--set", "train.val_interval=3", "--set", "train.checkpoint_interval=2"]
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "socnav_mj.cli.train", "--out", str(out), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    log = out / "train.csv"
    while proc.poll() is None:  # episodes 0-2 logged: the validation before 3 is running
        rows = list(csv.DictReader(log.open())) if log.exists() else []
        if sum(int(r["episode"]) >= 0 for r in rows) >= 3:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    time.sleep(1.2)  # past the window in which a repeat is the same request (stopping.py)
    proc.send_signal(signal.SIGINT)
    stderr = proc.communicate(timeout=120)[1]
    assert proc.returncode == 130 and not (out / "model.pt").exists(), stderr
    assert "stop requested: stopping after the current episode" in stderr
    assert stderr.strip().splitlines()[-1] == (
        "interrupted at once; continue with the same arguments and --resume (from its last "
        "periodic checkpoint)"
    )
    assert torch.load(out / "checkpoint.pt", weights_only=False)["episode"] == 2


@pytest.mark.parametrize("sig_name, overlap", [("SIGINT", True), ("SIGTERM", False)])
def test_a_stop_request_checkpoints_the_running_episode_and_resumes_exactly(
    tmp_path, sig_name, overlap
):
    """Ctrl-C (to the process group, sampler included) or SIGTERM: the run checkpoints
    after the episode it is in, far from any periodic checkpoint, exits with 128 + the
    signal and one line saying how to go on; resumed, it ends with the uninterrupted
    run's weights and logs."""
    import signal

    sig = getattr(signal, sig_name)
    sets = ["--set", "train.checkpoint_interval=1000", "--set", "train.probe_interval=0"]
    sets += ["--set", f"train.overlap_sampling={str(overlap).lower()}"]
    args = ["--policy", "sarl", *TINY, "--episodes", "30", *sets]
    a, b = tmp_path / "a", tmp_path / "b"
    assert train("--out", str(a), *args).returncode == 0
    code, stderr = _stop_once_rl_runs(b, sig, *args, group=overlap)
    assert code == 128 + sig, stderr
    assert "stop requested: stopping after the current episode" in stderr  # heard at once
    line = stderr.strip().splitlines()[-1]
    assert "stopped at RL episode" in line and "of 30" in line and "--resume" in line, line
    episode = int(line.split("stopped at RL episode ")[1].split()[0])
    assert 2 <= episode < 30
    assert torch.load(b / "checkpoint.pt", weights_only=False)["episode"] == episode
    rows = list(csv.DictReader((b / "train.csv").open()))
    assert int(rows[-1]["episode"]) == episode - 1  # nothing logged past the checkpoint
    r = train("--out", str(b), *args, "--resume")
    assert r.returncode == 0, r.stderr
    wa = torch.load(a / "model.pt")["state_dict"]
    wb = torch.load(b / "model.pt")["state_dict"]
    for k in wa:
        torch.testing.assert_close(wa[k], wb[k], rtol=0, atol=0)

    def rows_of(run, log):  # episodes_per_s is wall-clock
        rows = csv.DictReader((run / log).open())
        return [{k: v for k, v in r.items() if k != "episodes_per_s"} for r in rows]

    for log in ("train.csv", "val.csv"):
        assert rows_of(a, log) == rows_of(b, log), log


def test_a_group_signal_while_the_sampler_imports_is_the_learners_to_answer(tmp_path):
    """Ctrl-C reaches the whole group, a just-started sampler too, which needs seconds of
    imports before it can ignore it (CI: the validator died mid-import, the learner's
    checkpoint failed). Held until the sampler ignores it, the signal is the learner's
    stop request and the sampler still answers."""
    script = f"""
import os, signal
from pathlib import Path
from socnav_mj.learning import stopping
from socnav_mj.learning.run_config import make_run_config
from socnav_mj.learning.sampler import Sampler
from socnav_mj.learning.trainer import Trainer

run = make_run_config("sarl", episodes=2, il_episodes=1, overrides=["train.il_epochs=1"])
trainer = Trainer(run, Path({str(tmp_path / "run")!r}), progress=False)
with stopping.stop_on_signals():
    sampler = Sampler(trainer._sampler_spec())
    os.killpg(0, signal.SIGINT)  # the group, while the sampler process imports
    sampler.submit_validation(0, trainer.net.state_dict(), 1)
    got = sampler.result()
    sampler.close()
print(type(got).__name__, sorted(got.metrics), stopping.stop_requested())
"""
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=300, start_new_session=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    name, *_, stopped = r.stdout.split()
    assert (name, stopped) == ("Validated", "True"), r.stdout
    assert "success" in r.stdout, r.stdout


def test_a_stop_during_imitation_ends_the_run_with_nothing_to_resume(tmp_path):
    from socnav_mj.learning import stopping
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.trainer import Trainer

    run = make_run_config("sarl", episodes=4, il_episodes=3, overrides=["train.il_epochs=2"])
    trainer = Trainer(run, tmp_path, progress=False)
    stopping.request_stop()
    try:
        with pytest.raises(stopping.TrainingStopped) as stop:
            trainer.imitate()
    finally:
        stopping.clear()
    assert stop.value.episode is None and "during imitation" in str(stop.value)
    assert stop.value.exit_status == 130  # as a shell reports Ctrl-C
    assert not (tmp_path / "il_model.pt").exists() and not (tmp_path / "checkpoint.pt").exists()
    assert not stopping.stop_requested()


def test_overlap_sampling_lags_one_episode_and_resumes_exactly(tmp_path):
    """Episode 0 is the sequential loop's (same weights, same RNG); later episodes are
    explored one update behind. A killed overlapped run resumes to identical weights and
    logs."""
    args = ["--policy", "sarl", "--regime", "curriculum_diverse", *TINY]
    overlap = [*args, "--set", "train.overlap_sampling=true"]
    a, b, seq = tmp_path / "a", tmp_path / "b", tmp_path / "seq"
    assert train("--out", str(a), *overlap).returncode == 0
    assert train("--out", str(seq), *args).returncode == 0
    rows = [list(csv.DictReader((d / "train.csv").open())) for d in (a, seq)]
    first = [r for r in rows[0] if r["episode"] == "0"], [r for r in rows[1] if r["episode"] == "0"]
    assert (
        first[0][0]["reward"] == first[1][0]["reward"]
        and first[0][0]["loss"] == first[1][0]["loss"]
    )
    assert json.loads((a / "timing.json").read_text())["cpu"] > 0
    # validation runs in a process of its own: the row before episode 0 (same weights in
    # both runs) is the sequential loop's, and every interval plus the final one is logged
    vals = [list(csv.DictReader((d / "val.csv").open())) for d in (a, seq)]
    assert [r["episode"] for r in vals[0]] == ["0", "6", "12"]
    assert vals[0][0] == vals[1][0]
    _kill_after_first_checkpoint(b, *overlap)
    r = train("--out", str(b), "--resume", *overlap)
    assert r.returncode == 0, r.stderr
    wa, wb = torch.load(a / "model.pt")["state_dict"], torch.load(b / "model.pt")["state_dict"]
    for k in wa:
        torch.testing.assert_close(wa[k], wb[k], rtol=0, atol=0)
    assert (a / "val.csv").read_text() == (b / "val.csv").read_text()


def test_rl_can_start_from_given_weights_such_as_a_crowdnav_il_model(tmp_path):
    from socnav_mj.policies.checkpoint import load_model

    torch.manual_seed(5)
    source = make_network("cadrl")  # saved in CrowdNav's layout (tests/test_crowdnav.py)
    crowdnav = {k.replace("value.", "value_network."): v for k, v in source.state_dict().items()}
    torch.save(crowdnav, tmp_path / "il_model.pth")
    out = tmp_path / "run"
    init = f"train.init_model={tmp_path / 'il_model.pth'}"
    r = train("--policy", "cadrl", "--out", str(out), *TINY, "--episodes", "0", "--set", init)
    assert r.returncode == 0, r.stderr
    got, _ = load_model(out / "model.pt")
    for k, v in source.state_dict().items():  # no imitation SGD ran: the given weights
        torch.testing.assert_close(got.state_dict()[k], v, rtol=0, atol=0)
    assert "kept" in (out / "train.csv").read_text()  # the demonstrations still ran
    r = train("--policy", "sarl", "--out", str(tmp_path / "x"), "--set", init)
    assert r.returncode == 2 and "cannot be loaded as sarl" in r.stderr


def test_demonstrations_can_cover_farther_goals(tmp_path):
    from dataclasses import replace

    from socnav_mj.learning.run_config import RunConfig, TrainConfig
    from socnav_mj.learning.trainer import Trainer

    cfg = replace(TrainConfig(), il_goal_scale=(1.0, 2.0), probe_interval=0)
    stages = [{"env": "SimpleCircle", "human_model": "orca", "episodes": 1}]
    run = RunConfig("sarl", "baseline", 0, "cpu", stages, cfg)
    trainer = Trainer(run, tmp_path, progress=False)
    env = trainer.envs[0]
    dists = []
    for seed in range(2000, 2040):
        sc = trainer._demo_scenario(env, seed)
        d = sc.robot_goal - sc.robot_start
        assert abs(d[0]) < 1e-12 and d[1] > 0  # the stage's axis, start below the goal
        np.testing.assert_allclose(sc.robot_start + sc.robot_goal, 0.0, atol=1e-12)
        dists.append(float(np.linalg.norm(d)))
        ring = np.linalg.norm(sc.human_starts, axis=1)  # the stage's own crowd, radius 4
        assert sc.n_humans == 5 and np.allclose(ring, 4, atol=1.2)
    assert 8.0 <= min(dists) and max(dists) <= 16.0 and np.std(dists) > 1.5
    assert trainer._demo_scenario(env, 2000) is not None
    plain = Trainer(
        RunConfig("sarl", "baseline", 0, "cpu", stages, replace(cfg, il_goal_scale=None)),
        tmp_path / "b",
        progress=False,
    )
    assert plain._demo_scenario(env, 2000) is None  # CrowdNav: the env draws its own


def test_keep_run_evidence_summarizes_outcomes_by_window(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "train" / "keep_run_evidence.py"
    spec = importlib.util.spec_from_file_location("keep_run_evidence", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text("{}")
    outcomes = ["success", "collision", "timeout", "success", "success"]
    lines = ["episode,stage,outcome", "-1,imitation,kept 3/3"]
    lines += [f"{k},0,{o}" for k, o in enumerate(outcomes)]
    (run / "train.csv").write_text("\n".join(lines) + "\n")
    kept = mod.keep(run, tmp_path / "kept", window=2)
    rows = list(csv.DictReader((kept / "outcomes.csv").open()))
    assert [(int(r["first_episode"]), int(r["episodes"])) for r in rows] == [(0, 2), (2, 2), (4, 1)]
    assert [float(rows[0][o]) for o in ("success", "collision", "timeout")] == [0.5, 0.5, 0.0]
    assert [float(rows[1][o]) for o in ("success", "collision", "timeout")] == [0.5, 0.0, 0.5]
    assert (kept / "config.json").exists() and not (kept / "probe.csv").exists()


class _Killed(Exception):
    pass


def _train_in_process(out, run, *, kill_at: int | None = None):
    """A run through the library; with ``kill_at`` it dies right after writing the
    checkpoint of that episode, as a kill -9 there would leave it."""
    from socnav_mj.learning.trainer import Trainer
    from socnav_mj.learning.training import prepare_run_dir, train

    resume = prepare_run_dir(out, run, resume=kill_at is None and out.exists(), overwrite=False)
    if kill_at is None:
        return train(run, out, resume=resume, progress=False)
    trainer = Trainer(run, out, progress=False)
    save = trainer._checkpoint

    def checkpoint_then_die(episode):
        save(episode)
        if episode == kill_at:
            raise _Killed

    trainer._checkpoint = checkpoint_then_die
    trainer.imitate()
    with pytest.raises(_Killed):
        trainer.reinforce()
    assert not (out / "model.pt").exists()


@pytest.mark.parametrize("kill_at", [2, 4, 6])  # before, exactly at and after the switch
def test_a_resume_at_any_checkpoint_ends_bitwise_equal_to_an_uninterrupted_run(tmp_path, kill_at):
    """CD's stage switch (episode 4 of 8) falls on a checkpoint: a run resumed from exactly
    there must still start the new stage with a fresh optimizer, as the uninterrupted run
    does."""
    from socnav_mj.learning.run_config import make_run_config

    sets = ["train.val_episodes=2", "train.checkpoint_interval=2", "train.il_epochs=1",
            "train.train_batches=3", "train.probe_interval=0"]  # fmt: skip
    run = make_run_config("sarl", "curriculum_diverse", episodes=8, il_episodes=4, overrides=sets)
    assert [s["episodes"] for s in run.stages] == [4, 4]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    _train_in_process(whole, run)
    _train_in_process(cut, run, kill_at=kill_at)
    _train_in_process(cut, run)
    a = torch.load(whole / "model.pt", weights_only=False)["state_dict"]
    b = torch.load(cut / "model.pt", weights_only=False)["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    rows = [(d / "train.csv").read_text().splitlines() for d in (whole, cut)]
    strip = [[",".join(r.split(",")[:-1]) for r in rs] for rs in rows]  # all but the speed
    assert strip[0] == strip[1] and len(strip[0]) == 1 + 1 + 8


def test_memory_refill_at_the_switch_empties_it_as_snt_restarted(tmp_path):
    """``train.memory_at_switch=refill``: at CD's switch (episode 4 of 8) the memory holds
    only the refill episodes' and the new stage's samples; before it the run is the
    default's; a run resumed exactly at the switch refills too (bitwise the whole run)."""
    from socnav_mj.learning.run_config import make_run_config

    sets = [
        "train.val_episodes=2",
        "train.checkpoint_interval=2",
        "train.il_epochs=1",
        "train.train_batches=3",
        "train.probe_interval=0",
        "train.store_timeouts=true",
    ]  # fmt: skip  (every episode stored: exact counts)
    keep, refill = (
        make_run_config(
            "sarl",
            "curriculum_diverse",
            episodes=8,
            il_episodes=4,
            overrides=[*sets, f"train.memory_at_switch={m}", "train.refill_episodes=2"],
        )
        for m in ("keep", "refill")
    )
    runs = {"keep": tmp_path / "keep", "refill": tmp_path / "refill", "cut": tmp_path / "cut"}
    _train_in_process(runs["keep"], keep)
    _train_in_process(runs["refill"], refill)
    _train_in_process(runs["cut"], refill, kill_at=4)
    _train_in_process(runs["cut"], refill)

    def memory(run):
        rows = list(csv.DictReader((run / "train.csv").open()))
        return [
            int(r["memory"]) for r in rows if r["stage"] != "imitation" and r["episode"] != "-1"
        ]

    k, r, c = memory(runs["keep"]), memory(runs["refill"]), memory(runs["cut"])
    assert len(k) == len(r) == 8 and r == c
    assert r[:4] == k[:4]  # the first stage is the default's
    # episode 4: two refill episodes plus episode 4 itself, at most 100 steps each (25 s)
    assert 3 <= r[4] <= 300 and r[4] < r[3] and k[4] > k[3]
    a, b = (
        torch.load(runs[n] / "model.pt", weights_only=False)["state_dict"]
        for n in ("refill", "cut")
    )
    assert all(torch.equal(a[key], b[key]) for key in a)
    with pytest.raises(ConfigError, match="does not combine with train.overlap_sampling"):
        both = ["train.memory_at_switch=refill", "train.overlap_sampling=true"]
        make_run_config("sarl", "curriculum", overrides=both)


def test_a_run_forked_where_two_regimes_agree_is_bitwise_the_run_itself(tmp_path):
    """BL and CD share their first stage: CD started from BL's checkpoint there ends with
    the weights and logs of CD trained alone, although BL's replay memory is narrower
    (SimpleCircle holds 5 humans, CD's SimpleSquare 10)."""
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.run_log import record_machine
    from socnav_mj.learning.training import fork_run, shared_prefix

    sets = ["train.val_episodes=2", "train.checkpoint_interval=2", "train.il_epochs=1",
            "train.train_batches=3", "train.probe_interval=2"]  # fmt: skip
    bl, cd, d = (
        make_run_config("sarl", r, episodes=8, il_episodes=4, overrides=sets)
        for r in ("baseline", "curriculum_diverse", "diverse")
    )
    assert (shared_prefix(bl, cd), shared_prefix(bl, d), shared_prefix(cd, cd)) == (4, 0, 8)
    other_seed = make_run_config("sarl", "baseline", seed=1, episodes=8, il_episodes=4,
                                 overrides=sets)  # fmt: skip
    assert shared_prefix(bl, other_seed) == 0
    alone, donor, forked = tmp_path / "cd", tmp_path / "bl", tmp_path / "cd-forked"
    _train_in_process(alone, cd)
    _train_in_process(donor, bl, kill_at=6)  # past the shared episodes: refused
    with pytest.raises(SocNavError, match="checkpoint is at episode 6, the runs share 4"):
        fork_run(donor, forked, cd)
    shutil.rmtree(donor)
    _train_in_process(donor, bl, kill_at=4)
    record_machine(donor, resumed=False)  # what train() writes (kill_at trains without it)
    assert fork_run(donor, forked, cd) == 4
    donor_machines = json.loads((donor / "machines.json").read_text())
    assert json.loads((forked / "machines.json").read_text()) == donor_machines
    assert json.loads((forked / "fork.json").read_text())["episode"] == 4
    _train_in_process(forked, cd)
    machines = json.loads((forked / "machines.json").read_text())
    assert machines[:1] == donor_machines and [m["resumed"] for m in machines] == [False, True]
    a = torch.load(alone / "model.pt", weights_only=False)
    b = torch.load(forked / "model.pt", weights_only=False)
    assert all(torch.equal(a["state_dict"][k], b["state_dict"][k]) for k in a["state_dict"])
    assert b["meta"]["name"] == "CD-SARL"
    assert torch.load(forked / "il_model.pt", weights_only=False)["meta"]["name"] == "CD-SARL"
    for name in ("train.csv", "val.csv", "probe.csv"):
        rows = [(d / name).read_text().splitlines() for d in (alone, forked)]
        if name == "train.csv":  # all but the speed column
            rows = [[",".join(r.split(",")[:-1]) for r in rs] for rs in rows]
        assert rows[0] == rows[1], name


def test_rl_episodes_can_include_far_goals_decided_by_seed_alone():
    from socnav_mj.env import SocNavEnv
    from socnav_mj.learning.explorer import rl_scenario

    env = SocNavEnv("SimpleCircle", human_model="orca")
    seeds = range(3000, 3200)
    assert all(rl_scenario(env, s, 0.0, (1.0, 2.0)) is None for s in seeds)  # CrowdNav's
    far = {s: rl_scenario(env, s, 0.3, None) for s in seeds}
    picked = [s for s, sc in far.items() if sc is not None]
    assert 40 <= len(picked) <= 80  # about 30 % of 200
    dists = [float(np.linalg.norm(far[s].robot_goal - far[s].robot_start)) for s in picked]
    assert 8.0 <= min(dists) and max(dists) <= 16.0 and np.std(dists) > 1.5
    again = rl_scenario(env, picked[0], 0.3, None)  # the same draw whenever it is asked
    np.testing.assert_array_equal(again.robot_goal, far[picked[0]].robot_goal)
    np.testing.assert_array_equal(again.human_starts, far[picked[0]].human_starts)
    assert all(rl_scenario(env, s, 1.0, (1.0, 2.0)) is not None for s in seeds[:20])


def test_far_layouts_grow_the_ends_or_the_whole_scenario():
    """One seed, one factor f: ``endpoints`` moves only the robot's ends (the crowd stays
    on the 4 m circle), ``scaled`` puts the same crowd on the f x 4 m circle,
    ``scaled_sparse`` keeps 1..n of them; each draw repeats under its seed."""
    from socnav_mj.env import SocNavEnv
    from socnav_mj.learning.explorer import far_scenario
    from socnav_mj.types import FarLayout

    env = SocNavEnv("SimpleCircle", human_model="orca")
    counts = []
    for seed in range(3000, 3040):
        ends, grown, sparse = (
            far_scenario(env, seed, (1.0, 2.0), lay)
            for lay in (FarLayout.ENDPOINTS, FarLayout.SCALED, FarLayout.SCALED_SPARSE)
        )
        f = float(ends.robot_goal[1]) / 4.0
        assert 1.0 <= f <= 2.0
        for sc in (grown, sparse):  # the same factor, the robot on its axis
            np.testing.assert_allclose(sc.robot_start, [0.0, -4.0 * f])
            np.testing.assert_allclose(sc.robot_goal, [0.0, 4.0 * f])
        # circle crossing: humans start on the circle, jittered by <= v_pref / 2 = 0.75 m per axis
        r_ends, r_grown = (np.hypot(*s.human_starts.T) for s in (ends, grown))
        jitter = 0.75 * np.sqrt(2)
        assert np.all(np.abs(r_ends - 4.0) < jitter) and np.all(np.abs(r_grown - 4 * f) < jitter)
        if f > 1.6:  # the crowds no longer overlap in distance from the centre
            assert r_grown.min() > r_ends.max()
        assert ends.n_humans == grown.n_humans == 5 and 1 <= sparse.n_humans <= 5
        counts.append(sparse.n_humans)
        again = far_scenario(env, seed, (1.0, 2.0), FarLayout.SCALED_SPARSE)
        np.testing.assert_array_equal(again.human_starts, sparse.human_starts)
    assert set(counts) == {1, 2, 3, 4, 5}
    # mixed: each episode is one of the three layouts' own draws, all three occur
    kinds = []
    for seed in range(3000, 3030):
        mixed = far_scenario(env, seed, (1.0, 2.0), FarLayout.MIXED)
        same = [
            lay
            for lay in (FarLayout.ENDPOINTS, FarLayout.SCALED, FarLayout.SCALED_SPARSE)
            if np.array_equal(far_scenario(env, seed, (1.0, 2.0), lay).human_starts,
                              mixed.human_starts)
        ]  # fmt: skip
        assert len(same) >= 1
        kinds.append(same[0])
    assert len(set(kinds)) == 3


def test_far_rl_episodes_are_the_same_in_the_overlapped_sampler(tmp_path):
    """Episode 0 is explored with the same weights and RNG in both loops: with every RL
    episode far, both must have played the same far episode (and learned the same from it)."""
    args = ["--policy", "sarl", *TINY, "--episodes", "2"]
    far = [*args, "--set", "train.rl_far_share=1"]
    a, seq, plain = tmp_path / "a", tmp_path / "seq", tmp_path / "plain"
    assert train("--out", str(a), *far, "--set", "train.overlap_sampling=true").returncode == 0
    assert train("--out", str(seq), *far).returncode == 0
    assert train("--out", str(plain), *args).returncode == 0
    first = [
        next(r for r in csv.DictReader((d / "train.csv").open()) if r["episode"] == "0")
        for d in (a, seq, plain)
    ]
    assert (first[0]["reward"], first[0]["loss"]) == (first[1]["reward"], first[1]["loss"])
    assert first[0]["loss"] != first[2]["loss"]  # a far episode is another episode


def test_training_can_use_crowdnavs_collision_test(tmp_path):
    """``train.collision_test=crowdnav``: every training env (demonstrations, RL stages,
    the overlapped sampler's) counts collisions as CrowdNav does; the default is MuJoCo
    contacts; a bad value is a one-line error before any work."""
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.trainer import Trainer

    sets = ["train.collision_test=crowdnav", "train.il_epochs=1"]
    run = make_run_config("lstm_rl", "curriculum_diverse", episodes=4, il_episodes=2,
                          overrides=sets)  # fmt: skip
    trainer = Trainer(run, tmp_path / "cn", progress=False)
    assert [e.cfg.collision_test for e in trainer.envs] == ["crowdnav", "crowdnav"]
    assert trainer.demo_env.cfg.collision_test == "crowdnav"
    assert trainer._sampler_spec().env.collision_test == "crowdnav"
    default = Trainer(make_run_config("lstm_rl", episodes=4, il_episodes=2), tmp_path / "d")
    assert default.envs[0].cfg.collision_test == "contact"
    tiny = train("--policy", "cadrl", "--out", str(tmp_path / "tiny"), *TINY, "--set",
                 "train.collision_test=crowdnav", "--set", "train.il_epsilon=0.2")  # fmt: skip
    assert tiny.returncode == 0, tiny.stderr  # demonstrations and RL run under it
    bad = train("--policy", "sarl", "--out", str(tmp_path / "bad"), "--set",
                "train.collision_test=exact")  # fmt: skip
    assert bad.returncode == 2 and "train.collision_test" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()


def test_standing_share_reaches_the_training_envs_only_when_set():
    from socnav_mj.learning.regimes import Stage, StageEnvSettings, stage_env
    from socnav_mj.learning.run_config import TrainConfig

    stage = Stage("SimpleCircle", "diverse", 10)
    off = TrainConfig(standing_share=0.0).env_settings
    assert stage_env(stage, "sarl", off).cfg.scenario.standing_share == 0.0
    env = stage_env(stage, "cadrl", StageEnvSettings(standing_share=0.25))
    assert env.cfg.scenario.standing_share == 0.25
    assert env.cfg.scenario.n_humans == 1  # CADRL's own option survives the merge


def test_standing_place_reaches_the_training_envs():
    from socnav_mj.learning.regimes import Stage, stage_env
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.types import StandingPlace

    stage = Stage("SimpleCircle", "diverse", 10)
    run = make_run_config("sarl", episodes=4, overrides=["train.standing_place=path"])
    scenario = stage_env(stage, "sarl", run.train.env_settings).cfg.scenario
    assert scenario.standing_place == StandingPlace.PATH and scenario.standing_share == 0.25
    default = make_run_config("sarl", episodes=4).train.env_settings
    assert stage_env(stage, "sarl", default).cfg.scenario.standing_place == StandingPlace.START


def test_a_run_from_before_standing_humans_resumes_only_as_it_ran(tmp_path):
    """A config.json without ``standing_share`` ran with none: resuming it under today's
    default names the option in a one-line error; with the option set as it ran, it resumes."""
    import json

    from socnav_mj.errors import SocNavError
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.training import prepare_run_dir

    out = tmp_path / "old"
    prepare_run_dir(out, make_run_config("sarl", episodes=4), resume=False, overwrite=False)
    cfg = json.loads((out / "config.json").read_text())
    del cfg["train"]["standing_share"]
    (out / "config.json").write_text(json.dumps(cfg))
    (out / "checkpoint.pt").write_bytes(b"")
    with pytest.raises(SocNavError, match=r"train\.standing_share=0\.0 there"):
        prepare_run_dir(out, make_run_config("sarl", episodes=4), resume=True, overwrite=False)
    same = make_run_config("sarl", episodes=4, overrides=["train.standing_share=0"])
    assert prepare_run_dir(out, same, resume=True, overwrite=False) is True


def test_a_finished_one_stage_run_carried_on_equals_a_run_started_longer(tmp_path, capsys):
    """--resume with a larger --episodes: a finished BL run of 4 RL episodes carried on to 8
    ends bitwise as the 8-episode run; a two-stage run, fewer episodes or another change
    are refused before any work."""
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.training import prepare_run_dir

    sets = ["train.val_episodes=2", "train.checkpoint_interval=3", "train.il_epochs=1",
            "train.train_batches=3", "train.probe_interval=2", "train.val_interval=4"]  # fmt: skip
    short, long = (
        make_run_config("sarl", "baseline", episodes=n, il_episodes=4, overrides=sets)
        for n in (4, 8)
    )
    whole, carried = tmp_path / "whole", tmp_path / "carried"
    _train_in_process(whole, long)
    _train_in_process(carried, short)
    assert json.loads((carried / "config.json").read_text())["train"]["rl_episodes"] == 4
    _train_in_process(carried, long)
    assert "carrying the run on from 4 to 8 RL episodes" in capsys.readouterr().err
    a = torch.load(whole / "model.pt", weights_only=False)["state_dict"]
    b = torch.load(carried / "model.pt", weights_only=False)["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    for log in ("train.csv", "val.csv", "probe.csv"):
        rows = [(d / log).read_text().splitlines() for d in (whole, carried)]
        if log == "train.csv":  # all but the speed column
            rows = [[",".join(r.split(",")[:-1]) for r in rs] for rs in rows]
        assert rows[0] == rows[1] and len(rows[0]) > 2, log
    assert json.loads((carried / "config.json").read_text()) == json.loads(
        (whole / "config.json").read_text()
    )
    c_short, c_long = (
        make_run_config("sarl", "curriculum", episodes=n, il_episodes=4, overrides=sets)
        for n in (4, 8)
    )
    _train_in_process(tmp_path / "c", c_short)  # stages of 2 + 2: the switch would move
    with pytest.raises(SocNavError, match="carries on only to more episodes, in one stage"):
        prepare_run_dir(tmp_path / "c", c_long, resume=True, overwrite=False)
    for other, why in [
        (short, "train.rl_episodes=8 there"),  # fewer episodes than it has
        (make_run_config("sarl", "baseline", episodes=12, il_episodes=4,
                         overrides=[*sets, "train.rl_lr=0.002"]), "train.rl_lr=0.001"),
    ]:  # fmt: skip
        with pytest.raises(SocNavError, match=why):
            prepare_run_dir(carried, other, resume=True, overwrite=False)


def test_lstm_rl_explores_down_to_greedy_unless_set():
    """LSTM-RL's own default (H19-H20): epsilon 0.5 -> 0 over the decay, greedy after it;
    CADRL and SARL keep CrowdNav's lasting 0.1, and a ``--set`` wins over either."""
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.schedule import epsilon

    ends = {k: make_run_config(k).train.epsilon_end for k in ("cadrl", "lstm_rl", "sarl")}
    assert ends == {"cadrl": 0.1, "lstm_rl": 0.0, "sarl": 0.1}
    lstm = make_run_config("lstm_rl").train
    eps = [
        epsilon(k, lstm.epsilon_start, lstm.epsilon_end, lstm.epsilon_decay)
        for k in (0, 2000, 4000, 9000)
    ]
    assert eps == [0.5, 0.25, 0.0, 0.0]
    kept = make_run_config("lstm_rl", overrides=["train.epsilon_end=0.1"]).train
    assert kept.epsilon_end == 0.1 and kept.epsilon_start == 0.5


def test_the_machine_record_names_what_decides_a_runs_bits(monkeypatch, tmp_path):
    """CPU, kernel-picking environment, library versions and the code's commit: another CPU
    or MKL_CBWR gives other weights from the same seed (docs/results/clean/README.md)."""
    from pathlib import Path

    from socnav_mj.learning.run_log import machine_record, record_machine

    monkeypatch.setenv("MKL_CBWR", "COMPATIBLE")
    monkeypatch.delenv("ATEN_CPU_CAPABILITY", raising=False)
    rec = machine_record()
    assert rec["kernel_env"] == {"MKL_CBWR": "COMPATIBLE"}
    assert rec["versions"]["numpy"] == np.__version__ and rec["versions"]["mujoco"]
    assert rec["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    assert rec["cpu"] and rec["cores"] >= 1
    assert re.fullmatch(r"[0-9a-f]{16}", rec["rvo2"]["sha256"])
    assert rec["rvo2"]["build"] in ("optimized", "-O0", "unknown")
    root = Path(__file__).resolve().parents[1]
    if (root / ".git").exists():  # a checkout: its commit, marked when socnav_mj is edited
        assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", rec["commit"]), rec["commit"]
    else:
        assert rec["commit"] is None
    record_machine(tmp_path, resumed=False)
    record_machine(tmp_path, resumed=True)
    entries = json.loads((tmp_path / "machines.json").read_text())
    assert [e["resumed"] for e in entries] == [False, True]
    assert {k: v for k, v in entries[1].items() if k not in ("started", "resumed")} == rec
