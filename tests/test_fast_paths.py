"""The single env's cheap per-step paths, compiled kernels (socnav_mj.jit) among them, give
the same floats as the numpy forms they replace (issue 17: a step may get cheaper, its
results may not change)."""

import copy
import math
import subprocess
import sys

import numpy as np
import pytest

from socnav_mj import events
from socnav_mj.config import CrowdConfig, OrcaConfig, SocialForceConfig
from socnav_mj.crowd import Crowd, CrowdSnapshot
from socnav_mj.crowd.crowd import mark_arrivals, mark_world_arrivals
from socnav_mj.crowd.orca import orca_rows, preferred_velocities
from socnav_mj.crowd.social_force import obstacle_forces, social_force_setpoints, worlds_setpoints
from socnav_mj.env import SocNavEnv
from socnav_mj.observation import agent_entries
from socnav_mj.presets import env_config
from socnav_mj.scenarios import sample
from socnav_mj.scenarios.base import too_close
from socnav_mj.sim import _contact_events, _listed_contact_events
from socnav_mj.world.handles import NOT_AGENT


@pytest.mark.parametrize("visible", [True, False])
@pytest.mark.parametrize("unit", [True, False])
def test_orca_rows_are_the_numpy_floats(unit, visible):
    rng = np.random.default_rng(4)
    cfg = OrcaConfig(unit_pref_speed=unit)
    for _ in range(50):
        n = int(rng.integers(1, 12))
        pos = rng.uniform(-5, 5, (n + 2, 2))  # the world's rows: robot, humans, one parked
        vel = rng.uniform(-1, 1, (n + 2, 2))
        goals = rng.uniform(-5, 5, (n, 2))
        near = rng.random(n) < 0.3  # some within the slowdown distance, one on its goal
        goals[near] = pos[1 : n + 1][near] + rng.uniform(-0.2, 0.2, (int(near.sum()), 2))
        goals[0] = pos[1]
        v_pref = rng.uniform(0.5, 1.5, n)
        speeds = np.ones(n) if unit else v_pref
        seen = np.arange(1, n + 1 + visible) % (n + 1)  # the single env's: humans, robot
        rows, finite = orca_rows(pos, vel, seen, np.arange(n), goals, speeds, cfg.slowdown_distance)
        humans = pos[1 : n + 1]
        expected = np.hstack(
            [humans, vel[1 : n + 1], preferred_velocities(humans, goals, v_pref, cfg)]
        )
        if visible:  # the robot last, its velocity as its preference
            expected = np.vstack([expected, np.concatenate([pos[0], vel[0], vel[0]])])
        np.testing.assert_array_equal(rows, expected)
        assert finite


@pytest.mark.parametrize("unit", [True, False])
def test_orca_rows_are_the_batch_numpy_floats(unit):
    """The crowd batch's call against the numpy it replaced: gathered rows, current
    velocities as preferences, the ORCA agents' preferred velocities."""
    rng = np.random.default_rng(6)
    cfg = OrcaConfig(unit_pref_speed=unit)
    for _ in range(50):
        m = int(rng.integers(2, 60))
        pos, vel = rng.uniform(-5, 5, (m, 2)), rng.uniform(-1, 1, (m, 2))
        rows = rng.choice(m, int(rng.integers(1, m + 1)), replace=False)
        orca = np.sort(rng.choice(len(rows), int(rng.integers(0, len(rows) + 1)), replace=False))
        goals = rng.uniform(-5, 5, (len(orca), 2))
        near = rng.random(len(orca)) < 0.3  # some within the slowdown distance
        goals[near] = pos[rows[orca[near]]] + rng.uniform(-0.2, 0.2, (int(near.sum()), 2))
        v_pref = rng.uniform(0.5, 1.5, len(orca))
        speeds = np.ones(len(orca)) if unit else v_pref
        got, finite = orca_rows(pos, vel, rows, orca, goals, speeds, cfg.slowdown_distance)
        p, v = pos[rows], vel[rows]
        pref = v.copy()
        pref[orca] = preferred_velocities(p[orca], goals, v_pref, cfg)
        np.testing.assert_array_equal(got, np.hstack([p, v, pref]))
        assert finite
        bad = vel.copy()
        bad[rows[-1], 0] = np.nan
        assert not orca_rows(pos, bad, rows, orca, goals, speeds, 1.0)[1]


