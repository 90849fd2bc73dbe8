"""CrowdNav / SNT ``ValueNetwork`` state dicts load as our networks with the same values.

Each CrowdNav network is rebuilt here with CrowdNav's module names and its own forward
pass (vita-epfl/CrowdNav ``crowd_nav/policy/{cadrl,lstm_rl,sarl}.py``): a saved
``state_dict`` of it must give the values of our network after ``load_model``.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from socnav_mj.policies.checkpoint import CheckpointError, load_model

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "snt_sarl_curr_div"


def crowdnav_mlp(input_dim, dims, last_relu=False):
    """CrowdNav's ``mlp``: Linear layers with ReLU between (and after, if last_relu)."""
    layers, dims = [], [input_dim] + dims
    for i in range(len(dims) - 1):
        layers.append(nn.Linear(dims[i], dims[i + 1]))
        if i != len(dims) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class CrowdNavCADRL(nn.Module):
    def __init__(self):
        super().__init__()
        self.value_network = crowdnav_mlp(13, [150, 100, 100, 1])

    def crowd_value(self, x):  # CADRL.predict: one pair at a time, the min over humans
        return self.value_network(x).squeeze(-1).min(dim=1).values


class CrowdNavLSTMRL(nn.Module):  # ValueNetwork1 (no interaction module)
    def __init__(self):
        super().__init__()
        self.mlp = crowdnav_mlp(6 + 50, [150, 100, 100, 1])
        self.lstm = nn.LSTM(13, 50, batch_first=True)

    def crowd_value(self, x):
        # LstmRL.predict sorts humans by decreasing distance (the closest last)
        order = torch.argsort(x[..., 11], dim=1, descending=True)
        x = torch.gather(x, 1, order[..., None].expand_as(x))
        h0 = torch.zeros(1, x.shape[0], 50)
        _, (hn, _) = self.lstm(x, (h0, h0.clone()))
        return self.mlp(torch.cat([x[:, 0, :6], hn.squeeze(0)], dim=1)).squeeze(-1)


class CrowdNavSARL(nn.Module):  # with_global_state = true
    def __init__(self, global_state=True):
        super().__init__()
        self.mlp1 = crowdnav_mlp(13, [150, 100], last_relu=True)
        self.mlp2 = crowdnav_mlp(100, [100, 50])
        self.attention = crowdnav_mlp(200 if global_state else 100, [100, 100, 1])
        self.mlp3 = crowdnav_mlp(56, [150, 100, 100, 1])

    def crowd_value(self, state):
        return sarl_forward({k: v for k, v in self.state_dict().items()}, state)


def sarl_forward(w, state):
    """CrowdNav's SARL ValueNetwork.forward on a raw state dict."""

    def seq(prefix, x, idx, last_relu=False):
        for j, i in enumerate(idx):
            x = torch.nn.functional.linear(x, w[f"{prefix}.{i}.weight"], w[f"{prefix}.{i}.bias"])
            if j < len(idx) - 1 or last_relu:
                x = torch.relu(x)
        return x

    b, n, d = state.shape
    self_state = state[:, 0, :6]
    e = seq("mlp1", state.reshape(-1, d), (0, 2), last_relu=True)
    h = seq("mlp2", e, (0, 2))
    g = e.view(b, n, -1).mean(1, keepdim=True).expand(b, n, 100).reshape(-1, 100)
    scores = seq("attention", torch.cat([e, g], dim=1), (0, 2, 4)).view(b, n)
    scores_exp = torch.exp(scores) * (scores != 0).float()
    weights = (scores_exp / scores_exp.sum(1, keepdim=True)).unsqueeze(2)
    crowd = (weights * h.view(b, n, -1)).sum(1)
    return seq("mlp3", torch.cat([self_state, crowd], dim=1), (0, 2, 4, 6)).squeeze(-1)


def joint_states(seed, b=7, n=5):
    """Random but plausible 13-feature rows (positive distances and radii)."""
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(b, n, 13, generator=g)
    x[..., :6] = x[:, :1, :6]  # the robot's own state repeats on every row
    x[..., [0, 1, 3, 10, 11, 12]] = x[..., [0, 1, 3, 10, 11, 12]].abs()
    return x


