import numpy as np
import pytest

from socnav_mj.config import RewardConfig
from socnav_mj.env import SocNavEnv
from socnav_mj.metrics import aggregate, combine, contact_onsets, episode_metrics, wilson_interval
from socnav_mj.reward import TERMS, reward
from socnav_mj.trajectory import Trajectory

CFG = RewardConfig()


@pytest.mark.parametrize(
    "collision,success,d_min,timeout,expected",
    [
        (True, False, -0.01, False, -0.25),
        (True, True, -0.01, False, -0.25),  # collision wins over success
        (False, True, 0.1, False, 1.0),
        (False, False, 0.1, False, (0.1 - 0.2) * 0.5 * 0.25),
        (False, False, 0.0, False, -0.025),
        (False, False, 0.2, False, 0.0),
        (False, False, 3.0, False, 0.0),
        (False, False, 0.1, True, 0.0),  # timeout step: CrowdNav gives 0
    ],
)
def test_reward_hand_values_and_both_paths_agree(collision, success, d_min, timeout, expected):
    r, terms = reward(collision, success, d_min, 0.25, CFG, timeout=timeout)
    assert r == pytest.approx(expected, abs=1e-15)
    assert r == pytest.approx(sum(terms[t] for t in TERMS), abs=0)
    rb, tb = reward(
        np.array([collision]),
        np.array([success]),
        np.array([d_min]),
        0.25,
        CFG,
        timeout=np.array([timeout]),
    )
    assert rb[0] == pytest.approx(r, abs=1e-15)
    for t in TERMS:
        assert tb[t][0] == pytest.approx(terms[t], abs=1e-15)


def test_reward_batches_over_any_shape():
    d = np.linspace(-0.1, 0.5, 81)
    r, terms = reward(d < 0, np.zeros(81, bool), d, 0.25, CFG)
    assert r.shape == (81,)
    np.testing.assert_allclose(r, sum(terms[t] for t in TERMS))
    assert np.all(r[d < 0] == -0.25) and np.all(r[d >= 0.2] == 0)


def make_traj(d_min, outcome, *, dt=0.25, robot_path=None, pair_steps=(), pair_codes=()):
    t = len(d_min)
    robot = (
        np.stack([np.zeros(t + 1), np.linspace(-4, -4 + t * 0.25, t + 1)], axis=1)
        if robot_path is None
        else np.asarray(robot_path, float)
    )
    z = np.zeros((t + 1, 1, 2))
    return Trajectory(
        env_name="X",
        seed=0,
        dt=dt,
        time_limit=25.0,
        robot_radius=0.3,
        robot_v_pref=1.0,
        robot_start=robot[0],
        robot_goal=np.array([0.0, 4.0]),
        human_radii=np.array([0.3]),
        human_goals=np.zeros((1, 2)),
        human_models=np.zeros(1, np.int8),
        robot_pos=robot,
        robot_vel=np.zeros((t + 1, 2)),
        human_pos=z,
        human_vel=z,
        standing=np.zeros((t + 1, 1), bool),
        actions=np.zeros((t, 2)),
        rewards=np.zeros(t),
        d_min=np.asarray(d_min, float),
        collision=np.zeros(t, bool),
        pair_steps=np.asarray(pair_steps, int),
        pair_codes=np.asarray(pair_codes, int),
        outcome=outcome,
    )


def test_episode_metrics_by_hand():
    # 6 steps; discomfort (< 0.2) at steps 1, 2 and the final (success) step, which CrowdNav
    # does not count as discomfort
    e = episode_metrics(make_traj([0.5, 0.1, 0.15, 0.3, 0.4, 0.05], "success"))
    assert e.n_steps == 6 and e.time == 1.5
    assert e.discomfort_steps == 2 and e.danger_sum == pytest.approx(0.25)
    assert e.closest_distance == pytest.approx(0.05)
    assert e.path_length == pytest.approx(1.5)
    c = episode_metrics(make_traj([0.5, 0.3, -0.02], "collision"))
    assert c.discomfort_steps == 0 and c.closest_distance == pytest.approx(-0.02)


def test_contact_onsets_count_new_touches_only():
    # pair 7 touches in steps 2, 3, 4 (one onset) and again at 6 (second onset); pair 9 at 3
    assert contact_onsets(np.array([2, 3, 4, 6, 3]), np.array([7, 7, 7, 7, 9])) == 3
    assert contact_onsets(np.array([], int), np.array([], int)) == 0


def test_aggregate_by_hand():
    eps = [
        episode_metrics(make_traj([0.5] * 40, "success")),
        episode_metrics(make_traj([0.5] * 60, "success")),
        episode_metrics(make_traj([0.1] * 10, "collision")),
        episode_metrics(make_traj([0.5] * 100, "timeout")),
    ]
    m = aggregate(eps)
    assert m["success"] == 0.5 and m["collision"] == 0.25 and m["timeout"] == 0.25
    assert m["time_to_goal_mean"] == pytest.approx(12.5) and m["time_to_goal_std"] == pytest.approx(
        2.5
    )
    assert m["discomfort_rate"] == pytest.approx(9 / 210)
    assert m["danger_distance_mean"] == pytest.approx(0.1)
    assert m["danger_distance_std"] == pytest.approx(0.0, abs=1e-9)  # nine steps at 0.1 m
    assert m["closest_distance_mean"] == pytest.approx((0.5 * 3 + 0.1) / 4)