def test_world_arrivals_are_the_batch_numpy_ones():
    rng = np.random.default_rng(12)
    marked = 0
    for _ in range(40):
        b, n = int(rng.integers(1, 9)), int(rng.integers(1, 21))
        goals = rng.uniform(-5, 5, (b, n, 2))
        pos = goals + rng.uniform(-0.6, 0.6, (b, n, 2))  # many near their goals
        radii = rng.uniform(0.2, 0.4, (b, n))
        present, worlds = rng.random((b, n)) < 0.8, rng.random(b) < 0.7
        before = rng.random((b, n)) < 0.1
        d = np.hypot(*np.moveaxis(pos - goals, -1, 0))
        expected = before | ((d < radii) & present & worlds[:, None])
        reached = before.copy()
        mark_world_arrivals(pos, goals, radii, present, worlds, reached)
        np.testing.assert_array_equal(reached, expected)
        marked += int((expected & ~before).sum())
    assert marked > 50


def test_orca_rows_flag_non_finite_values():
    pos, vel, goals = np.zeros((3, 2)), np.zeros((3, 2)), np.ones((2, 2))
    seen, humans = np.array([1, 2, 0]), np.arange(2)
    for array, row in ((pos, 2), (vel, 0), (goals, 1)):
        bad = array.copy()
        bad[row, 1] = np.inf if array is vel else np.nan
        pv_goals = [bad if a is array else a for a in (pos, vel, goals)]
        assert not orca_rows(*pv_goals[:2], seen, humans, pv_goals[2], np.ones(2), 1.0)[1]
    assert orca_rows(pos, vel, seen, humans, goals, np.ones(2), 1.0)[1]


def test_mark_arrivals_is_the_numpy_comparison():
    rng = np.random.default_rng(8)
    arrived = 0
    for _ in range(200):
        n = int(rng.integers(1, 21))
        pos, goals = rng.uniform(-1, 1, (n, 2)), rng.uniform(-1, 1, (n, 2))
        radii = rng.uniform(0.2, 0.6, n)
        before = rng.random(n) < 0.2  # arrivals are sticky
        reached = before.copy()
        mark_arrivals(pos, goals, radii, reached)
        gap = pos - goals
        np.testing.assert_array_equal(reached, before | (np.hypot(gap[:, 0], gap[:, 1]) < radii))
        arrived += int((reached & ~before).sum())
    assert arrived > 50


def test_too_close_is_the_numpy_comparison():
    rng = np.random.default_rng(9)
    verdicts = {True: 0, False: 0}
    for _ in range(500):
        k = int(rng.integers(0, 12))
        point, others = rng.uniform(-4, 4, 2), rng.uniform(-4, 4, (k, 2))
        min_dist = rng.uniform(0.3, 2.0, k)
        d = others - point
        expected = bool((np.hypot(d[:, 0], d[:, 1]) < min_dist).any())
        assert too_close(point, others, min_dist) is expected
        verdicts[expected] += 1
    assert min(verdicts.values()) > 100


@pytest.mark.parametrize("scene", ["Room", "Corridor", "Doorway", "mixed"])
def test_clearance_check_is_the_obstacle_sets_distance(scene):
    """The samplers' compiled clearance test (scenarios.placement._min_distance) gives
    ObstacleSet.distances' floats bit for bit, on points inside, on and around walls,
    rotated boxes and cylinders, and so the same verdicts."""
    from socnav_mj.env_setup import resolve_env
    from socnav_mj.obstacles import Obstacle, ObstacleSet
    from socnav_mj.scenarios.placement import _min_distance, clearance_check

    if scene == "mixed":
        obstacles = [
            Obstacle("wall", "box", (1.0, -2.0), (2.0, 0.1), 0.3),
            Obstacle("table", "box", (-3.0, 1.0), (0.6, 0.4), -1.1),
            Obstacle("pillar", "cylinder", (2.0, 2.0), (0.5, 0.5)),
        ]
    else:
        obstacles = resolve_env(scene)[1].obstacles()
    group = ObstacleSet(obstacles)
    rng = np.random.default_rng(4)
    points = rng.uniform(-7, 7, (2000, 2))
    points[:10] = [o.center for o in obstacles[:10]] + [[0.0, 0.0]] * max(0, 10 - len(obstacles))
    expected = group.distances(points)
    parts = group.kernel_arrays()
    got = np.array([_min_distance(x, y, *parts) for x, y in points.tolist()])
    assert got.tobytes() == expected.tobytes()
    free = clearance_check(obstacles, 0.2)
    verdicts = [free(p, 0.3) for p in points]
    assert verdicts == (expected > 0.3 + 0.2).tolist()
    assert 100 < sum(verdicts) < len(points) - 100  # both verdicts seen


