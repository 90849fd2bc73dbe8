import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import socnav_mj
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError, InvalidActionError, SocNavError
from socnav_mj.presets import ENVIRONMENTS
from socnav_mj.reward import TERMS


@pytest.mark.parametrize("name", list(ENVIRONMENTS))
def test_check_env_on_every_registered_id(name):
    env = gym.make(socnav_mj.env_id(name), human_model="diverse")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    infos = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        infos.append((r, info))
        if term or trunc:
            break
    return out, infos


def assert_same(run_a, run_b):
    (obs_a, inf_a), (obs_b, inf_b) = run_a, run_b
    assert len(obs_a) == len(obs_b)
    for a, b in zip(obs_a, obs_b, strict=False):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    for (ra, ia), (rb, ib) in zip(inf_a, inf_b, strict=False):
        assert ra == rb
        assert ia.keys() == ib.keys()
        for k in ia:
            np.testing.assert_array_equal(ia[k], ib[k])


@pytest.mark.parametrize("name", ["SimpleCircle", "DenseSquare"])
def test_same_seed_and_actions_are_bit_identical_and_history_free(name):
    actions = np.random.default_rng(0).uniform(-1, 1, (60, 2))
    env = SocNavEnv(name, human_model="diverse")
    first = rollout(env, 5, actions)
    rollout(env, 11, actions[::-1])  # some other history in between
    again = rollout(env, 5, actions)
    fresh = rollout(SocNavEnv(name, human_model="diverse"), 5, actions)
    assert_same(first, again)
    assert_same(first, fresh)


def test_observation_contract_and_padding():
    env = SocNavEnv("SimpleCircle", n_max=8)
    obs, info = env.reset(seed=0)
    assert obs["robot"].shape == (9,) and obs["humans"].shape == (8, 5)
    np.testing.assert_array_equal(obs["humans_mask"], [1] * 5 + [0] * 3)
    np.testing.assert_array_equal(obs["humans"][5:], 0.0)
    np.testing.assert_allclose(obs["robot"][:2], [0, -4])
    np.testing.assert_allclose(obs["robot"][4:8], [0.3, 0, 4, 1.0])
    s = env.scenario
    np.testing.assert_allclose(obs["humans"][:5, :2], s.human_starts, atol=1e-6)
    np.testing.assert_allclose(obs["humans"][:5, 4], s.human_radii, atol=1e-6)
    assert env.observation_space.contains(obs)


def test_info_every_step_and_reward_is_the_sum_of_its_terms():
    env = SocNavEnv("DenseCircle", human_model="diverse")
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(1)
    seen_discomfort = False
    for _ in range(140):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        for key in ("time", "d_min", "discomfort", "collision", "outcome", *TERMS):
            assert key in info
        assert r == pytest.approx(sum(info[t] for t in TERMS), abs=0)
        assert info["discomfort"] == (info["d_min"] < 0.2)
        seen_discomfort |= info["reward_discomfort"] < 0
        if term or trunc:
            break
    assert info["outcome"] in ("success", "collision", "timeout")
    assert term == (info["outcome"] in ("success", "collision"))
    assert trunc == (info["outcome"] == "timeout")


def test_time_limit_truncates(staged):
    env = SocNavEnv("SimpleCircle", n_humans=1, time_limit=2.0)
    env.reset(options={"scenario": staged([[3.0, 3.0]], [[3.0, 3.0]])})
    for _k in range(8):
        _, r, term, trunc, info = env.step([0.0, 0.0])
    assert trunc and not term and info["outcome"] == "timeout" and r == 0.0
    assert info["time"] == pytest.approx(2.0)
    with pytest.raises(SocNavError, match="reset"):
        env.step([0.0, 0.0])


def test_success_when_robot_reaches_goal(staged):
    env = SocNavEnv("SimpleCircle", n_humans=1)
    env.reset(options={"scenario": staged([[5.0, 5.0]], [[5.0, 5.0]])})
    for _ in range(40):
        _, r, term, trunc, info = env.step([0.0, 1.0])
        if term:
            break
    assert info["outcome"] == "success" and r == 1.0
    assert info["time"] == pytest.approx(7.75, abs=0.26)  # 7.7 m to within 0.3 m at 1 m/s


def test_actions_are_validated_and_clipped(staged):
    env = SocNavEnv("SimpleCircle")
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match="NaN or inf"):
        env.step([np.nan, 0.0])
    with pytest.raises(InvalidActionError, match=r"shape \(2,\)"):
        env.step([1.0, 0.0, 0.0])
    with pytest.raises(InvalidActionError, match="2 numbers"):
        env.step("fast")
    env.step([3.0, 4.0])  # speed 5 -> scaled to v_pref 1.0 in the same direction
    np.testing.assert_allclose(env.world.state.ctrl[0], [0.6, 0.8])


