import re

import numpy as np
import pytest

from socnav_mj.errors import ScenarioError
from socnav_mj.obstacles import Obstacle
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


def _standing_mask(s):
    return np.all(s.human_goals == s.human_starts, axis=1)


def test_standing_humans_on_the_path_stand_clear_near_the_robots_line_and_change_no_other_draw():
    """``standing_place=path`` moves each standing human into the band around the robot's
    start->goal line (x within 1.5 m, y a quarter to three quarters of the way), clear of
    the robot's ends, every other start and the moving humans' goals; the coins, the
    attributes and the moving humans are those of ``standing_place=start``."""
    from socnav_mj.scenarios.sampling import STANDING_PATH_HALF_WIDTH

    moved = 0
    for seed in range(30):
        at_start, _ = scen("SimpleCircle", seed, human_model="diverse", standing_share=0.5)
        s, cfg = scen("SimpleCircle", seed, human_model="diverse", standing_share=0.5,
                      standing_place="path")  # fmt: skip
        again, _ = scen("SimpleCircle", seed, human_model="diverse", standing_share=0.5,
                        standing_place="path")  # fmt: skip
        np.testing.assert_array_equal(s.human_starts, again.human_starts)
        for f in ("human_radii", "human_v_pref", "human_models"):
            np.testing.assert_array_equal(getattr(s, f), getattr(at_start, f))
        still = _standing_mask(s)
        np.testing.assert_array_equal(still, _standing_mask(at_start))
        np.testing.assert_array_equal(s.human_starts[~still], at_start.human_starts[~still])
        np.testing.assert_array_equal(s.human_goals[~still], at_start.human_goals[~still])
        r = s.human_radii
        for i in np.flatnonzero(still):
            p = s.human_starts[i]
            moved += 1
            # the robot goes (0, -4) -> (0, 4): a quarter to three quarters is y in [-2, 2]
            assert abs(p[0]) <= STANDING_PATH_HALF_WIDTH + 1e-9 and -2 - 1e-9 <= p[1] <= 2 + 1e-9
            for q, rq in ((s.robot_start, s.robot_radius), (s.robot_goal, s.robot_radius)):
                assert np.hypot(*(p - q)) >= r[i] + rq + cfg.clearance
            for j in range(s.n_humans):
                if j != i:
                    assert np.hypot(*(p - s.human_starts[j])) >= r[i] + r[j] + cfg.clearance
                if j != i and not still[j]:
                    assert np.hypot(*(p - s.human_goals[j])) >= r[i] + r[j] + cfg.clearance
    assert moved > 40  # 150 coins at 0.5


def test_standing_humans_on_the_path_keep_clear_of_obstacles_or_stay_at_their_start():
    """An obstacle across the middle of the robot's line: no standing human is put inside
    it or within its clearance; with the whole band blocked, each stays at its own start."""
    from socnav_mj.obstacles import Obstacle, obstacle_distances
    from socnav_mj.types import ObstacleKind

    middle = Obstacle("mid", ObstacleKind.BOX, (0.0, 0.0), (0.8, 0.8))
    band = Obstacle("band", ObstacleKind.BOX, (0.0, 0.0), (2.5, 2.4))
    cfg = env_config("SimpleCircle", {"scenario": {"standing_share": 1.0,
                                                   "standing_place": "path"}}).scenario  # fmt: skip
    placed = 0
    for seed in range(10):
        s = sample(np.random.default_rng(seed), cfg, [middle])
        d = obstacle_distances([middle], s.human_starts)
        assert np.all(d >= s.human_radii + cfg.clearance - 1e-9)
        placed += int(np.sum(np.abs(s.human_starts[:, 1]) <= 2.0))
        blocked = sample(np.random.default_rng(seed), cfg, [band])
        plain = sample(np.random.default_rng(seed), env_config("SimpleCircle", {"scenario": {
            "standing_share": 1.0}}).scenario, [band])  # fmt: skip
        np.testing.assert_array_equal(blocked.human_starts, plain.human_starts)
    assert placed > 20  # most of the 50 found a place beside the obstacle


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937, np.random.Philox])
def test_uniform_from_one_random_draw_is_numpys_uniform(bit_generator):
    """The samplers draw ``rng.random(k)`` once and map each value with
    ``scenarios.base.uniform``: the same floats as ``rng.uniform`` calls, and the generator
    ends in the same state."""
    from socnav_mj.scenarios.base import uniform

    ranges = [(0.3, 0.5), (0.5, 1.5), (-2.0, 3.7), (1.0, 1.0), (-0.25, 0.125), (0, 2)]
    a, b = np.random.Generator(bit_generator(7)), np.random.Generator(bit_generator(7))
    expected = [a.uniform(lo, hi) for _ in range(500) for lo, hi in ranges]
    got = []
    for _ in range(500):
        draws = b.random(len(ranges)).tolist()
        got += [uniform(lo, hi, u) for (lo, hi), u in zip(ranges, draws, strict=True)]
    assert np.array_equal(np.array(got), np.array(expected))
    assert a.random() == b.random()