def test_agent_entries_are_numpys_float32_assignment():
    rng = np.random.default_rng(10)
    for n, n_max in ((0, 5), (3, 5), (5, 5), (7, 20)):
        robot_pos, robot_vel, goal = (rng.normal(size=2) * 3 for _ in range(3))
        human_pos, human_vel = rng.normal(size=(n, 2)) * 3, rng.normal(size=(n, 2))
        radii = rng.uniform(0.2, 0.4, n)
        theta, radius, v_pref = float(rng.normal()), float(rng.uniform(0.2, 0.4)), 1.1
        robot, humans, mask = agent_entries(
            robot_pos, robot_vel, radius, goal, v_pref, theta, human_pos, human_vel, radii, n_max
        )
        expected = np.array([*robot_pos, *robot_vel, radius, *goal, v_pref, theta], np.float32)
        np.testing.assert_array_equal(robot, expected)
        table = np.zeros((n_max, 5), np.float32)
        table[:n, 0:2], table[:n, 2:4], table[:n, 4] = human_pos, human_vel, radii
        np.testing.assert_array_equal(humans, table)
        np.testing.assert_array_equal(mask, np.arange(n_max) < n)
        assert robot.dtype == humans.dtype == mask.dtype == np.float32


def test_import_leaves_numba_for_the_first_kernel_call():
    """``import socnav_mj`` (and the CLIs' argument checks) must not pay numba's import."""
    code = (
        "import sys, socnav_mj, socnav_mj.env, socnav_mj.cli.eval; "
        "assert 'numba' not in sys.modules, 'numba imported at import time'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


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


@pytest.mark.parametrize("visible", [True, False])
def test_mixed_crowds_orca_humans_are_the_numpy_forms(visible):
    """In a diverse crowd the ORCA humans' setpoints come from orca_rows' compiled rows;
    the numpy form (every agent seen prefers its velocity, ORCA humans their goal's
    direction: preferred_velocities; one solve) gives the same floats."""
    rng = np.random.default_rng(3)
    cfg = env_config("DenseSquare", {"scenario": {"human_model": "diverse"}})
    crowd = Crowd(CrowdConfig(robot_visible=visible), 0.25)
    checked = 0
    for _ in range(8):
        scen = sample(rng, cfg.scenario)
        crowd.start(scen)
        n, i = scen.n_humans, crowd.orca_idx
        assert 0 < len(i) < n
        pos, vel = rng.uniform(-4, 4, (n + 1, 2)), rng.uniform(-1, 1, (n + 1, 2))
        seen = np.arange(1, n + 1 + visible) % (n + 1)  # the humans, then the robot
        pref = vel[seen].copy()
        pref[i] = preferred_velocities(
            pos[seen][i], crowd.goals[i], crowd.v_pref[i], cfg.crowd.orca
        )
        expected = crowd.orca.solve(pos[seen], vel[seen], pref)[i]
        got = crowd.world_setpoints(pos, vel)[i]
        stand = crowd.reached[i]
        assert got[~stand].tobytes() == expected[~stand].tobytes()
        checked += 1
    assert checked == 8


@pytest.mark.parametrize("mix", ["orca", "diverse"])
def test_world_setpoints_refuse_non_finite_input(mix):
    cfg = env_config("DenseSquare", {"scenario": {"human_model": mix}})
    crowd = Crowd(CrowdConfig(), 0.25)
    scen = sample(np.random.default_rng(0), cfg.scenario)
    crowd.start(scen)
    pos = np.zeros((scen.n_humans + 1, 2))
    pos[1 + int(crowd.orca_idx[0]), 0] = np.nan  # an ORCA human
    with pytest.raises(ValueError, match="NaN or inf"):
        crowd.world_setpoints(pos, np.zeros_like(pos))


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
        geoms, touching = (
            np.concatenate([g for g, _ in samples]),
            np.concatenate([d < 0 for _, d in samples]),
        )
        rh, ro, pairs = _contact_events(geoms, touching, owner, one_world, n_agents, 1)
        listed = [(g.tolist(), d.tolist()) for g, d in samples]
        lrh, lro, lpairs = _listed_contact_events(listed, owner.tolist(), n_agents)
        assert (lrh, lro) == (bool(rh[0]), bool(ro[0]))
        np.testing.assert_array_equal(lpairs, pairs[0])
        assert lpairs.dtype == np.int64
        seen["robot_human"] += lrh
        seen["robot_obstacle"] += lro
        seen["pairs"] += len(lpairs) > 0
    assert all(v > 10 for v in seen.values()), seen


def test_contact_events_of_many_worlds_are_each_worlds_own():
    """The vector env's classification splits flags and pairs by world: each world's are
    what its contacts alone give (``_listed_contact_events``)."""
    rng = np.random.default_rng(5)
    n_agents, n_worlds = 5, 4
    per_world = np.array([NOT_AGENT] + list(range(n_agents)), dtype=np.int64)
    owner = np.tile(per_world, n_worlds)  # world k's geoms: its wall, then its agents
    world_of = np.repeat(np.arange(n_worlds), len(per_world))
    world_of[owner == NOT_AGENT] = -1
    seen = {"robot_human": 0, "robot_obstacle": 0, "pairs": 0}
    for _ in range(200):
        samples = []
        for _s in range(int(rng.integers(1, 4))):
            k = int(rng.integers(1, 9))
            worlds = rng.integers(0, n_worlds, k)  # a contact stays within one world
            local = rng.integers(0, len(per_world), (k, 2))
            local[local[:, 0] == 0, 1] = rng.integers(1, len(per_world))  # an agent in each
            samples.append((local + worlds[:, None] * len(per_world), rng.uniform(-0.05, 0.08, k)))
        geoms = np.concatenate([g.astype(np.int32) for g, _ in samples])
        touching = np.concatenate([d < 0 for _, d in samples])
        rh, ro, pairs = _contact_events(geoms, touching, owner, world_of, n_agents, n_worlds)
        for w in range(n_worlds):
            listed = []
            for g, d in samples:
                mine = world_of[g].max(axis=1) == w
                listed.append((g[mine].tolist(), d[mine].tolist()))
            lrh, lro, lpairs = _listed_contact_events(listed, owner.tolist(), n_agents)
            assert (lrh, lro) == (bool(rh[w]), bool(ro[w]))
            np.testing.assert_array_equal(pairs[w], lpairs)
            seen["robot_human"] += lrh
            seen["robot_obstacle"] += lro
            seen["pairs"] += len(lpairs) > 0
    assert all(v > 10 for v in seen.values()), seen


def test_min_surface_distance_by_hand():
    trace = np.zeros((3, 3, 2))  # start + 2 samples; robot, 2 humans
    trace[1:, 1] = [[3.0, 4.0], [0.6, 0.8]]  # human 1 at centre distances 5, 1
    trace[1:, 2] = [[0.0, 2.0], [0.0, 3.0]]  # human 2 at 2, 3
    got = events.min_surface_distance(trace, np.array([0.3, 0.25, 0.4]), 2)
    assert got == pytest.approx(min(1.0 - 0.25 - 0.3, 2.0 - 0.4 - 0.3))
    assert events.min_surface_distance(trace, np.array([0.3]), 0) == math.inf


def test_min_surface_distance_is_the_per_human_numpy_minimum():
    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(1, 21))
        trace = rng.uniform(-5, 5, (11, n + 2, 2))
        radii = rng.uniform(0.2, 0.4, n + 2)
        rel = trace[1:, 1 : n + 1, :] - trace[1:, :1, :]
        x, y = rel[..., 0], rel[..., 1]
        each = np.sqrt((x * x + y * y).min(axis=0)) - radii[1 : n + 1] - radii[0]
        assert events.min_surface_distance(trace, radii, n) == each.min()