@pytest.mark.parametrize(
    "cls, kind", [(CrowdNavCADRL, "cadrl"), (CrowdNavLSTMRL, "lstm_rl"), (CrowdNavSARL, "sarl")]
)
def test_crowdnav_state_dict_gives_crowdnav_values(tmp_path, cls, kind):
    torch.manual_seed(3)
    theirs = cls()
    path = tmp_path / "rl_model.pth"
    torch.save(theirs.state_dict(), path)
    net, meta = load_model(path)
    assert net.kind == kind and meta["source"] == "crowdnav"
    order = {"human_order": "crowdnav"} if kind == "lstm_rl" else {}  # CrowdNav's lookahead's
    assert meta["planner"] == {
        "gamma": 0.9,
        "kinematics": "holonomic",
        "prediction": "query",
        **order,
    }
    x = joint_states(0)
    mask = torch.ones(x.shape[:2], dtype=torch.bool)
    with torch.no_grad():
        expected, got = theirs.crowd_value(x), net(x, mask)
    assert expected.shape == (7,) and expected.std() > 0  # a real function of the input
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)
    # the directory works too (CrowdNav's output folder holds rl_model.pth)
    assert load_model(tmp_path)[0].kind == kind
    # --policy names the kind; a different one is a one-line error
    assert load_model(path, expected_kind=kind)[0].kind == kind
    other = "sarl" if kind != "sarl" else "cadrl"
    with pytest.raises(CheckpointError, match=f"--policy {kind}"):
        load_model(path, expected_kind=other)


def test_a_crowdnav_output_directory_gives_the_weights_its_test_py_would(tmp_path):
    """CrowdNav's test.py prefers resumed_rl_model.pth (written by train.py --resume) to
    rl_model.pth; a young directory with il_model.pth only says where those weights are."""
    from socnav_mj.policies.checkpoint import resolve_model_path

    torch.save(CrowdNavSARL().state_dict(), tmp_path / "il_model.pth")
    with pytest.raises(CheckpointError, match="imitation weights only.*il_model.pth"):
        resolve_model_path(tmp_path)
    assert load_model(tmp_path / "il_model.pth")[0].kind == "sarl"
    torch.save(CrowdNavSARL().state_dict(), tmp_path / "rl_model.pth")
    assert resolve_model_path(tmp_path) == tmp_path / "rl_model.pth"
    torch.save(CrowdNavSARL().state_dict(), tmp_path / "resumed_rl_model.pth")
    assert resolve_model_path(tmp_path) == tmp_path / "resumed_rl_model.pth"


