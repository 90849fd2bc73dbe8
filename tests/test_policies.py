import math

import numpy as np
import pytest
import torch

from socnav_mj.env import SocNavEnv
from socnav_mj.policies.checkpoint import CheckpointError, load_model, save_model
from socnav_mj.policies.features import COL, FEATURES, rotate
from socnav_mj.policies.networks import (
    CADRL,
    LSTMRL,
    SARL,
    ValueNetwork,
    make_network,
    n_parameters,
)
from socnav_mj.policies.planner import Planner, Prediction
from socnav_mj.robot import N_ACTIONS, action_table, action_velocities, speed_fractions


def test_action_set_by_hand():
    # (e^(k/5) - 1) / (e - 1); SPEC rounds the third to 0.479
    np.testing.assert_allclose(speed_fractions(), [0.1289, 0.2862, 0.4785, 0.7132, 1.0], atol=1e-4)
    v = action_velocities(1.0)
    assert v.shape == (N_ACTIONS, 2) == (81, 2)
    np.testing.assert_array_equal(v[0], [0.0, 0.0])
    np.testing.assert_allclose(v[1:6, 0], speed_fractions())  # heading 0: +x, 5 speeds
    np.testing.assert_allclose(v[1:6, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(v[1 + 4 * 5 + 4], [0.0, 1.0], atol=1e-12)  # heading 4 = 90 deg
    np.testing.assert_allclose(v[1 + 8 * 5], [-speed_fractions()[0], 0.0], atol=1e-12)
    t = action_table(1.5)
    assert np.isclose(t[1:, 0].max(), 1.5) and np.isclose(t[-1, 1], 15 * 2 * np.pi / 16)


def test_features_by_hand():
    # robot at (1, 1) heading for (1, 5): the frame's x-axis is world +y
    robot = torch.tensor([[1.0, 1.0, 0.5, 0.2, 0.3, 1.0, 5.0, 1.0, 0.7]])
    humans = torch.tensor([[[2.0, 1.0, 0.0, -1.0, 0.4]]])
    f = rotate(robot, humans)[0, 0]
    assert len(FEATURES) == 13
    expected = {
        "dg": 4.0,
        "v_pref": 1.0,
        "theta": 0.0,
        "radius": 0.3,
        "vx": 0.2,
        "vy": -0.5,  # world (0.5, 0.2) in a frame rotated by 90 deg
        "px": 0.0,
        "py": -1.0,  # human 1 m to the robot's right
        "vx_h": -1.0,
        "vy_h": 0.0,
        "r_h": 0.4,
        "da": 1.0,
        "r_sum": 0.7,
    }
    for name, value in expected.items():
        assert f[COL[name]].item() == pytest.approx(value, abs=1e-6), name
    f_uni = rotate(robot, humans, holonomic=False)[0, 0]
    assert f_uni[COL["theta"]].item() == pytest.approx(0.7 - math.pi / 2, abs=1e-6)


@pytest.mark.parametrize("cls,count", [(CADRL, 27401), (LSTMRL, 46851), (SARL, 96502)])
def test_parameter_counts(cls, count):
    assert n_parameters(cls()) == count


@pytest.mark.parametrize("kind", ["cadrl", "lstm_rl", "sarl"])
def test_padding_never_changes_a_value(kind):
    torch.manual_seed(0)
    net = make_network(kind)
    x = torch.randn(3, 4, 13)
    m = torch.ones(3, 4, dtype=torch.bool)
    padded = torch.cat([x, torch.randn(3, 3, 13) * 50], dim=1)
    pm = torch.cat([m, torch.zeros(3, 3, dtype=torch.bool)], dim=1)
    torch.testing.assert_close(net(x, m), net(padded, pm))


def test_lstm_sees_humans_far_to_near():
    torch.manual_seed(0)
    net = LSTMRL()
    x = torch.randn(1, 3, 13)
    x[0, :, :6] = x[0, 0, :6]  # the robot's own columns repeat on every row
    x[0, :, COL["da"]] = torch.tensor([1.0, 3.0, 2.0])
    m = torch.ones(1, 3, dtype=torch.bool)
    perm = x[:, [2, 0, 1]]
    torch.testing.assert_close(net(x, m), net(perm, m))  # order in, same sorted order used


def test_sarl_attention_is_a_masked_softmax():
    net = SARL()
    x, m = torch.randn(2, 5, 13), torch.ones(2, 5, dtype=torch.bool)
    m[1, 3:] = False
    v, w = net.evaluate(x, m)
    torch.testing.assert_close(v, net(x, m))
    torch.testing.assert_close(w.sum(1), torch.ones(2))
    assert torch.all(w[1, 3:] == 0)


class GoalDistance(ValueNetwork):
    """A stand-in value: closer to the goal is better (V = -distance)."""

    kind = "cadrl"

    def forward(self, x, mask):
        return -x[:, 0, COL["dg"]]


def test_sarl_unpadded_fast_path_is_bitwise_the_masked_computation():
    torch.manual_seed(0)
    net = SARL()
    e = torch.randn(7, 5, 100, requires_grad=True)
    full = torch.ones(7, 5, dtype=torch.bool)
    fast = net.weights(e, full)
    # the general path, written out: masked mean, masked softmax, NaN guard
    m = full.to(e.dtype)[..., None]
    mean = (e * m).sum(1) / m.sum(1).clamp(min=1.0)
    first = net.attention[0]
    hidden = e @ first.weight[:, :100].T + (mean @ first.weight[:, 100:].T + first.bias)[:, None]
    scores = net.attention[2:](torch.relu(hidden)).squeeze(-1).masked_fill(~full, -float("inf"))
    slow = torch.softmax(scores, dim=1).nan_to_num(0.0)
    assert torch.equal(fast, slow)
    (g_fast,) = torch.autograd.grad(fast[:, 0].sum(), e)
    (g_slow,) = torch.autograd.grad(slow[:, 0].sum(), e)
    assert torch.equal(g_fast, g_slow)


def test_planner_heads_for_the_goal_and_avoids_a_collision(staged):
    env = SocNavEnv("SimpleCircle", n_humans=1)
    planner = Planner(GoalDistance(), prediction=Prediction.QUERY)
    obs, _ = env.reset(options={"scenario": staged([[4.0, 4.0]], [[4.0, 4.0]])})
    d = planner.decide(obs, env.unwrapped.predict_humans())
    assert d.index == 1 + 4 * 5 + 4  # full speed straight up, to the goal
    assert d.values.shape == (81,) and np.argmax(d.values) == d.index
    # a standing human 0.7 m ahead: going straight at full speed would collide
    obs, _ = env.reset(options={"scenario": staged([[0.0, -3.3]], [[0.0, -3.3]])})
    d = planner.decide(obs, env.unwrapped.predict_humans())
    assert d.index != 1 + 4 * 5 + 4
    straight = d.values[1 + 4 * 5 + 4]
    assert straight < d.values[d.index] and straight < -0.2  # the collision term is in
    nxt = obs["robot"][:2] + d.action * 0.25
    assert np.hypot(*(nxt - [0.0, -3.3])) > 0.6  # the chosen step keeps clear


def test_planner_batches_all_actions_once(staged):
    calls = []

    class Counting(GoalDistance):
        def forward(self, x, mask):
            calls.append(x.shape)
            return super().forward(x, mask)

    env = SocNavEnv("DenseSquare")
    obs, _ = env.reset(seed=0)
    Planner(Counting()).decide(obs, env.unwrapped.predict_humans())
    assert calls == [torch.Size([81, 20, 13])]


def test_goal_horizon_shows_the_network_a_waypoint_on_the_line_to_the_goal(staged):
    seen = []

    class Recording(GoalDistance):
        def forward(self, x, mask):
            seen.append(x[:, 0, COL["dg"]].clone())
            return super().forward(x, mask)

    env = SocNavEnv("SimpleCircle", n_humans=1)
    obs, _ = env.reset(options={"scenario": staged([[4.0, 4.0]], [[4.0, 4.0]])})
    pred = env.unwrapped.predict_humans()
    assert np.hypot(*(obs["robot"][5:7] - obs["robot"][0:2])) == pytest.approx(8.0)
    far = Planner(Recording(), goal_horizon=3.0).decide(obs, pred)
    stop, straight = 0, 1 + 4 * 5 + 4
    assert float(seen[-1][stop]) == pytest.approx(3.0)  # standing still: 3 m to the waypoint
    assert float(seen[-1][straight]) == pytest.approx(2.75)  # full speed at it for 0.25 s
    # the same values as a planner whose goal really is 3 m ahead (no reward near either)
    near = {k: v.copy() for k, v in obs.items()}
    near["robot"][5:7] = obs["robot"][0:2] + [0.0, 3.0]
    np.testing.assert_allclose(far.values, Planner(Recording()).decide(near, pred).values)
    # within the horizon nothing changes
    inside = Planner(Recording(), goal_horizon=10.0).decide(obs, pred).values
    np.testing.assert_array_equal(inside, Planner(Recording()).decide(obs, pred).values)
    with pytest.raises(ValueError, match="goal_horizon must be > 0"):
        Planner(Recording(), goal_horizon=0.0)


def test_crowdnav_collision_test_scores_actions_against_current_velocities():
    """Planner(collision_test=crowdnav): the lookahead's collision term uses each human's
    current velocity, as CrowdNav's env does; by default the predicted next state."""
    straight = 1 + 4 * 5 + 4  # full speed straight up, toward the goal
    obs = {
        "robot": np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 10.0, 1.0, np.pi / 2]),
        # 0.9 m to the right, running at the robot's path at 2 m/s ...
        "humans": np.array([[0.9, 0.0, -2.0, 0.0, 0.3]]),
        "humans_mask": np.ones(1),
    }
    # ... but about to turn away: its next state is 1.4 m out, moving off
    pred = {"mask": np.ones(1), "positions": np.array([[1.4, 0.0]]),
            "velocities": np.array([[2.0, 0.0]])}  # fmt: skip
    contact = Planner(GoalDistance()).evaluate(obs, pred)[0]
    crowdnav = Planner(GoalDistance(), collision_test="crowdnav").evaluate(obs, pred)[0]
    # CrowdNav's segment: (0.9, 0) -> (0.9, 0) + ((-2, 0) - (0, 1)) * 0.25 = (0.4, -0.25),
    # 0.47 m from the robot, under the 0.6 m radii: the collision penalty
    assert crowdnav[straight] - contact[straight] == pytest.approx(-0.25)
    # standing still: 0.9 -> 0.4 m along the x axis, a collision for CrowdNav only
    assert crowdnav[0] - contact[0] == pytest.approx(-0.25)
    # straight away from it: no collision, but CrowdNav's segment ends 0.65 m apart, a
    # 0.05 m gap inside the 0.2 m comfort distance: (0.05 - 0.2) * 0.5 * 0.25
    left = int(np.argmin(action_velocities(1.0)[:, 0]))
    assert crowdnav[left] - contact[left] == pytest.approx(-0.01875)


