from dataclasses import replace

import numpy as np
import pytest
import rvo2

from socnav_mj.config import CrowdConfig, OrcaConfig, SocialForceConfig
from socnav_mj.crowd import Crowd, CrowdSnapshot
from socnav_mj.crowd.orca import preferred_velocities
from socnav_mj.crowd.social_force import obstacle_forces, social_force_setpoints
from socnav_mj.presets import env_config
from socnav_mj.scenarios import sample
from socnav_mj.types import HumanModel, WallDistance


def random_snapshot(rng, n):
    pos = rng.uniform(-3, 3, size=(n, 2))
    vel = rng.uniform(-1, 1, size=(n, 2))
    return CrowdSnapshot(pos, vel, rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 2))


def crowdnav_orca(i, snap, crowd, cfg: OrcaConfig, dt, robot_visible=True):
    """CrowdNav's way: a fresh simulator for human i alone, others as plain agents."""
    sim = rvo2.PyRVOSimulator(
        dt, cfg.neighbor_dist, cfg.max_neighbors, cfg.time_horizon, cfg.time_horizon_obst, 0.3, 1.0
    )

    def add(p, v, r, s):
        sim.addAgent(
            tuple(p),
            cfg.neighbor_dist,
            cfg.max_neighbors,
            cfg.time_horizon,
            cfg.time_horizon_obst,
            r + cfg.radius_margin,
            s,
            tuple(v),
        )

    add(snap.human_pos[i], snap.human_vel[i], crowd.radii[i], crowd.v_pref[i])
    for j in range(crowd.n):
        if j != i:
            add(snap.human_pos[j], snap.human_vel[j], crowd.radii[j], 1.0)
    if robot_visible:
        add(snap.robot_pos, snap.robot_vel, crowd.robot_radius, 1.0)
    pref = preferred_velocities(
        snap.human_pos[i : i + 1], crowd.goals[i : i + 1], crowd.v_pref[i : i + 1], cfg
    )[0]
    sim.setAgentPrefVelocity(0, tuple(pref))
    for k in range(1, sim.getNumAgents()):
        sim.setAgentPrefVelocity(k, (0.0, 0.0))
    sim.doStep()
    return np.array(sim.getAgentVelocity(0))


@pytest.mark.parametrize("visible", [True, False])
def test_one_simulator_matches_crowdnav_per_human_simulators(visible):
    rng = np.random.default_rng(0)
    cfg = env_config("DenseSquare", {"scenario": {"human_model": "orca"}})
    crowd = Crowd(CrowdConfig(robot_visible=visible), 0.25)
    for _trial in range(5):
        scen = sample(rng, cfg.scenario)
        crowd.start(scen)
        snap = random_snapshot(rng, scen.n_humans)
        ours = crowd.setpoints(snap)
        ref = np.array(
            [
                crowdnav_orca(i, snap, crowd, OrcaConfig(), 0.25, visible)
                for i in range(scen.n_humans)
            ]
        )
        np.testing.assert_allclose(ours, ref, atol=1e-9)
        # solving again from the same snapshot gives the same answer (no hidden state)
        np.testing.assert_array_equal(crowd.setpoints(snap), ours)


def test_preferred_velocity_rules():
    cfg = OrcaConfig()
    pv = preferred_velocities(
        np.array([[0.0, 0.0], [0.0, 0.0]]),
        np.array([[3.0, 4.0], [0.3, 0.4]]),
        np.array([0.5, 1.2]),
        cfg,
    )
    np.testing.assert_allclose(pv, [[0.3, 0.4], [0.3, 0.4]])
    unit = preferred_velocities(
        np.zeros((1, 2)), np.array([[3.0, 4.0]]), np.array([0.5]), OrcaConfig(unit_pref_speed=True)
    )
    np.testing.assert_allclose(unit, [[0.6, 0.8]])


# --- Social Force: vectorized vs a slow per-agent reference with numerical gradients