def test_unknown_options_fail_in_one_line():
    with pytest.raises(ConfigError, match="did you mean 'n_humans'"):
        SocNavEnv("SimpleCircle", n_human=3)
    with pytest.raises(ConfigError, match="unknown environment"):
        gym.make("socnav_mj/SimpleCircle-v0", env_name="Nope")
    with pytest.raises(gym.error.Error):
        gym.make("socnav_mj/Nope-v0")
    with pytest.raises(ConfigError, match="human_model"):
        SocNavEnv("SimpleCircle", human_model="zombie")


def test_predict_humans_is_side_effect_free_and_matches_the_step():
    env = SocNavEnv("SimpleSquare", human_model="diverse")
    env.reset(seed=4)
    for _ in range(6):
        env.step([0.0, 0.5])
    pred1 = env.predict_humans()
    pred2 = env.predict_humans()
    for k in pred1:
        np.testing.assert_array_equal(pred1[k], pred2[k])
    n = env.scenario.n_humans
    env.step([0.0, 0.5])
    np.testing.assert_array_equal(env.world.state.ctrl[1 : n + 1], pred1["velocities"][:n])
    # and a run that queries every step equals one that never does
    a = SocNavEnv("SimpleSquare", human_model="diverse")
    b = SocNavEnv("SimpleSquare", human_model="diverse")
    a.reset(seed=9)
    b.reset(seed=9)
    for _ in range(20):
        a.predict_humans()
        oa = a.step([0.3, 0.3])[0]
        ob = b.step([0.3, 0.3])[0]
        np.testing.assert_array_equal(oa["humans"], ob["humans"])


def test_robot_invisible_humans_ignore_it(staged):
    # a human walking straight at the standing robot: only a visible robot slows it down
    sc = staged([[0.0, -1.5]], [[0.0, -8.0]])
    paths = {}
    for visible in (True, False):
        env = SocNavEnv("SimpleCircle", n_humans=1, robot_visible=visible)
        env.reset(options={"scenario": sc})
        env.step([0.0, 0.0])
        paths[visible] = env.predict_humans()["velocities"][0]
    np.testing.assert_allclose(paths[False], [0.0, -1.0], atol=1e-6)
    assert np.hypot(*paths[True]) < 0.5


def _crowdnav_hit_by_hand(rel, rel_vel, radii_sum, dt):
    """CrowdNav's point_to_segment_dist of the origin to the step's relative segment."""
    hits = []
    for (px, py), (vx, vy), r in zip(rel, rel_vel, radii_sum, strict=True):
        ex, ey = px + vx * dt, py + vy * dt
        dx, dy = ex - px, ey - py
        u = 0.0 if dx == dy == 0 else min(1.0, max(0.0, -(px * dx + py * dy) / (dx * dx + dy * dy)))
        hits.append(math.hypot(px + u * dx, py + u * dy) < r)
    return any(hits)


def test_crowdnav_collision_test_is_crowdnavs_check_of_the_state_before_the_step():
    """``collision_test=crowdnav``: the flag is CrowdNav's segment test of each human's
    velocity at the step's start against the robot's command (recomputed by hand); the
    physics is the default's; and it flags steps in which no body touched, which the
    default (a MuJoCo contact) never does."""
    env = SocNavEnv("DenseCircle", human_model="diverse", config={"collision_test": "crowdnav"})
    steps = flagged = untouched = 0
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            robot = obs["robot"].astype(float)
            to_goal = robot[5:7] - robot[0:2]
            action = to_goal / np.linalg.norm(to_goal)  # v_pref 1: the command itself
            n = env.scenario.n_humans
            pos, vel = env.world.state.pos.copy(), env.world.state.vel.copy()
            expected = _crowdnav_hit_by_hand(
                pos[1 : n + 1] - pos[0],
                vel[1 : n + 1] - action,
                env.scenario.human_radii + env.scenario.robot_radius,
                env.dt,
            )
            obs, _, terminated, truncated, info = env.step(action)
            assert info["collision"] == expected, (seed, info["time"])
            steps += 1
            flagged += expected
            untouched += expected and info["d_min"] > 0
            done = terminated or truncated
    assert steps > 100 and flagged >= 3 and untouched >= 1


def test_standing_humans_stand_from_the_first_step_while_the_others_walk():
    env = SocNavEnv(
        "SimpleCircle", human_model="diverse", config={"scenario": {"standing_share": 0.5}}
    )
    moved_any = False
    stood = 0
    for seed in range(6):
        env.reset(seed=seed)
        s = env.unwrapped.scenario
        still = np.all(s.human_goals == s.human_starts, axis=1)
        stood += int(still.sum())
        for _ in range(8):
            env.step([0.0, 0.0])
        pos = env.unwrapped.agent_states()[0][1:]
        shift = np.hypot(*(pos - s.human_starts).T)
        assert np.all(shift[still] < 0.05), shift[still]  # no one comes close in 2 s
        assert env.unwrapped.standing_humans()[still].all()
        moved_any |= bool(np.any(shift[~still] > 1.0))
    assert stood > 0 and moved_any
