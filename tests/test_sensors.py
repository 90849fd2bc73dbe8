"""The lidar: MuJoCo ray casting against hand-computed ray-circle and ray-box hits."""

import math

import numpy as np
import pytest
from conftest import make_scenario
from gymnasium.utils.env_checker import check_env

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError
from socnav_mj.world.rays import RayCaster, beam_angles
from socnav_mj.world.scene import Scene

FLOOR = '<geom name="floor" type="plane" size="20 20 0.1"/>'
LIDAR = {"sensors": {"lidar": {"enabled": True, "beams": 720, "range": 12.0}}}


def ray_circle(origin, angle, centre, r):
    """Distance along the ray to a circle (inf if missed), by the quadratic formula."""
    d = np.array([math.cos(angle), math.sin(angle)])
    f = np.asarray(origin) - np.asarray(centre)
    b, c = f @ d, f @ f - r * r
    disc = b * b - c
    if disc < 0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0 else math.inf


def ray_box(origin, angle, centre, half, yaw):
    """Distance along the ray to a rotated rectangle (slab method in its frame)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, s], [-s, c]])  # world -> box frame
    o = rot @ (np.asarray(origin) - np.asarray(centre))
    d = rot @ np.array([math.cos(angle), math.sin(angle)])
    lo, hi = -math.inf, math.inf
    for k in range(2):
        if abs(d[k]) < 1e-12:
            if abs(o[k]) > half[k]:
                return math.inf
            continue
        t1, t2 = (-half[k] - o[k]) / d[k], (half[k] - o[k]) / d[k]
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    return lo if lo <= hi and lo >= 0 else math.inf


@pytest.fixture
def staged_env():
    scene = Scene.from_string(f"<mujoco><worldbody>{FLOOR}</worldbody></mujoco>")
    scene.add_box("crate", (2.5, 1.0), (0.6, 0.3), yaw=0.4)
    scene.add_cylinder("pillar", (-2.0, -1.5), 0.45)
    scene.add_wall("wall", (-6.0, 4.0), (6.0, 4.0))
    env = SocNavEnv("SimpleCircle", scene=scene, config={**LIDAR, "n_max": 6})
    humans = [(0.0, 2.0), (-2.5, 1.0), (1.0, -2.5)]
    radii = [0.3, 0.45, 0.38]
    scenario = make_scenario(
        humans, humans, radii=radii, robot_start=(0.2, -0.1), robot_goal=(0.2, 3.0)
    )
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    return env, obs, humans, radii


def test_scan_distances_equal_ray_circle_and_ray_box_intersections(staged_env):
    env, obs, humans, radii = staged_env
    origin = np.array([0.2, -0.1])
    angles = beam_angles(720, 360.0)
    expected = []
    for a in angles:
        hits = [ray_circle(origin, a, h, r) for h, r in zip(humans, radii, strict=True)]
        hits.append(ray_circle(origin, a, (-2.0, -1.5), 0.45))
        hits.append(ray_box(origin, a, (2.5, 1.0), (0.6, 0.3), 0.4))
        hits.append(ray_box(origin, a, (0.0, 4.0), (6.0, 0.1), 0.0))
        expected.append(min(min(hits), 12.0))
    expected = np.array(expected)
    scan = obs["lidar"]
    assert scan.shape == (720,) and scan.dtype == np.float32
    assert (expected < 12.0).sum() > 300 and (expected == 12.0).sum() > 100  # both kinds
    np.testing.assert_allclose(scan, expected, atol=1e-3)
    assert env.observation_space.contains(obs)


def test_the_scan_follows_the_bodies_after_physics_steps():
    """Geom poses lag qpos by one physics step after mj_step: the scan must not."""
    env = SocNavEnv("SimpleCircle", config=LIDAR)
    humans = [(0.0, 2.0), (-2.5, 1.0), (1.0, -2.5)]
    scenario = make_scenario(humans, [(0.0, -3.0), (3.0, 1.0), (1.0, 3.0)])
    env.reset(seed=0, options={"scenario": scenario})
    for _ in range(3):
        obs, *_ = env.step([0.4, 0.0])
    pos, vel = env.agent_states()
    assert np.linalg.norm(vel[1:], axis=1).min() > 0.5  # the humans walk
    angles = beam_angles(720, 360.0)
    near = np.array([min(ray_circle(pos[0], a, pos[i], 0.3) for i in (1, 2, 3)) for a in angles])
    seen = near < 12.0
    assert seen.sum() > 20
    np.testing.assert_allclose(obs["lidar"][seen], near[seen], atol=1e-3)


def test_agents_not_taking_part_and_the_robot_itself_are_never_hit(staged_env):
    env, *_ = staged_env
    dist, who = RayCaster(env.world).cast(1, np.array([-math.pi / 2]), 0.5, 10.0)
    expected = ray_circle((0.0, 2.0), -math.pi / 2, env.world.state.pos[0], 0.3)  # the robot
    assert who[0] == 0 and abs(dist[0] - expected) < 1e-3 and expected < 2.0
    open_env = SocNavEnv("SimpleCircle", config={"n_max": 8, **LIDAR})
    open_env.reset(seed=1)
    caster = RayCaster(open_env.world)
    pos = open_env.world.state.pos
    for parked in range(6, 9):  # agents 6..8 take no part (5 humans)
        gap = pos[parked] - pos[0]
        dist, who = caster.cast(0, np.array([math.atan2(gap[1], gap[0])]), 0.5, 2000.0)
        assert np.linalg.norm(gap) > 400 and not np.isfinite(dist[0]) and who[0] == -1
    # the robot's own body: a ray from its centre starts inside it and must not stop there
    dist, _ = caster.cast(0, beam_angles(360, 360.0), 0.5, 20.0)
    assert dist.min() > open_env.scenario.robot_radius


@pytest.mark.parametrize("frame", ["world", "goal", "heading"])
def test_the_lidar_frame_turns_the_beams_about_the_robot(frame):
    """Beam k of a ``frame`` scan points at reference + offset k: world +x, the direction
    to the goal, or the heading (a unicycle robot turned by hand here)."""
    kinematics = "unicycle" if frame == "heading" else "holonomic"
    config = {
        "robot": {"kinematics": kinematics},
        "sensors": {"lidar": {"enabled": True, "beams": 720, "range": 12.0, "frame": frame}},
    }
    env = SocNavEnv("SimpleCircle", n_humans=3, config=config)
    humans = [(2.0, 2.0), (-2.5, 1.0), (1.0, -2.5)]
    scenario = make_scenario(humans, humans, robot_start=(0.0, 0.0), robot_goal=(3.0, 3.0))
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    if frame == "heading":
        obs, *_ = env.step([0.0, 2.0])  # turn in place: heading pi/4 + 0.5 rad
    reference = {"world": 0.0, "goal": math.pi / 4, "heading": math.pi / 4 + 0.5}[frame]
    assert env.lidar_reference() == pytest.approx(reference)
    pos = env.agent_states()[0]
    angles = beam_angles(720, 360.0) + reference
    near = np.array([min(ray_circle(pos[0], a, pos[i], 0.3) for i in (1, 2, 3)) for a in angles])
    seen = near < 12.0
    assert seen.sum() > 20
    np.testing.assert_allclose(obs["lidar"][seen], near[seen], atol=1e-3)
    if frame == "goal":  # the human on the way to the goal is dead ahead: offset 0
        assert obs["lidar"][360] == pytest.approx(math.hypot(2.0, 2.0) - 0.3, abs=1e-3)


def test_a_video_draws_the_beams_where_the_scan_was_cast(tmp_path):
    """The recording keeps each scan's reference angle; the frame states add it."""
    from socnav_mj import trajectory
    from socnav_mj.policies.orca_robot import OrcaRobotPolicy
    from socnav_mj.recording import Recorder, run_episode
    from socnav_mj.recording.video import frame_states

    config = {"sensors": {"lidar": {"enabled": True, "beams": 8, "frame": "goal"}}}
    traj = run_episode(Recorder(SocNavEnv("SimpleCircle", config=config)), OrcaRobotPolicy(), 7)
    traj = trajectory.load(traj.save(tmp_path / "t.npz"))
    ref = traj.extras["lidar_reference"]
    assert ref.shape == (traj.n_steps + 1,)
    goal = traj.robot_goal - traj.robot_pos
    np.testing.assert_allclose(ref, np.arctan2(goal[:, 1], goal[:, 0]), atol=1e-9)
    states = list(frame_states(traj, lidar=True))
    assert len(states) == traj.n_steps + 1
    for t in (0, traj.n_steps // 2):
        np.testing.assert_allclose(states[t].lidar[0], beam_angles(8, 360.0) + ref[t])


def test_nothing_beyond_the_cutoff_is_a_hit():
    """MuJoCo's ray cutoff only skips geoms whose bounds lie beyond it: a long wall's face
    can still be hit farther out. cast() reports inf there, as its contract says."""
    env = SocNavEnv("Corridor", n_humans=1, config={"sensors": {"lidar": {"enabled": True}}})
    env.reset(seed=0)
    caster = RayCaster(env.world)
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    far, far_who = caster.cast(0, angles, 0.5, 100.0)
    assert np.isfinite(far).sum() > 100
    for cutoff in (2.0, 5.0, 8.0):
        near, who = caster.cast(0, angles, 0.5, cutoff)
        within = far <= cutoff
        assert within.any() and (~within & np.isfinite(far)).any()
        np.testing.assert_array_equal(near[within], far[within])
        assert np.isinf(near[~within]).all() and (who[~within] == -1).all()
        np.testing.assert_array_equal(who[within], far_who[within])


def test_noise_and_dropout_are_reproducible_per_seed():
    cfg = {"sensors": {"lidar": {"enabled": True, "noise_std": 0.05, "dropout": 0.1}}}
    clean, noisy, again, other = (
        SocNavEnv("SimpleCircle", config=c) for c in (LIDAR, cfg, cfg, cfg)
    )
    a = clean.reset(seed=3)[0]["lidar"][::2]  # 720 beams there, 360 here
    b, c = noisy.reset(seed=3)[0]["lidar"], again.reset(seed=3)[0]["lidar"]
    d = other.reset(seed=4)[0]["lidar"]
    np.testing.assert_array_equal(b, c)
    assert not np.array_equal(b, d)
    hit = (a < 10.0) & (b < 10.0)
    assert hit.sum() > 20 and 0.02 < np.std(b[hit] - a[hit]) < 0.08
    lost = (a < 10.0) & (b == 10.0)
    assert 0 < lost.sum() < 0.3 * (a < 10.0).sum()
    # the scenario is the same with and without the sensor's noise
    np.testing.assert_array_equal(noisy.scenario.human_starts, clean.scenario.human_starts)


def test_fans_of_beams_and_the_gymnasium_checker():
    np.testing.assert_allclose(beam_angles(4, 360.0), [-math.pi, -math.pi / 2, 0, math.pi / 2])
    np.testing.assert_allclose(beam_angles(3, 90.0), [-math.pi / 4, 0, math.pi / 4])
    env = SocNavEnv("SimpleSquare", config={"sensors": {"lidar": {"enabled": True}}})
    check_env(env, skip_render_check=True)
    assert "lidar" not in SocNavEnv("SimpleCircle").observation_space.spaces


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("beams", 0, "sensors.lidar.beams must be in [1, 4096]"),
        ("fov_deg", 400, "sensors.lidar.fov_deg must be in (0, 360]"),
        ("range", -1, "sensors.lidar.range must be in (0, 100] m"),
        ("dropout", 1.0, "sensors.lidar.dropout must be in [0, 1)"),
        ("beems", 3, "sensors.lidar.beems"),
    ],
)
def test_bad_lidar_settings_are_one_line_errors(key, value, message):
    with pytest.raises(ConfigError) as e:
        SocNavEnv("SimpleCircle", config={"sensors": {"lidar": {key: value}}})
    assert message in str(e.value) and "\n" not in str(e.value)