def reference_social_force(targets, pos, vel, radii, goals, v_pref, reached, dt, cfg):
    out = []
    for i in targets:

        def unit_to_goal(k):
            g = goals[k] - pos[k]
            n = np.linalg.norm(g)
            return np.zeros(2) if reached[k] or n < 1e-9 else g / n

        e_i = unit_to_goal(i)
        force = (v_pref[i] * e_i - vel[i]) / cfg.tau
        for j in range(len(pos)):
            if j == i:
                continue
            e_j = unit_to_goal(j)
            step = cfg.delta * np.linalg.norm(vel[j]) * e_j

            def potential(d, step=step, j=j):
                b = 0.5 * np.sqrt(
                    (np.linalg.norm(d) + np.linalg.norm(d - step)) ** 2 - np.dot(step, step)
                )
                v0 = v_pref[j] if cfg.v0 is None else cfg.v0
                return v0 * np.exp(-b / cfg.sigma)

            r = pos[i] - pos[j]
            dist = np.linalg.norm(r)
            contact = radii[i] + radii[j] if cfg.contact_distance is None else cfg.contact_distance
            d = max(cfg.epsilon, dist - contact) * r / dist
            h = 1e-7
            grad = np.array(
                [(potential(d + h * ax) - potential(d - h * ax)) / (2 * h) for ax in np.eye(2)]
            )
            f = -grad
            seen = np.dot(e_i, -f) > np.linalg.norm(f) * np.cos(np.radians(cfg.fov_degrees / 2))
            force = force + (1.0 if seen else cfg.out_of_view_factor) * f
        v = vel[i] + dt * force
        s = np.linalg.norm(v)
        out.append(v * min(1.0, v_pref[i] / s))
    return np.array(out)


@pytest.mark.parametrize(("v0", "contact_distance"), [(None, None), (2.1, None), (None, 1.0)])
def test_vectorized_social_force_matches_slow_reference(v0, contact_distance):
    rng = np.random.default_rng(1)
    cfg = SocialForceConfig(v0=v0, contact_distance=contact_distance)
    floor = contact_distance or 0.0
    for _ in range(10):
        k = 12
        radii = rng.uniform(0.3, 0.5, k)
        # non-overlapping placements (a finite difference is meaningless at the eps clamp)
        pos = np.zeros((k, 2))
        for i in range(k):
            while True:
                pos[i] = rng.uniform(-4, 4, 2)
                gaps = np.maximum(radii[:i] + radii[i], floor) + 0.05
                if np.all(np.hypot(*(pos[:i] - pos[i]).T) > gaps):
                    break
        vel = rng.uniform(-1, 1, (k, 2))
        goals = rng.uniform(-5, 5, (k, 2))
        v_pref = rng.uniform(0.5, 1.5, k)
        reached = rng.random(k) < 0.2
        targets = np.flatnonzero(rng.random(k) < 0.6)
        ours = social_force_setpoints(targets, pos, vel, radii, goals, v_pref, reached, 0.25, cfg)
        ref = reference_social_force(targets, pos, vel, radii, goals, v_pref, reached, 0.25, cfg)
        np.testing.assert_allclose(ours, ref, atol=2e-5)


def test_social_force_pushes_apart_and_looks_ahead():
    cfg = SocialForceConfig()
    # two agents walking at each other slow down / deflect; one ahead matters more than behind
    pos = np.array([[0.0, 0.0], [1.5, 0.0], [-1.5, 0.0]])
    vel = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    goals = np.array([[10.0, 0.0], [1.5, 0.0], [-1.5, 0.0]])
    v_pref = np.ones(3)
    reached = np.array([False, True, True])
    both = social_force_setpoints(
        np.array([0]), pos, vel, np.full(3, 0.3), goals, v_pref, reached, 0.25, cfg
    )[0]
    free = social_force_setpoints(
        np.array([0]),
        pos[:1],
        vel[:1],
        np.full(1, 0.3),
        goals[:1],
        v_pref[:1],
        reached[:1],
        0.25,
        cfg,
    )[0]
    assert both[0] < free[0]  # net push backwards: the one ahead (weight 1) beats behind (0.5)


