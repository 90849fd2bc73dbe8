import pytest

from socnav_mj.config import EnvConfig, PhysicsConfig, from_dict, merge, parse_overrides, to_dict
from socnav_mj.errors import ConfigError, UnknownEnvError
from socnav_mj.presets import ENVIRONMENTS, SUITES, env_config
from socnav_mj.types import Crossing, CrowdMix


def test_defaults_are_the_published_numbers():
    cfg = env_config("SimpleCircle")
    assert cfg.physics.control_dt == 0.25
    assert cfg.scenario.robot_radius == 0.3 and cfg.scenario.robot_v_pref == 1.0
    assert cfg.scenario.human_radius_range == (0.3, 0.5)
    assert cfg.scenario.human_v_pref_range == (0.5, 1.5)
    assert cfg.crowd.orca.neighbor_dist == 10 and cfg.crowd.orca.time_horizon == 5
    assert cfg.crowd.social_force.tau == 0.5 and cfg.crowd.social_force.sigma == 0.3
    assert cfg.reward.collision == -0.25 and cfg.reward.success == 1.0
    assert cfg.crowd.robot_visible is True


@pytest.mark.parametrize(
    "name,crossing,n,size,limit",
    [
        ("SimpleCircle", Crossing.CIRCLE, 5, 4.0, 25),
        ("SimpleSquare", Crossing.SQUARE, 10, 10.0, 25),
        ("LargeCircle", Crossing.CIRCLE, 12, 6.0, 35),
        ("LargeSquare", Crossing.SQUARE, 20, 14.0, 35),
        ("DenseCircle", Crossing.CIRCLE, 10, 4.0, 35),
        ("DenseSquare", Crossing.SQUARE, 20, 10.0, 35),
    ],
)
def test_six_environments_match_spec_table(name, crossing, n, size, limit):
    cfg = env_config(name)
    s = cfg.scenario
    assert s.crossing == crossing and s.n_humans == n and cfg.time_limit == limit
    assert (s.circle_radius if crossing == Crossing.CIRCLE else s.square_width) == size
    if crossing == Crossing.SQUARE:
        assert s.circle_radius == (6.0 if size == 14.0 else 4.0)


def test_round_trip_and_overrides():
    cfg = env_config(
        "DenseSquare",
        parse_overrides(["crowd.social_force.v0=2.1", "scenario.human_model=diverse"]),
    )
    assert cfg.crowd.social_force.v0 == 2.1
    assert cfg.scenario.human_model == CrowdMix.DIVERSE
    assert from_dict(EnvConfig, to_dict(cfg)) == cfg


def test_unknown_key_suggests_nearest():
    with pytest.raises(ConfigError, match="did you mean 'scenario.n_humans'"):
        merge(EnvConfig(), {"scenario": {"n_human": 3}})


def test_bad_values_are_one_line_errors():
    with pytest.raises(ConfigError, match="human_model='crowd' is not valid"):
        env_config("SimpleCircle", {"scenario": {"human_model": "crowd"}})
    with pytest.raises(ConfigError, match="must be an integer"):
        env_config("SimpleCircle", {"scenario": {"n_humans": "five"}})
    with pytest.raises(ConfigError, match="contact_distance must be >= 0"):
        env_config("SimpleCircle", parse_overrides(["crowd.social_force.contact_distance=-1"]))
    cfg = env_config("SimpleCircle", parse_overrides(["crowd.social_force.contact_distance=1"]))
    assert cfg.crowd.social_force.contact_distance == 1.0
    with pytest.raises(ConfigError, match=">= 0"):
        env_config("SimpleCircle", {"scenario": {"n_humans": -1}})
    with pytest.raises(ConfigError, match="must divide"):
        PhysicsConfig(timestep=0.03).validate()


def test_sparse_envs_are_the_large_ones_with_two_humans():
    from dataclasses import replace

    assert SUITES["sparse"] == [("SparseCircle", "diverse"), ("SparseSquare", "diverse")]
    for sparse, large in (("SparseCircle", "LargeCircle"), ("SparseSquare", "LargeSquare")):
        a, b = env_config(sparse), env_config(large)
        assert a.scenario.n_humans == 2 and b.scenario.n_humans > 10
        assert replace(a.scenario, n_humans=b.scenario.n_humans) == b.scenario
        assert a.time_limit == b.time_limit == 35.0


def test_unknown_env_suggests():
    with pytest.raises(UnknownEnvError, match="SimpleCircle"):
        env_config("SimpleCircel")
    assert set(ENVIRONMENTS) == {
        "SimpleCircle",
        "SimpleSquare",
        "LargeCircle",
        "LargeSquare",
        "DenseCircle",
        "DenseSquare",
        "FarCircle",
        "FarSquare",
        "SparseCircle",
        "SparseSquare",
        "Corridor",
        "Doorway",
        "Room",
    }