def _perceived(config, humans, *, robot=(0.0, 0.0), goal=(0.0, 4.0), scene=None, radii=None):
    env = SocNavEnv("SimpleCircle", config={"n_max": 6, **config}, scene=scene)
    scenario = make_scenario(humans, humans, radii=radii, robot_start=robot, robot_goal=goal)
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    return env, obs


def test_field_of_view_and_range_hide_humans_by_hand():
    humans = [(0.0, 3.0), (2.0, 0.5), (0.0, -2.0), (-1.0, -0.2), (0.5, 7.5)]
    env, obs = _perceived({"sensors": {"fov_deg": 180.0}}, humans)  # heading: +y, the goal
    mask = obs["humans_mask"][:5]
    np.testing.assert_array_equal(mask, [1, 1, 0, 0, 1])
    assert np.all(obs["humans"][2:4] == 0) and obs["humans"][4, 1] == np.float32(7.5)
    env, obs = _perceived({"sensors": {"range": 3.0}}, humans)
    np.testing.assert_array_equal(obs["humans_mask"][:5], [1, 1, 1, 1, 0])
    # the heading follows the robot's motion: moving in -y, the humans behind come into view
    env, obs = _perceived({"sensors": {"fov_deg": 90.0}}, humans)
    np.testing.assert_array_equal(obs["humans_mask"][:5], [1, 0, 0, 0, 1])
    obs, *_ = env.step([0.0, -0.5])
    assert obs["humans_mask"][2] == 1 and obs["humans_mask"][0] == 0
    pred = env.predict_humans()
    np.testing.assert_array_equal(pred["mask"][:5], obs["humans_mask"][:5])
    assert np.all(pred["positions"][0] == 0)  # not perceived: not queried either