def test_unsupported_crowdnav_layouts_are_one_line_errors(tmp_path):
    torch.save(CrowdNavSARL(global_state=False).state_dict(), tmp_path / "a.pth")
    with pytest.raises(CheckpointError, match=r"attention\.0\.weight of shape \(100, 100\)"):
        load_model(tmp_path / "a.pth")
    sd = CrowdNavLSTMRL().state_dict()
    sd["mlp1.0.weight"] = torch.zeros(150, 13)  # ValueNetwork2's interaction module
    torch.save(sd, tmp_path / "b.pth")
    with pytest.raises(CheckpointError, match="match no supported CrowdNav layout.*LSTM-RL"):
        load_model(tmp_path / "b.pth")
    (tmp_path / "policy.config").write_text("[action_space]\nrotation_samples = 8\n")
    torch.save(CrowdNavCADRL().state_dict(), tmp_path / "c.pth")
    with pytest.raises(CheckpointError, match="rotation_samples = 8"):
        load_model(tmp_path / "c.pth")
    r = subprocess.run(
        [sys.executable, "-m", "socnav_mj.cli.eval", "--model", str(tmp_path / "a.pth")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "CrowdNav" in r.stderr


def test_policy_config_beside_the_weights_sets_the_planner(tmp_path):
    (tmp_path / "policy.config").write_text(
        "[rl]\ngamma = 0.95\n[action_space]\nkinematics = unicycle\nquery_env = false\n"
    )
    torch.save(CrowdNavSARL().state_dict(), tmp_path / "rl_model.pth")
    _, meta = load_model(tmp_path)
    assert meta["planner"] == {
        "gamma": 0.95,
        "kinematics": "unicycle",
        "prediction": "constant_velocity",
    }
    assert meta["name"] == f"{tmp_path.name}-rl_model"
    # CADRL's predict always queries the env, whatever query_env says (cadrl.py)
    torch.save(CrowdNavCADRL().state_dict(), tmp_path / "rl_model.pth")
    assert load_model(tmp_path)[1]["planner"]["prediction"] == "query"


def _lookahead_by_crowdnav(theirs, planner, obs, next_humans):
    """CrowdNav's MultiHumanRL.predict values with its LSTM-RL network, written out: for
    each action the propagated robot beside ``next_humans`` (N, 5) in the order given,
    rotated (CrowdNav's ``rotate``, ours is tested equal), no sort; V by their network."""
    from socnav_mj.policies.features import rotate

    robot = obs["robot"].astype(float)
    vel = planner.actions(float(robot[7]), float(robot[8]))
    nxt = np.repeat(robot[None], len(vel), axis=0)
    nxt[:, 0:2], nxt[:, 2:4] = robot[0:2] + vel * planner.dt, vel
    rows = np.vstack([np.zeros((1, 5)), next_humans])
    with torch.no_grad():
        x = rotate(torch.as_tensor(nxt), torch.as_tensor(rows[None]).expand(len(vel), -1, -1))
        x = x[:, 1:].float()
        h0 = torch.zeros(1, len(vel), 50)
        _, (hn, _) = theirs.lstm(x, (h0, h0.clone()))
        v = theirs.mlp(torch.cat([x[:, 0, :6], hn.squeeze(0)], dim=1)).squeeze(-1)
    return v.double().numpy()


def test_a_crowdnav_lstm_rl_sees_the_next_humans_in_crowdnavs_lookahead_order(tmp_path):
    """CrowdNav's LstmRL.predict sorts the current humans only: its "query env" lookahead
    gets the next humans in the env's order, its constant-velocity one in the current
    far-to-near order. A CrowdNav LSTM-RL checkpoint is planned with exactly that."""
    from socnav_mj.policies.value_policy import load_value_policy
    from socnav_mj.types import Prediction

    torch.manual_seed(5)
    theirs = CrowdNavLSTMRL()
    torch.save(theirs.state_dict(), tmp_path / "rl_model.pth")
    planner = load_value_policy(str(tmp_path / "rl_model.pth")).planner
    # five humans 2.5-4 m out (no reward term for any action: values are gamma^.. V)
    angle = np.array([0.3, 1.9, 3.0, 4.1, 5.5])
    dist = np.array([2.5, 4.0, 3.0, 3.5, 2.8])
    humans = np.column_stack(
        [dist * np.cos(angle), dist * np.sin(angle), np.sin(angle), np.cos(angle), np.full(5, 0.3)]
    )
    obs = {
        "robot": np.array([0.0, 0.0, 0.2, 0.5, 0.3, 0.0, 6.0, 1.0, 1.2]),
        "humans": humans,
        "humans_mask": np.ones(5),
    }
    pred = {"mask": np.ones(5), "positions": humans[:, 0:2] + 0.1, "velocities": humans[:, 2:4]}
    discount = planner.gamma ** (planner.dt * 1.0)
    env_order = planner.predict_humans(humans, pred)
    values, _ = planner.evaluate(obs, pred)
    np.testing.assert_allclose(
        values, discount * _lookahead_by_crowdnav(theirs, planner, obs, env_order), atol=1e-5
    )
    by_distance = _lookahead_by_crowdnav(theirs, planner, obs, env_order[[1, 3, 2, 4, 0]])
    assert np.abs(values - discount * by_distance).max() > 1e-3  # the order matters here
    planner.prediction = Prediction.CONSTANT_VELOCITY
    values, _ = planner.evaluate(obs, pred)
    far_to_near = [1, 3, 2, 4, 0]  # current distances 4.0, 3.5, 3.0, 2.8, 2.5
    cv = planner.predict_humans(humans, None)[far_to_near]
    np.testing.assert_allclose(
        values, discount * _lookahead_by_crowdnav(theirs, planner, obs, cv), atol=1e-5
    )


@pytest.fixture
def reference():
    if not REFERENCE.is_dir():
        pytest.skip(f"{REFERENCE} is not here (it ships in ../shared/reference)")
    return REFERENCE


@pytest.mark.parametrize("file", ["rl_model.pth", "il_model.pth"])
def test_studys_shipped_sarl_loads_with_crowdnavs_values(reference, file):
    raw = torch.load(reference / file, map_location="cpu", weights_only=True)
    net, meta = load_model(reference / file)
    assert net.kind == "sarl" and meta["planner"]["gamma"] == 0.9
    x = joint_states(1, b=9, n=10)
    with torch.no_grad():
        got = net(x, torch.ones(9, 10, dtype=torch.bool))
        expected = sarl_forward(raw, x)
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)


def test_eval_cli_runs_the_studys_model(reference, tmp_path):
    out = tmp_path / "e.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "socnav_mj.cli.eval",
            "--model",
            str(reference / "rl_model.pth"),
            "--env",
            "SimpleCircle",
            "--episodes",
            "2",
            "--no-progress",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "snt_sarl_curr_div-rl_model" in r.stdout and out.exists()
