"""The unicycle robot: turning in place, straight runs, bounds and acceleration limits."""

import math

import numpy as np
import pytest
from conftest import make_scenario

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError, InvalidActionError
from socnav_mj.robot import Kinematics, command, unicycle_step

UNICYCLE = {"robot": {"kinematics": "unicycle"}}


def lone_robot(config=UNICYCLE):
    env = SocNavEnv("SimpleCircle", n_humans=1, config=config)
    far = make_scenario([(6.0, 6.0)], [(6.0, 6.0)])  # one standing human out of the way
    obs, _ = env.reset(seed=0, options={"scenario": far})
    return env, obs


def test_turn_in_place_then_a_straight_run_along_the_heading():
    env, obs = lone_robot()
    assert obs["robot"][8] == pytest.approx(math.pi / 2)  # facing the goal (0, 4)
    start = env.agent_states()[0][0].copy()
    for _ in range(2):  # pi rad/s for 0.5 s: a quarter turn to the left, standing still
        obs, *_ = env.step([0.0, math.pi])
    assert obs["robot"][8] == pytest.approx(math.pi)
    assert np.allclose(env.agent_states()[0][0], start, atol=1e-9)
    for _ in range(8):  # 2 s straight ahead at 0.8 m/s: now along world -x
        obs, *_ = env.step([0.8, 0.0])
    pos, vel = env.agent_states()
    np.testing.assert_allclose(vel[0], [-0.8, 0.0], atol=0.01)
    assert pos[0, 0] - start[0] == pytest.approx(-0.8 * 2 + 0.8 * 0.02, abs=0.02)  # actuator lag
    assert abs(pos[0, 1] - start[1]) < 1e-6


def test_the_heading_stays_in_the_lookahead_range_through_many_turns():
    """robot[8] stays in [-pi, pi], where the planner's lookahead puts a candidate's heading
    (atan2 of its velocity): unwrapped, one heading reached the value net as two numbers."""
    from socnav_mj.robot import action_velocities

    env, obs = lone_robot()
    left = 1 + 5 * 15 + 4  # full speed, the largest turn to the left (+pi/4 a step)
    for _ in range(40):  # five full turns
        theta = float(obs["robot"][8])
        vx, vy = action_velocities(1.0, theta, Kinematics.UNICYCLE)[left]
        obs, *_ = env.step(command(left, 1.0, theta, Kinematics.UNICYCLE, 0.25))
        assert -math.pi <= obs["robot"][8] <= math.pi
        # the same angle (at +-pi both ends name it), not 2 pi apart
        assert abs(obs["robot"][8] - math.atan2(vy, vx)) < 1e-6 or abs(obs["robot"][8]) > 3.14


def test_bounds_and_acceleration_limits_are_respected():
    limits = {"robot": {"kinematics": "unicycle", "max_turn_rate": 1.0, "max_accel": 0.5,
                        "max_angular_accel": 2.0}}  # fmt: skip
    env, obs = lone_robot(limits)
    assert env.action_space.low.tolist() == [0.0, -1.0] and env.action_space.high[1] == 1.0
    speeds, headings = [], [env.theta]
    for _ in range(6):
        obs, *_ = env.step([5.0, 5.0])  # far beyond every bound
        speeds.append(float(np.hypot(*env.robot_command)))
        headings.append(env.unwrapped.theta)
    np.testing.assert_allclose(speeds, [0.125, 0.25, 0.375, 0.5, 0.625, 0.75])  # 0.5 m/s^2
    turns = np.diff(headings) / 0.25
    np.testing.assert_allclose(turns, [0.5, 1.0, 1.0, 1.0, 1.0, 1.0])  # 2 rad/s^2, then 1 rad/s
    env.step([-1.0, 0.0])  # no reversing: v >= 0
    assert np.hypot(*env.robot_command) == pytest.approx(0.75 - 0.125)
    with pytest.raises(InvalidActionError, match="NaN or inf"):
        env.step([np.nan, 0.0])
    with pytest.raises(InvalidActionError, match=r"\(v, omega\) in m/s and rad/s"):
        env.step([1.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="robot.max_accel must be > 0"):
        SocNavEnv("SimpleCircle", config={"robot": {"max_accel": 0}})


def test_the_81_action_set_as_unicycle_commands():
    v, turn = command(1 + 5 * 15 + 4, 1.0, 0.3, Kinematics.UNICYCLE, 0.25)
    assert v == pytest.approx(1.0) and turn == pytest.approx((math.pi / 4) / 0.25)
    assert command(0, 1.0, 0.3, Kinematics.UNICYCLE, 0.25).tolist() == [0.0, 0.0]
    # holonomic: the world velocity of the same index (heading 15: 15/16 of a turn)
    vx, vy = command(1 + 5 * 15 + 4, 1.0, 0.3, Kinematics.HOLONOMIC, 0.25)
    assert math.atan2(vy, vx) == pytest.approx(2 * math.pi * 15 / 16 - 2 * math.pi)
    assert unicycle_step(1.0, 0.0, 0.0, (0.0, 0.0), 0.25, v_max=1.0, omega_max=1.0) == (
        1.0,
        0.0,
        0.0,
    )


def test_a_unicycle_value_policy_drives_the_unicycle_robot_its_lookahead_assumed():
    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner
    from socnav_mj.policies.value_policy import ValuePolicy
    from socnav_mj.rollout import run_episode

    env = SocNavEnv("SimpleCircle", config=UNICYCLE)
    policy = ValuePolicy(make_network("sarl"), Planner(make_network("sarl"), kinematics="unicycle"))
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        theta = env.theta
        action = policy.act(obs, env.predict_humans())
        obs, *_ = env.step(action)
        expected = policy.planner.actions(1.0, theta)[policy.last.index]  # world velocity
        np.testing.assert_allclose(env.robot_command, expected, atol=1e-9)
        assert 0 <= action[0] <= 1.0 and abs(action[1]) <= math.pi + 1e-9
    holonomic = ValuePolicy(make_network("sarl"), Planner(make_network("sarl")))
    with pytest.raises(ConfigError, match="drives a holonomic robot, the env's robot is unicycle"):
        run_episode(env, holonomic, 0)


def test_training_and_evaluating_a_unicycle_model(tmp_path):
    import functools

    from socnav_mj.evaluation import EvalTask, evaluate
    from socnav_mj.learning.run_config import make_run_config
    from socnav_mj.learning.training import prepare_run_dir, train
    from socnav_mj.policies.value_policy import load_value_policy

    sets = ["train.val_episodes=2", "train.il_epochs=1", "train.train_batches=2",
            "train.probe_interval=0", "train.kinematics=unicycle"]  # fmt: skip
    run = make_run_config("sarl", "baseline", episodes=3, il_episodes=3, overrides=sets)
    prepare_run_dir(tmp_path / "u", run, resume=False, overwrite=False)
    train(run, tmp_path / "u", resume=False, progress=False)
    factory = functools.partial(load_value_policy, str(tmp_path / "u"))
    assert factory().kinematics == "unicycle"
    res = evaluate([EvalTask("DenseCircle", "diverse")], factory, episodes=2, workers=1)
    assert res["envs"]["DenseCircle/diverse"]["episodes"] == 2
    assert res["configs"]["DenseCircle/diverse"]["robot"]["kinematics"] == "unicycle"