def test_crowdnavs_constant_velocity_lookahead_scores_the_steps_end_only():
    """CrowdNav's planner without "query env" rates an action by its compute_reward: the
    distances at the step's end, so a human who crosses the robot's path within the step
    costs nothing; the contact test (closest approach during the step) penalises it."""
    straight = 1 + 4 * 5 + 4  # full speed straight up: (0, 0) -> (0, 0.25)
    obs = {
        "robot": np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 10.0, 1.0, np.pi / 2]),
        # 1.0 m to the right at y = 0.125, running left at 8 m/s: it ends 1.0 m to the left
        "humans": np.array([[1.0, 0.125, -8.0, 0.0, 0.3]]),
        "humans_mask": np.ones(1),
    }
    cv = {"prediction": "constant_velocity"}
    contact = Planner(GoalDistance(), **cv).evaluate(obs)[0]
    crowdnav = Planner(GoalDistance(), collision_test="crowdnav", **cv).evaluate(obs)[0]
    # at the end: robot (0, 0.25), human (-1, 0.125): 1.008 m apart, 0.408 m of surface gap
    assert crowdnav[straight] - contact[straight] == pytest.approx(0.25)  # contact: collided
    gamma = Planner(GoalDistance()).gamma
    assert crowdnav[straight] == pytest.approx(gamma**0.25 * -(10.0 - 0.25), rel=1e-9)


