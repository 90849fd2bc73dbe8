"""The field's social metrics against hand-computed trajectories."""

import math

import numpy as np
import pytest

from socnav_mj import social_metrics as sm
from socnav_mj.env import SocNavEnv
from socnav_mj.metrics import aggregate, episode_metrics
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.recording import Recorder, run_episode


def line(a, b, n):
    return np.linspace(a, b, n + 1)


def test_path_efficiency_and_irregularity_of_a_straight_and_an_l_shaped_path():
    straight = line((0.0, 0.0), (3.0, 4.0), 10)
    assert sm.path_efficiency(straight) == pytest.approx(1.0)
    assert sm.path_irregularity(straight) == pytest.approx(0.0, abs=1e-12)
    ell = np.vstack([line((0.0, 0.0), (3.0, 0.0), 3), line((3.0, 0.0), (3.0, 4.0), 4)[1:]])
    assert sm.path_efficiency(ell) == pytest.approx(5 / 7)
    assert sm.path_irregularity(ell) == pytest.approx((math.pi / 2) / 7)
    # standing still in between carries no direction: the same single turn
    paused = np.vstack([ell[:4], ell[3:4], ell[3:]])
    assert sm.path_irregularity(paused) == pytest.approx((math.pi / 2) / 7)
    assert math.isnan(sm.path_efficiency(np.zeros((3, 2))))


def test_speed_acceleration_and_jerk_of_hand_made_traces():
    assert sm.mean_speed(np.array([[0.0, 0.0], [0.6, 0.8], [0.0, 1.0]])) == pytest.approx(1.0)
    t = np.arange(0, 4, 0.025)
    cruise = np.stack([1.2 * t, 0 * t], axis=1)
    assert sm.rms_acceleration_jerk(cruise, 0.025) == pytest.approx((0.0, 0.0), abs=1e-9)
    speeding_up = np.stack([0.5 * 0.8 * t**2, 0 * t], axis=1)  # a = 0.8 m/s^2, j = 0
    a, j = sm.rms_acceleration_jerk(speeding_up, 0.025)
    assert a == pytest.approx(0.8, rel=1e-6) and j == pytest.approx(0.0, abs=1e-6)


def test_intimate_and_personal_space_shares():
    assert sm.space_shares(np.array([0.3, 1.0, 2.0, 0.5])) == (0.25, 0.75)


def test_time_to_collision_head_on_parallel_and_overlapping():
    ttc = sm.time_to_collision(
        np.array([[5.0, 0.0], [0.0, 2.0], [0.3, 0.0], [5.0, 0.0]]),
        np.array([[-2.0, 0.0], [1.0, 0.0], [0.0, 0.0], [2.0, 0.0]]),
        np.array([0.6, 0.6, 0.6, 0.6]),
    )
    # head-on: a 4.4 m gap closing at 2 m/s; parallel: never; touching: now; apart: never
    np.testing.assert_allclose(ttc, [2.2, np.inf, 0.0, np.inf])
    robot = np.array([[0.0, 0.0], [1.0, 0.0]])
    humans = np.array([[[6.0, 0.0]], [[5.0, 0.0]]])
    vel_r, vel_h = np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([[[-1.0, 0.0]], [[-1.0, 0.0]]])
    got = sm.min_time_to_collision(robot, vel_r, 0.3, humans, vel_h, np.array([0.3]))
    assert got == pytest.approx(1.7)  # the second state: 3.4 m at 2 m/s


def test_humans_near_the_robot_disturbed_versus_far_ones():
    robot = np.zeros((3, 2))
    human_pos = np.array([[[1.0, 0.0], [5.0, 0.0]]] * 3)
    human_vel = np.array(
        [
            [[1.0, 0.0], [1.0, 0.0]],
            [[0.0, 0.5], [1.0, 0.0]],  # the near one slows to 0.5 and turns 90 degrees
            [[0.0, 0.5], [1.0, 0.0]],
        ]
    )
    near_v, far_v, near_h, far_h = sm.human_disturbance(robot, human_pos, human_vel, 0.25)
    assert near_v == pytest.approx((0.5 / 0.25) / 2)  # one step of 2 m/s^2, one of 0
    assert near_h == pytest.approx((math.pi / 2 / 0.25) / 2)
    assert far_v == 0.0 and far_h == 0.0


def test_a_recorded_episode_and_the_suite_aggregate_carry_them():
    env = Recorder(SocNavEnv("SimpleCircle", human_model="diverse"))
    episodes = [episode_metrics(run_episode(env, OrcaRobotPolicy(), 1000 + i)) for i in range(4)]
    ok = [e for e in episodes if e.outcome == "success"]
    assert ok and all(0.5 < e.path_efficiency <= 1.0 + 1e-12 for e in ok)
    assert all(0 < e.speed <= 1.0 + 1e-6 and e.rms_acceleration > 0 for e in episodes)
    assert all(0 <= e.intimate_share <= e.personal_share <= 1 for e in episodes)
    agg = aggregate(episodes)
    assert agg["path_efficiency_mean"] == pytest.approx(np.mean([e.path_efficiency for e in ok]))
    assert agg["rms_jerk_mean"] > 0 and "disturbance_heading_near_mean" in agg
