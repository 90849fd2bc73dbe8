"""The single env's cheap per-step paths give the same floats as the numpy forms they
replace (issue 17: a step may get cheaper, its results may not change)."""

import math

import numpy as np
import pytest

from socnav_mj import events
from socnav_mj.config import CrowdConfig, OrcaConfig
from socnav_mj.crowd import Crowd, CrowdSnapshot
from socnav_mj.crowd.orca import preferred_velocities, preferred_velocity_rows
from socnav_mj.env import SocNavEnv
from socnav_mj.presets import env_config
from socnav_mj.scenarios import sample
from socnav_mj.sim import _contact_events, _listed_contact_events
from socnav_mj.world.handles import NOT_AGENT


@pytest.mark.parametrize("unit", [True, False])
def test_preferred_velocity_rows_are_the_numpy_floats(unit):
    rng = np.random.default_rng(4)
    cfg = OrcaConfig(unit_pref_speed=unit)
    for _ in range(50):
        n = int(rng.integers(1, 12))
        pos = rng.uniform(-5, 5, (n, 2))
        goals = rng.uniform(-5, 5, (n, 2))
        near = rng.random(n) < 0.3  # some within the slowdown distance, one on its goal
        goals[near] = pos[near] + rng.uniform(-0.2, 0.2, (int(near.sum()), 2))
        goals[0] = pos[0]
        v_pref = rng.uniform(0.5, 1.5, n)
        rows = preferred_velocity_rows(pos, goals, v_pref.tolist(), cfg)
        np.testing.assert_array_equal(np.array(rows), preferred_velocities(pos, goals, v_pref, cfg))


@pytest.mark.parametrize("visible", [True, False])
@pytest.mark.parametrize("mix", ["orca", "diverse"])
def test_world_setpoints_are_the_snapshot_setpoints(visible, mix):
    rng = np.random.default_rng(1)
    cfg = env_config("DenseSquare", {"scenario": {"human_model": mix}})
    fast, slow = (Crowd(CrowdConfig(robot_visible=visible), 0.25) for _ in range(2))
    checked = 0
    for _ in range(6):
        scen = sample(rng, cfg.scenario)
        fast.start(scen)
        slow.start(scen)
        n = scen.n_humans
        pos = rng.uniform(-4, 4, (n + 3, 2))  # the world's rows: robot, humans, parked
        vel = rng.uniform(-1, 1, (n + 3, 2))
        snap = CrowdSnapshot(pos[1 : n + 1], vel[1 : n + 1], pos[0], vel[0])
        np.testing.assert_array_equal(fast.world_setpoints(pos, vel), slow.setpoints(snap))
        checked += 1
    assert checked == 6


def test_world_setpoints_refuse_non_finite_input():
    cfg = env_config("SimpleCircle")
    crowd = Crowd(CrowdConfig(), 0.25)
    crowd.start(sample(np.random.default_rng(0), cfg.scenario))
    pos = np.zeros((6, 2))
    pos[2, 0] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        crowd.world_setpoints(pos, np.zeros((6, 2)))


def test_listed_contact_events_are_the_array_ones():
    rng = np.random.default_rng(2)
    n_agents = 6
    # geoms: 0 floor/wall (not an agent), then each agent's collider and a visual geom
    owner = np.array([NOT_AGENT] + [a for a in range(n_agents) for _ in (0, 1)], dtype=np.int64)
    owner[2::2] = NOT_AGENT
    seen = {"robot_human": 0, "robot_obstacle": 0, "pairs": 0}
    for _ in range(300):
        samples = []
        for _s in range(int(rng.integers(1, 4))):
            k = int(rng.integers(1, 6))
            geoms = rng.integers(0, len(owner), (k, 2))
            dist = rng.uniform(-0.05, 0.08, k)
            samples.append((geoms, dist))
        one_world = np.zeros(len(owner), dtype=np.int64)
        arrays = [(g, d < 0) for g, d in samples]
        rh, ro, pairs = _contact_events(arrays, owner, one_world, n_agents, 1)
        listed = [(g.tolist(), d.tolist()) for g, d in samples]
        lrh, lro, lpairs = _listed_contact_events(listed, owner.tolist(), n_agents)
        assert (lrh, lro) == (bool(rh[0]), bool(ro[0]))
        np.testing.assert_array_equal(lpairs, pairs[0])
        assert lpairs.dtype == np.int64
        seen["robot_human"] += lrh
        seen["robot_obstacle"] += lro
        seen["pairs"] += len(lpairs) > 0
    assert all(v > 10 for v in seen.values()), seen


def test_min_surface_distance_by_hand():
    trace = np.zeros((3, 3, 2))  # start + 2 samples; robot, 2 humans
    trace[1:, 1] = [[3.0, 4.0], [0.6, 0.8]]  # human 1 at centre distances 5, 1
    trace[1:, 2] = [[0.0, 2.0], [0.0, 3.0]]  # human 2 at 2, 3
    got = events.min_surface_distance(trace, [0.3, 0.25, 0.4], 2)
    assert got == pytest.approx(min(1.0 - 0.25 - 0.3, 2.0 - 0.4 - 0.3))
    assert events.min_surface_distance(trace, [0.3], 0) == math.inf


def test_min_surface_distance_is_the_per_human_numpy_minimum():
    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(1, 21))
        trace = rng.uniform(-5, 5, (11, n + 2, 2))
        radii = rng.uniform(0.2, 0.4, n + 2)
        rel = trace[1:, 1 : n + 1, :] - trace[1:, :1, :]
        x, y = rel[..., 0], rel[..., 1]
        each = np.sqrt((x * x + y * y).min(axis=0)) - radii[1 : n + 1] - radii[0]
        assert events.min_surface_distance(trace, radii[: n + 1].tolist(), n) == each.min()


def test_heading_is_numpy_arctan2_of_the_command():
    env = SocNavEnv("SimpleCircle")
    env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(20):
        action = rng.uniform(-1, 1, 2)
        _, _, term, trunc, _ = env.step(action)
        v = env.robot_command
        assert env.theta == float(np.arctan2(v[1], v[0]))
        if term or trunc:
            env.reset(seed=6)


def test_orca_retuned_in_place_solves_as_a_fresh_solver():
    from socnav_mj.crowd.orca import OrcaSolver

    rng = np.random.default_rng(6)
    reused = OrcaSolver(OrcaConfig(), 0.25)
    retuned = 0
    for k in (6, 6, 6, 4, 4, 6):  # same population size (retuned), then others (re-added)
        radii, speeds = rng.uniform(0.25, 0.35, k), rng.uniform(0.5, 1.5, k)
        solved = rng.random(k) < 0.7
        retuned += k == reused.n_agents
        reused.configure(radii, speeds, solved=solved)
        fresh = OrcaSolver(OrcaConfig(), 0.25)
        fresh.configure(radii, speeds, solved=solved)
        pos, vel = rng.uniform(-2, 2, (k, 2)), rng.uniform(-1, 1, (k, 2))
        pref = rng.uniform(-1, 1, (k, 2))
        np.testing.assert_array_equal(reused.solve(pos, vel, pref), fresh.solve(pos, vel, pref))
    assert retuned == 3