def test_run_episode_hands_the_envs_collision_test_to_the_planner():
    from socnav_mj.policies.value_policy import ValuePolicy
    from socnav_mj.rollout import run_episode

    policy = ValuePolicy(GoalDistance(), Planner(GoalDistance()))
    env = SocNavEnv("SimpleCircle", config={"collision_test": "crowdnav", "time_limit": 1.0})
    run_episode(env, policy, seed=0)
    assert policy.planner.collision_test == "crowdnav"
    run_episode(SocNavEnv("SimpleCircle", time_limit=1.0), policy, seed=0)
    assert policy.planner.collision_test == "contact"


def test_policies_plan_over_the_envs_control_step():
    """As CrowdNav sets every policy's time step from its env: a value policy's lookahead
    moves the robot over the env's control step (0.125 s here, the default 0.25 s before),
    and the ORCA robot's RVO2 solves over it, obstacles kept."""
    from socnav_mj.policies.orca_robot import OrcaRobotPolicy
    from socnav_mj.policies.value_policy import ValuePolicy
    from socnav_mj.rollout import run_episode

    fine = {"physics": {"control_dt": 0.125}, "time_limit": 1.0}
    policy = ValuePolicy(GoalDistance(), Planner(GoalDistance()))
    env = SocNavEnv("SimpleCircle", config=fine)
    obs, _ = env.reset(seed=0)
    run_episode(env, policy, seed=0)
    assert policy.planner.dt == 0.125
    alone = SocNavEnv("SimpleCircle", n_humans=0, config=fine)
    run_episode(alone, policy, seed=0)
    obs, _ = alone.reset(seed=0)
    values, _ = policy.planner.evaluate(obs, alone.predict_humans())
    robot = obs["robot"].astype(float)
    nxt = robot[0:2] + policy.planner.actions(float(robot[7]), 0.0) * 0.125  # V = -dg there
    expected = -np.hypot(*(nxt - robot[5:7]).T) * policy.planner.gamma ** (0.125 * robot[7])
    np.testing.assert_allclose(values, expected, rtol=1e-5)  # no human: no reward term
    run_episode(SocNavEnv("SimpleCircle", time_limit=1.0), policy, seed=0)
    assert policy.planner.dt == 0.25
    orca = OrcaRobotPolicy()
    run_episode(SocNavEnv("Corridor", config=fine), orca, seed=0)
    assert orca.solver.sim.getTimeStep() == 0.125 and orca.solver.sim.getNumObstacleVertices() > 0
    # a step RVO2 cannot hold exactly (single precision) keeps its solver across episodes
    tenth = OrcaRobotPolicy(dt=0.1)
    solver = tenth.solver
    run_episode(
        SocNavEnv("SimpleCircle", config={"physics": {"control_dt": 0.1}, "time_limit": 0.5}),
        tenth,
        seed=0,
    )
    assert tenth.solver is solver


