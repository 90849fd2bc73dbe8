import numpy as np
import pytest

from socnav_mj.errors import ScenarioError
from socnav_mj.presets import ENVIRONMENTS, env_config
from socnav_mj.scenarios import sample
from socnav_mj.types import HumanModel


def scen(name, seed, **scenario):
    cfg = env_config(name, {"scenario": scenario} if scenario else None)
    return sample(np.random.default_rng(seed), cfg.scenario), cfg.scenario


@pytest.mark.parametrize("name", list(ENVIRONMENTS))
def test_sampling_is_a_pure_function_of_the_generator(name):
    a, _ = scen(name, 7, human_model="diverse")
    b, _ = scen(name, 7, human_model="diverse")
    for f in ("human_starts", "human_goals", "human_radii", "human_v_pref", "human_models"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    c, _ = scen(name, 8, human_model="diverse")
    assert not np.array_equal(a.human_starts, c.human_starts)


@pytest.mark.parametrize("name", ["SimpleCircle", "LargeCircle", "DenseCircle"])
def test_circle_crossing_geometry(name):
    for seed in range(20):
        s, cfg = scen(name, seed)
        np.testing.assert_array_equal(s.robot_start, [0, -cfg.circle_radius])
        np.testing.assert_array_equal(s.robot_goal, [0, cfg.circle_radius])
        np.testing.assert_allclose(s.human_goals, -s.human_starts)
        # noise per axis is within +-0.5 v_pref of the circle point
        r = np.hypot(*s.human_starts.T)
        assert np.all(np.abs(r - cfg.circle_radius) <= np.sqrt(2) * 0.5 * s.human_v_pref + 1e-9)
        # each start is clear of every earlier agent's start and goal (robot first)
        pts = [s.robot_start, s.robot_goal]
        rad = [s.robot_radius, s.robot_radius]
        for i in range(s.n_humans):
            d = np.hypot(*(np.array(pts) - s.human_starts[i]).T)
            assert np.all(d >= s.human_radii[i] + np.array(rad) + 0.2)
            pts += [s.human_starts[i], s.human_goals[i]]
            rad += [s.human_radii[i]] * 2


@pytest.mark.parametrize("name", ["SimpleSquare", "LargeSquare", "DenseSquare"])
def test_square_crossing_geometry(name):
    for seed in range(20):
        s, cfg = scen(name, seed)
        w = cfg.square_width
        assert np.all(np.abs(s.human_starts) <= w / 2 + 1e-9)
        assert np.all(np.abs(s.human_goals) <= w / 2 + 1e-9)
        # start and goal on opposite sides of x = 0
        assert np.all(np.sign(s.human_starts[:, 0]) * np.sign(s.human_goals[:, 0]) <= 0)
        for kind, robot_pt in (("human_starts", s.robot_start), ("human_goals", s.robot_goal)):
            pts, rad = [robot_pt], [s.robot_radius]
            for i in range(s.n_humans):
                p = getattr(s, kind)[i]
                d = np.hypot(*(np.array(pts) - p).T)
                assert np.all(d >= s.human_radii[i] + np.array(rad) + 0.2)
                pts.append(p)
                rad.append(s.human_radii[i])


def test_attribute_randomisation():
    s, _ = scen("LargeSquare", 3)
    assert np.all((s.human_radii >= 0.3) & (s.human_radii <= 0.5))
    assert np.all((s.human_v_pref >= 0.5) & (s.human_v_pref <= 1.5))
    assert len(np.unique(s.human_radii)) == s.n_humans
    f, _ = scen("LargeSquare", 3, randomize_attributes=False)
    assert np.all(f.human_radii == 0.3) and np.all(f.human_v_pref == 1.0)


def test_diverse_assignment_is_a_fair_coin():
    models = np.concatenate(
        [scen("DenseSquare", s, human_model="diverse")[0].human_models for s in range(100)]
    )
    frac = np.mean(models == HumanModel.SOCIAL_FORCE)
    assert 0.45 < frac < 0.55  # 2000 coins: +-0.022 at 95 %
    assert np.all(
        scen("DenseSquare", 0, human_model="sf")[0].human_models == HumanModel.SOCIAL_FORCE
    )
    assert np.all(scen("DenseSquare", 0)[0].human_models == HumanModel.ORCA)


def test_impossible_crowd_is_a_clear_error():
    with pytest.raises(ScenarioError, match="could not place human .* of 80.*use fewer humans"):
        scen("SimpleCircle", 0, n_humans=80, max_tries=50, max_restarts=2)


def test_scenario_arrays_are_frozen():
    s, _ = scen("SimpleCircle", 0)
    with pytest.raises(ValueError):
        s.human_starts[0, 0] = 1.0


def test_standing_humans_keep_their_start_and_change_no_other_draw():
    stands = 0
    for seed in range(40):
        base, _ = scen("DenseSquare", seed, human_model="diverse")
        s, _ = scen("DenseSquare", seed, human_model="diverse", standing_share=0.25)
        for f in ("human_starts", "human_radii", "human_v_pref", "human_models"):
            np.testing.assert_array_equal(getattr(s, f), getattr(base, f))
        still = np.all(s.human_goals == s.human_starts, axis=1)
        np.testing.assert_array_equal(s.human_goals[~still], base.human_goals[~still])
        stands += int(still.sum())
    assert 0.18 < stands / (40 * 20) < 0.32  # 800 coins at 0.25: +-0.03 at 95 %
    none, _ = scen("DenseSquare", 0, standing_share=0.0)
    assert not np.any(np.all(none.human_goals == none.human_starts, axis=1))
    with pytest.raises(Exception, match=r"standing_share must be in \[0, 1\]"):
        scen("DenseSquare", 0, standing_share=1.5)