def test_the_danger_distance_spread_pools_every_discomfort_step():
    """Mean and std over the discomfort steps of all episodes together (the study's
    "closest distance" column, mean +- std): here 0.05 x 3 and 0.15 x 1, by hand."""
    eps = [
        episode_metrics(make_traj([0.5, 0.05, 0.05, 0.5, 0.5], "timeout")),
        episode_metrics(make_traj([0.05, 0.15, 0.5], "timeout")),
        episode_metrics(make_traj([0.5] * 4, "success")),
    ]
    m = aggregate(eps)
    values = np.array([0.05, 0.05, 0.05, 0.15])
    assert m["danger_distance_mean"] == pytest.approx(values.mean())
    assert m["danger_distance_std"] == pytest.approx(values.std())  # 0.0433
    none = aggregate([episode_metrics(make_traj([0.5] * 4, "success"))])
    assert none["danger_distance_mean"] is None and none["danger_distance_std"] is None
    lo, hi = m["success_ci95"]
    assert lo < 0.5 < hi


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)
    lo, hi = wilson_interval(0, 50)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(0.0714, abs=1e-4)
    assert wilson_interval(10, 10)[1] == 1.0


def test_suite_aggregate_is_the_plain_mean():
    a = aggregate([episode_metrics(make_traj([0.5] * 40, "success"))] * 4)
    b = aggregate([episode_metrics(make_traj([0.1] * 10, "collision"))] * 4)
    c = combine({"A": a, "B": b})
    assert c["success"] == 0.5 and c["collision"] == 0.5 and c["episodes"] == 8
    assert c["time_to_goal_mean"] == pytest.approx(10.0)  # only A had successes
    assert c["discomfort_rate"] == pytest.approx((0.0 + 9 / 10) / 2)


def test_goal_progress_shaping_pays_per_metre_and_is_off_by_default():
    from socnav_mj.config import RewardConfig

    shaped = RewardConfig(goal_progress=0.5)
    r, terms = reward(False, False, 1.0, 0.25, shaped, progress=0.2)
    assert r == pytest.approx(0.1) and terms["reward_progress"] == pytest.approx(0.1)
    r, terms = reward(np.array([False, True]), np.array([False, False]), np.array([1.0, 1.0]),
                      0.25, shaped, progress=np.array([0.2, -0.1]))  # fmt: skip
    np.testing.assert_allclose(r, [0.1, -0.25 - 0.05])
    r, terms = reward(False, False, 1.0, 0.25, RewardConfig(), progress=0.2)
    assert r == 0.0 and terms["reward_progress"] == 0.0


def test_the_env_pays_goal_progress_for_the_distance_gained():
    from socnav_mj.env import SocNavEnv

    env = SocNavEnv("SimpleCircle", n_humans=1, config={"reward": {"goal_progress": 0.5}})
    env.reset(seed=0)
    before = np.hypot(*(env.agent_states()[0][0] - env.scenario.robot_goal))
    _, r, _, _, info = env.step([0.0, 1.0])  # straight at the goal (0, 4) from (0, -4)
    after = np.hypot(*(env.agent_states()[0][0] - env.scenario.robot_goal))
    assert info["reward_progress"] == pytest.approx(0.5 * (before - after))
    assert 0.2 < before - after <= 0.25 and r == pytest.approx(sum(info[t] for t in TERMS))


def test_crowdnav_collision_hand_values():
    from socnav_mj.events import crowdnav_collision

    rel = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    rel_vel = np.array([[-2.0, 0.0], [-2.0, 0.0], [1.0, 0.0], [-8.0, 0.0]])
    radii = np.array([0.6, 0.4, 0.6, 0.6])
    # 1 -> 0.5 m (< 0.6, not < 0.4); passing at 1 m; 1 -> -1 m through the origin
    assert crowdnav_collision(rel, rel_vel, radii, 0.25).tolist() == [True, False, False, True]


def test_batch_outcome_precedence_by_hand():
    from socnav_mj.events import OUTCOME_CODES, batch_outcome

    collision = np.array([False, True, False, False, True, False])
    success = np.array([False, True, True, False, False, False])
    time = np.array([1.0, 30.0, 30.0, 30.0, 2.0, 25.0 - 1e-10])
    codes = batch_outcome(collision, success, time, 25.0)
    # a collision beats a success beats a timeout; the limit is reached 1e-9 s early
    assert codes.tolist() == [0, 1, 2, 3, 1, 3]
    assert [None if OUTCOME_CODES[c] is None else OUTCOME_CODES[c].value for c in codes] == [
        None, "collision", "success", "timeout", "collision", "timeout"
    ]  # fmt: skip


def test_a_step_that_ends_overlapping_is_the_collision_step():
    """MuJoCo lists a contact at the substep after the overlap; when that falls in the next
    control step, the overlapping step itself is the collision (not a discomfort step with
    negative d_min and a collision booked one step late: a QA pass)."""
    from socnav_mj.policies.orca_robot import OrcaRobotPolicy

    env = SocNavEnv("DenseSquare", human_model="diverse")
    policy = OrcaRobotPolicy()
    overlapping = collisions = 0
    for seed in range(1000, 1012):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(policy.act(obs))
            done = term or trunc
            if info["d_min"] < 0:
                overlapping += 1
                assert info["collision"] and term and info["outcome"] == "collision", seed
        collisions += info["outcome"] == "collision"
    assert overlapping >= 1 and collisions >= overlapping