def test_batch_min_surface_distances_are_the_numpy_form():
    """The vector env's kernel against the numpy it replaced, worlds with random present
    humans (some none), and against the single env's kernel where they are a prefix."""
    rng = np.random.default_rng(8)
    worlds_seen = 0
    for _ in range(30):
        b, a = int(rng.integers(1, 9)), int(rng.integers(1, 22))
        trace = rng.uniform(-5, 5, (11, b, a, 2))
        radii = rng.uniform(0.2, 0.4, (b, a))
        active = rng.random((b, a)) < 0.7
        rel = trace[1:, :, 1:, :] - trace[1:, :, :1, :]
        x, y = rel[..., 0], rel[..., 1]
        gaps = np.sqrt((x * x + y * y).min(axis=0)) - radii[:, 1:] - radii[:, :1]
        ref = np.where(active[:, 1:], gaps, np.inf).min(axis=1, initial=np.inf)
        got = events.batch_min_surface_distances(trace, radii, active)
        np.testing.assert_array_equal(got, ref)
        worlds_seen += int(np.isinf(ref).sum() < b)
        n = int(rng.integers(0, a))
        prefix = np.zeros((b, a), dtype=bool)
        prefix[:, : n + 1] = True
        got = events.batch_min_surface_distances(trace, radii, prefix)
        for k in range(b):
            assert got[k] == events.min_surface_distance(trace[:, k], radii[k], n)
    assert worlds_seen > 20