def test_wall_repulsion_points_away_and_decays():
    cfg = SocialForceConfig()
    pos = np.array([[0.0, 0.5], [0.0, 1.0]])
    nearest = np.array([[[0.0, 0.0]], [[0.0, 0.0]]])
    f = obstacle_forces(pos, np.full(2, 0.3), nearest, cfg)
    assert f[0, 1] > f[1, 1] > 0 and np.allclose(f[:, 0], 0)
    # Helbing-Molnar: the distance from the agent's centre, 0.5 m
    np.testing.assert_allclose(f[:, 1], 10 / 0.2 * np.exp(-np.array([0.5, 1.0]) / 0.2))
    surface = replace(cfg, wall_distance=WallDistance.SURFACE)  # from its surface, 0.2 m
    g = obstacle_forces(pos, np.full(2, 0.3), nearest, surface)
    np.testing.assert_allclose(g[:, 1], 10 / 0.2 * np.exp(-np.array([0.2, 0.7]) / 0.2))


def test_crowd_mixes_models_and_parks_arrivals():
    rng = np.random.default_rng(3)
    cfg = env_config("DenseSquare", {"scenario": {"human_model": "diverse"}})
    scen = sample(rng, cfg.scenario)
    crowd = Crowd(cfg.crowd, 0.25)
    crowd.start(scen)
    snap = random_snapshot(rng, scen.n_humans)
    before = (snap.human_pos.copy(), snap.human_vel.copy())
    sp = crowd.setpoints(snap)
    np.testing.assert_array_equal(snap.human_pos, before[0])  # inputs untouched
    np.testing.assert_array_equal(snap.human_vel, before[1])
    sf = scen.human_models == HumanModel.SOCIAL_FORCE
    assert sf.any() and (~sf).any()
    assert np.all(np.hypot(*sp.T) <= scen.human_v_pref + 1e-5)  # rvo2 works in float32
    # a human at its goal stands still from then on, even if it drifts off again
    pos = snap.human_pos.copy()
    pos[0] = scen.human_goals[0]
    crowd.mark_arrivals(pos)
    pos[0] += 1.0
    crowd.mark_arrivals(pos)
    out = crowd.setpoints(CrowdSnapshot(pos, snap.human_vel, snap.robot_pos, snap.robot_vel))
    np.testing.assert_array_equal(out[0], 0.0)
    assert crowd.standing()[0] and crowd.standing().sum() >= 1


def test_overlapping_agents_get_a_finite_strong_push_apart():
    cfg = SocialForceConfig()
    pos = np.array([[0.0, 0.0], [0.5, 0.0]])  # radii sum 0.6: overlapping
    vel = np.zeros((2, 2))
    sp = social_force_setpoints(
        np.array([0, 1]),
        pos,
        vel,
        np.full(2, 0.3),
        pos.copy(),
        np.ones(2),
        np.ones(2, dtype=bool),
        0.25,
        cfg,
    )
    assert np.all(np.isfinite(sp))
    assert sp[0, 0] < 0 < sp[1, 0]  # pushed apart
    # at the eps clamp b ~ 0 and |grad b| = 1 (standing source): |f| = V0 / sigma, v = dt |f|
    np.testing.assert_allclose(np.hypot(*sp.T), 0.25 * 1.0 / 0.3, rtol=1e-4)


def test_make_builds_rvo2_optimized():
    """``make`` compiles RVO2 as Release (the sdist alone gives -O0: 4-7x slower solves,
    the same floats, bench/bench_rvo2_build.py); a venv that make did not set up (no
    .installed stamp) may hold either build."""
    import shutil
    import sys
    from pathlib import Path

    from socnav_mj.crowd.orca import rvo2_build

    assert rvo2_build("/nonexistent/rvo2.so") == "unknown"
    if shutil.which("readelf") is None:
        pytest.skip("binutils' readelf is needed to tell the builds apart")
    assert rvo2_build() in ("optimized", "-O0")
    if not (Path(sys.prefix) / ".installed").exists():
        pytest.skip("not a venv made by make")
    assert rvo2_build() == "optimized", "rebuild: rm .venv/.installed && make .venv/.installed"