def test_occlusion_by_walls_and_by_other_humans():
    scene = Scene.from_string(f"<mujoco><worldbody>{FLOOR}</worldbody></mujoco>")
    scene.add_wall("wall", (1.0, -1.0), (1.0, 1.0))
    humans = [(2.5, 0.0), (0.0, 1.5), (0.0, 3.0), (-2.0, 0.0), (1.0, 3.2), (0.6, 3.2)]
    # 0: behind the wall; 1: in the open; 2: right behind 1; 3: open; 4: its ray passes
    # 0.45 m from 1 (radius 0.3); 5: its ray grazes 1 (0.28 m from its centre)
    env, obs = _perceived({"sensors": {"occlusion": True}}, humans, scene=scene)
    np.testing.assert_array_equal(obs["humans_mask"], [0, 1, 0, 1, 1, 0])
    env, obs = _perceived({}, humans, scene=scene)
    np.testing.assert_array_equal(obs["humans_mask"], [1, 1, 1, 1, 1, 1])  # the default


def test_a_value_policy_plans_with_the_humans_it_perceives():
    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner, present

    humans = [(0.0, 3.0), (0.0, -2.0), (1.5, 1.0)]
    env, obs = _perceived({"sensors": {"fov_deg": 180.0}}, humans)
    robot, seen = present(obs)
    assert len(seen) == 2
    pred = env.predict_humans()
    nxt = Planner(make_network("sarl")).predict_humans(seen, pred)
    pos, _ = env.agent_states()
    np.testing.assert_allclose(seen[:, 0:2], pos[[1, 3]], atol=1e-6)  # humans 0 and 2
    np.testing.assert_allclose(nxt[:, 0:2], pred["positions"][[0, 2]])
    np.testing.assert_allclose(nxt[:, 2:4], pred["velocities"][[0, 2]])


def test_sarl_attention_is_recorded_per_human_slot_under_a_field_of_view():
    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner
    from socnav_mj.policies.value_policy import ValuePolicy
    from socnav_mj.recording import Recorder, run_episode

    env = Recorder(SocNavEnv("SimpleSquare", config={"sensors": {"fov_deg": 120.0}}))
    net = make_network("sarl")
    traj = run_episode(env, ValuePolicy(net, Planner(net)), 1000)
    att = traj.extras["attention"]
    assert att.shape == (traj.n_steps, 10)  # one column per human slot, whoever was seen
    sums = att.sum(axis=1)
    assert np.all((np.abs(sums - 1) < 1e-5) | (sums == 0))  # a softmax over those seen
    seen = (att > 0).sum(axis=1)
    assert seen.min() < 10 and len(set(seen.tolist())) > 1  # the view hid some, not always