def test_heading_is_libm_atan2_of_the_command():
    """The holonomic robot faces its command: libm's atan2 (math.atan2), which numpy's
    float64 arctan2 equals except on AVX-512 CPUs (numpy's own SIMD loop, 1 ulp off at
    times): this machine-independent choice is what both envs compute."""
    env = SocNavEnv("SimpleCircle")
    env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(20):
        action = rng.uniform(-1, 1, 2)
        _, _, term, trunc, _ = env.step(action)
        v = env.robot_command
        assert env.theta == math.atan2(v[1], v[0])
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


def _libm_exp(x: np.ndarray) -> np.ndarray:
    """numpy's exp as it runs without AVX-512: the C library's, value by value (numpy's
    AVX-512F float64 loop may round differently; the kernel calls the C library's)."""
    return np.array([math.exp(v) for v in x.ravel().tolist()]).reshape(x.shape)


def _numpy_social_force(targets, pos, vel, radii, goals, v_pref, reached, dt, cfg, walls):
    """The numpy form the kernel replaced (socnav_mj.crowd.social_force before issue 17's
    kernels), one world: the reference whose floats the kernel keeps."""
    to_goal = goals - pos
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    ok = (dist > 1e-9) & ~reached
    e = np.zeros_like(to_goal)
    e[ok] = to_goal[ok] / dist[ok, None]
    speeds = np.hypot(vel[:, 0], vel[:, 1])
    steps = (cfg.delta * speeds)[:, None] * e
    steps_sq = np.einsum("...k,...k->...", steps, steps)
    strengths = v_pref if cfg.v0 is None else np.full(len(pos), cfg.v0)
    rows = np.arange(len(targets))
    r = pos[targets][:, None, :] - pos[None]
    dist = np.sqrt(np.einsum("ijk,ijk->ij", r, r))
    dist[rows, targets] = 1.0
    u = r / dist[..., None]
    if cfg.contact_distance is None:
        contact = radii[targets][:, None] + radii[None]
    else:
        contact = cfg.contact_distance
    gap = np.maximum(cfg.epsilon, dist - contact)
    d = gap[..., None] * u
    dy = d - steps[None]
    bb = np.sqrt(np.einsum("ijk,ijk->ij", dy, dy))
    b = 0.5 * np.sqrt(np.maximum((gap + bb) ** 2 - steps_sq[None], 1e-18))
    potential = strengths[None] * _libm_exp(-b / cfg.sigma)
    grad_b = ((gap + bb) / (4.0 * b))[..., None] * (
        d / gap[..., None] + dy / np.maximum(bb, 1e-12)[..., None]
    )
    f = (potential / cfg.sigma)[..., None] * grad_b
    f[rows, targets] = 0.0
    et = e[targets]
    cosphi = np.cos(np.radians(cfg.fov_degrees) / 2.0)
    ahead = np.einsum("ik,ijk->ij", et, -f)
    norm = np.sqrt(np.einsum("ijk,ijk->ij", f, f))
    w = np.where(ahead > norm * cosphi, 1.0, cfg.out_of_view_factor)
    force = (v_pref[targets][:, None] * et - vel[targets]) / cfg.tau + np.einsum("ij,ijk->ik", w, f)
    if walls is not None:
        force += walls
    v_new = vel[targets] + dt * force
    speed = np.hypot(v_new[:, 0], v_new[:, 1])
    return v_new * np.minimum(1.0, v_pref[targets] / np.maximum(speed, 1e-12))[:, None]