def test_attributes_are_the_two_uniform_draws():
    """draw_attributes: v_pref's draw first, then the radius's, as CrowdNav's order."""
    from socnav_mj.scenarios.base import draw_attributes

    cfg = env_config("SimpleCircle").scenario
    assert cfg.randomize_attributes
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(200):
        radius, v_pref = draw_attributes(a, cfg)
        assert v_pref == b.uniform(*cfg.human_v_pref_range)
        assert radius == b.uniform(*cfg.human_radius_range)


def _everywhere_free(point, radius):
    """Free like an open scene, but not ``always_free``: the samplers' Python loops."""
    return True


FURNITURE = [  # across the circle of radius 4, and inside the square
    Obstacle("wall", "box", (2.5, -3.0), (0.8, 0.1), 0.8),
    Obstacle("table", "box", (0.0, 0.5), (0.6, 0.4), -1.1),
    Obstacle("pillar", "cylinder", (4.0, 0.0), (0.3, 0.3)),
]


@pytest.mark.parametrize("crossing", ["circle", "square", "flow"])
@pytest.mark.parametrize("furnished", [False, True])
@pytest.mark.parametrize(
    "scenario",
    [
        {},
        {"randomize_attributes": False},
        {"n_humans": 12, "clearance": 0.3},  # crowded: many rejected tries
        {"n_humans": 1},
        {"n_humans": 80, "max_tries": 30},  # impossible: the same failure, same draws
    ],
)
def test_compiled_placement_is_the_python_loop(crossing, furnished, scenario):
    """Open scenes and scenes with obstacles place humans in one compiled call
    (socnav_mj.scenarios.placement); with any other ``free`` the samplers run their Python
    loops (here: open, or the same obstacle test behind a plain function). Both give the
    same scenario, or the same error, and leave the generator in the same state."""
    from socnav_mj.scenarios import circle, flow, square
    from socnav_mj.scenarios.placement import clearance_check

    base = {"circle": "SimpleCircle", "square": "DenseSquare", "flow": "Corridor"}[crossing]
    if crossing == "flow":  # end regions 4 x 6 m, so that 12 humans fit
        scenario = {"region_a": (-6, -2, -3, 3), "region_b": (2, 6, -3, 3), **scenario}
    cfg = env_config(base, {"scenario": scenario}).scenario
    sampler = {"circle": circle.sample, "square": square.sample, "flow": flow.sample}[crossing]
    compiled = clearance_check(FURNITURE if furnished else [], cfg.clearance)
    python = (lambda p, r: compiled(p, r)) if furnished else _everywhere_free
    outcomes, moved = set(), 0
    for seed in range(40):
        fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
        try:
            got = sampler(fast, cfg, compiled)
        except ScenarioError as exc:
            with pytest.raises(ScenarioError, match=re.escape(str(exc))):
                sampler(slow, cfg, python)
            outcomes.add("error")
        else:
            expected = sampler(slow, cfg, python)
            if furnished:
                kept = zip(got.human_starts, got.human_radii, strict=True)
                assert all(compiled(p, r) for p, r in kept)
                try:
                    open_starts = sampler(np.random.default_rng(seed), cfg).human_starts
                except ScenarioError:
                    open_starts = None
                moved += open_starts is None or not np.array_equal(open_starts, got.human_starts)
            for f in ("human_starts", "human_goals", "human_radii", "human_v_pref", "human_models"):
                np.testing.assert_array_equal(getattr(got, f), getattr(expected, f))
            outcomes.add("placed")
        assert fast.random() == slow.random()
    impossible = scenario.get("n_humans") == 80
    assert outcomes == {"error"} if impossible else "placed" in outcomes
    if furnished and not impossible:
        assert moved > 0  # the obstacles turned some tries away