def test_models_of_other_training_seeds_get_their_own_labels():
    """cd-sarl and cd-sarl-s1 both record the name CD-SARL; their labels (tables, video
    and trajectory file names) must differ, or one seed's videos overwrite the other's."""
    from socnav_mj.policies.checkpoint import model_name
    from socnav_mj.policies.factory import policy_factory
    from socnav_mj.policies.value_policy import load_value_policy

    assert load_value_policy("cd-sarl").name == "CD-SARL"
    assert load_value_policy("cd-sarl-s1").name == "CD-SARL-s1"
    assert policy_factory(None, "bl-sarl-s2")().name == "BL-SARL-s2"
    assert model_name({"name": "X-s3", "config": {"seed": 3}}, "sarl") == "X-s3"
    assert model_name({}, "sarl") == "sarl"


def test_shipped_models_load_by_name(tmp_path, monkeypatch):
    import socnav_mj.policies.checkpoint as ck

    (tmp_path / "cd-sarl").mkdir()
    save_model(tmp_path / "cd-sarl" / "model.pt", make_network("sarl"), {"name": "CD-SARL"})
    monkeypatch.setattr(ck, "shipped_models_dir", lambda: tmp_path)
    net, meta = load_model("cd-sarl")
    assert net.kind == "sarl" and meta["name"] == "CD-SARL"
    with pytest.raises(CheckpointError, match=r"name a shipped model \(cd-sarl\)"):
        load_model("cd-sral")


def test_checkpoint_round_trip_and_errors(tmp_path):
    net = make_network("sarl")
    save_model(tmp_path / "m.pt", net, {"planner": {"gamma": 0.9}})
    back, meta = load_model(tmp_path / "m.pt")
    assert meta["planner"]["gamma"] == 0.9
    for k, v in net.state_dict().items():
        torch.testing.assert_close(back.state_dict()[k], v)
    with pytest.raises(
        CheckpointError, match="holds a sarl model, which cannot be loaded as cadrl"
    ):
        load_model(tmp_path / "m.pt", expected_kind="cadrl")
    with pytest.raises(CheckpointError, match="no model at"):
        load_model(tmp_path / "missing")
    (tmp_path / "bad.pt").write_bytes(b"not a model")
    with pytest.raises(CheckpointError, match="not a socnav_mj model file"):
        load_model(tmp_path / "bad.pt")


def test_unicycle_actions_turn_relative_to_the_heading():
    from socnav_mj.robot import Kinematics

    v = action_velocities(1.0, theta=math.pi / 2, kinematics=Kinematics.UNICYCLE)
    assert v.shape == (81, 2)
    headings = np.arctan2(v[1:, 1], v[1:, 0])
    # every turn lies within +-45 degrees of the current heading (straight up)
    assert np.all(np.abs(headings - math.pi / 2) <= math.pi / 4 + 1e-9)
    np.testing.assert_allclose(np.hypot(*v[1:6].T), speed_fractions())


@pytest.mark.parametrize("kind", ["cadrl", "lstm_rl", "sarl"])
def test_the_planner_decides_when_no_human_is_perceived(kind):
    env = SocNavEnv("SimpleCircle", config={"sensors": {"range": 0.5}})  # nobody that close
    obs, _ = env.reset(seed=0)
    assert obs["humans_mask"].sum() == 0
    planner = Planner(make_network(kind))
    values, _ = planner.evaluate(obs, env.predict_humans())
    assert np.all(np.isfinite(values))
    d = planner.decide(obs, env.predict_humans())
    assert d.action.shape == (2,) and np.isfinite(d.action).all()