@pytest.mark.parametrize(
    ("v0", "contact_distance", "with_walls"),
    [(None, None, False), (2.1, None, False), (None, 1.0, False), (None, None, True)],
)
def test_social_force_kernel_is_the_numpy_form(v0, contact_distance, with_walls):
    rng = np.random.default_rng(11)
    cfg = SocialForceConfig(v0=v0, contact_distance=contact_distance)
    checked = 0
    for _ in range(150):
        k = int(rng.integers(1, 22))
        pos = rng.uniform(-3, 3, (k, 2))
        if k > 2:  # two agents overlapping: the gap clamps to epsilon
            pos[1] = pos[0] + rng.uniform(-0.1, 0.1, 2)
        vel = rng.uniform(-1.5, 1.5, (k, 2))
        vel[rng.random(k) < 0.2] = 0.0  # standing sources: zero steps
        radii, v_pref = rng.uniform(0.2, 0.4, k), rng.uniform(0.5, 1.5, k)
        goals = rng.uniform(-4, 4, (k, 2))
        goals[0] = pos[0]  # one at its goal: no direction
        reached = rng.random(k) < 0.2
        targets = np.flatnonzero(rng.random(k) < 0.6)
        nearest = rng.uniform(-4, 4, (len(targets), 3, 2)) if with_walls else None
        walls = obstacle_forces(pos[targets], radii[targets], nearest, cfg) if with_walls else None
        got = social_force_setpoints(
            targets, pos, vel, radii, goals, v_pref, reached, 0.25, cfg, obstacle_nearest=nearest
        )
        want = _numpy_social_force(
            targets, pos, vel, radii, goals, v_pref, reached, 0.25, cfg, walls
        )
        np.testing.assert_array_equal(got, want)
        checked += len(targets)
    assert checked > 500


def test_worlds_setpoints_are_each_worlds_own():
    """The vector env's one call over many worlds: each world feels only its own agents."""
    rng = np.random.default_rng(12)
    cfg = SocialForceConfig()
    worlds = []
    for _ in range(7):
        k = int(rng.integers(1, 9))
        worlds.append(
            (
                np.flatnonzero(rng.random(k) < 0.7),
                rng.uniform(-3, 3, (k, 2)),  # every world over the same area
                rng.uniform(-1, 1, (k, 2)),
                rng.uniform(0.2, 0.4, k),
                rng.uniform(-4, 4, (k, 2)),
                rng.uniform(0.5, 1.5, k),
                rng.random(k) < 0.2,
            )
        )
    each = [social_force_setpoints(*w[:7], 0.25, cfg) for w in worlds]
    agent_start = np.cumsum([0] + [len(w[1]) for w in worlds])
    target_start = np.cumsum([0] + [len(w[0]) for w in worlds])
    cat = [np.concatenate([w[i] for w in worlds]) for i in range(7)]
    together = worlds_setpoints(agent_start, target_start, *cat, 0.25, cfg)
    assert len(together) == sum(len(x) for x in each) > 10
    np.testing.assert_array_equal(together, np.concatenate(each))


def test_kernel_compiles_in_memory_without_a_cache_directory(monkeypatch):
    """numba refuses ``cache=True`` when no directory is writable (a read-only install and
    home): the kernel then compiles without a cache instead of failing."""
    import numba

    from socnav_mj.jit import kernel

    real = numba.njit

    def refusing(*args, **kwargs):
        if kwargs.get("cache"):
            raise RuntimeError("cannot cache function: no locator available")
        return real(*args, **kwargs)

    monkeypatch.setattr(numba, "njit", refusing)

    @kernel
    def twice(x):
        return 2.0 * x

    assert twice(1.5) == 3.0


@pytest.mark.parametrize("bind", [True, False])
def test_contact_buffer_gathers_what_the_contact_wrapper_holds(bind, monkeypatch):
    """sim.ContactBuffer reads MjData's contacts through views bound once over the arena
    (or, unbound, through the wrapper): every sample's geoms and touching flags, in order,
    are those ``_contacts`` copies, over steps with 0 to many contacts."""
    import mujoco

    from socnav_mj.sim import ContactBuffer, _contacts
    from socnav_mj.world.builder import build_vector_world

    if not bind:
        monkeypatch.setattr(ContactBuffer, "_bind", lambda self: None)
    cfg = env_config("DenseSquare")
    world = build_vector_world(3, cfg.capacity, cfg.physics)
    rng = np.random.default_rng(3)
    for k in range(3):
        scenario = sample(rng, cfg.scenario)
        world.state.reset_world(k, *scenario.agent_layout(world.handles[k].n_agents))
    buffer = ContactBuffer(world.data)
    buffer.geoms, buffer.touching = buffer.geoms[:4], buffer.touching[:4]  # make it grow
    sizes, touched = [], 0
    for _ in range(60):
        world.state.set_setpoints(rng.normal(0.0, 1.5, world.state.ctrl.shape))
        buffer.clear()
        expected_geoms, expected_touching = [], []
        for _sample in range(4):
            mujoco.mj_step(world.model, world.data, 1)
            if world.data.ncon:
                buffer.add(world.data.ncon)
                g, t = _contacts(world.data)
                expected_geoms.append(g)
                expected_touching.append(t)
        sizes.append(buffer.count)
        touched += int(buffer.touching[: buffer.count].sum())
        if expected_geoms:
            np.testing.assert_array_equal(
                buffer.geoms[: buffer.count], np.concatenate(expected_geoms)
            )
            np.testing.assert_array_equal(
                buffer.touching[: buffer.count], np.concatenate(expected_touching)
            )
        else:
            assert buffer.count == 0
    assert min(sizes) == 0 and max(sizes) > 4 and sum(sizes) > 50, sizes
    assert 0 < touched < sum(sizes)  # touching and margin-only contacts both seen
    assert (buffer._views is not None) == bind
    twin = copy.deepcopy(buffer)  # a copy's views would read the original's arena
    assert twin._views is None and twin._unbound and twin._data is not buffer._data


def _numpy_set_radii(model, handles, radii):
    """The numpy form that socnav_mj.world.state.set_radii compiled (its reference)."""
    cap, vis, shell = handles.collider_geoms, handles.visual_geoms, handles.shell_geoms
    for geoms, r in ((cap, radii), (shell, radii[1:])):
        if len(geoms):
            half_cap = model.geom_size[geoms, 1]
            model.geom_size[geoms, 0] = r
            model.geom_rbound[geoms] = r + half_cap
            model.geom_aabb[geoms, 3], model.geom_aabb[geoms, 4] = r, r
            model.geom_aabb[geoms, 5] = r + half_cap
    if len(vis):
        half_vis = model.geom_size[vis, 1]
        model.geom_size[vis, 0] = radii
        model.geom_rbound[vis] = np.hypot(radii, half_vis)
        model.geom_aabb[vis, 3], model.geom_aabb[vis, 4] = radii, radii
        model.geom_aabb[vis, 5] = half_vis


@pytest.mark.parametrize("vector", [False, True])
def test_set_radii_writes_the_numpy_forms_floats(vector):
    """Capsules, shells (vector worlds) and visual cylinders (single worlds) get the same
    sizes and bounds, bit for bit, as the numpy form writes."""
    from socnav_mj.config import PhysicsConfig
    from socnav_mj.world.builder import HumanContacts, build_vector_world, build_world
    from socnav_mj.world.state import set_radii

    cfg = PhysicsConfig()
    shells = HumanContacts.SHELLS
    worlds = [
        build_vector_world(2, 4, cfg, human_contacts=shells) if vector else build_world(4, cfg)
        for _ in "ab"
    ]
    handles = [w.handles[1] if vector else w.handles for w in worlds]
    assert (len(handles[0].shell_geoms) > 0) == vector != (len(handles[0].visual_geoms) > 0)
    rng = np.random.default_rng(8)
    fields = ("geom_size", "geom_rbound", "geom_aabb")
    for _ in range(20):
        radii = rng.uniform(0.1, 0.9, 5)
        set_radii(worlds[0].model, handles[0], radii)
        _numpy_set_radii(worlds[1].model, handles[1], radii)
        for f in fields:
            assert getattr(worlds[0].model, f).tobytes() == getattr(worlds[1].model, f).tobytes()
    geoms = handles[0].collider_geoms
    assert worlds[0].model.geom_size[geoms, 0].tolist() == radii.tolist()
