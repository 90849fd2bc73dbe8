import mujoco
import numpy as np
import pytest

from socnav_mj.config import PhysicsConfig
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import SimulationError
from socnav_mj.sim import Simulator
from socnav_mj.world import build_world


def free_world(n_humans=2, **phys):
    w = build_world(n_humans, PhysicsConfig(**phys))
    n = w.handles.n_agents
    active = np.ones(n, dtype=bool)
    pos = np.stack([np.arange(n) * 3.0, np.zeros(n)], axis=1)
    w.state.reset(pos, np.full(n, 0.3), active)
    return w


def test_substeps_divide_the_control_step():
    w = free_world()
    assert w.n_substeps * w.model.opt.timestep == pytest.approx(0.25)
    assert w.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


@pytest.mark.parametrize("agent", [0, 1])  # robot (50 kg) and human (70 kg)
def test_free_body_reaches_95_percent_of_setpoint_within_0_1_s(agent):
    w = free_world()
    sp = np.zeros((w.handles.n_agents, 2))
    sp[agent] = [1.2, -0.5]
    w.state.set_setpoints(sp)
    steps = round(0.1 / w.model.opt.timestep)
    speeds = []
    for _ in range(round(1.0 / w.model.opt.timestep)):
        mujoco.mj_step(w.model, w.data)
        speeds.append(w.state.vel[agent].copy())
    speeds = np.array(speeds)
    ratio = speeds[steps - 1] / sp[agent]
    assert np.all(ratio >= 0.95) and np.all(ratio <= 1.0)
    # stable: first-order approach, no overshoot, settles on the setpoint
    assert np.all(np.abs(speeds[:, 0]) <= 1.2 + 1e-9)
    np.testing.assert_allclose(speeds[-1], sp[agent], atol=1e-6)
    # others did not move
    others = [i for i in range(w.handles.n_agents) if i != agent]
    np.testing.assert_allclose(w.state.vel[others], 0.0, atol=1e-12)


def test_larger_step_would_miss_the_tracking_target():
    # Documents the choice: at a 0.05 s step the same actuator is too slow.
    w = free_world(timestep=0.05)
    sp = np.zeros((w.handles.n_agents, 2))
    sp[0] = [1.0, 0.0]
    w.state.set_setpoints(sp)
    mujoco.mj_step(w.model, w.data, nstep=2)
    assert w.state.vel[0, 0] < 0.95


def test_head_on_course_is_a_contact_and_a_collision(staged):
    env = SocNavEnv("SimpleCircle", n_humans=1)
    # a static human (at its goal) in the robot's straight path
    env.reset(options={"scenario": staged([[0.0, 0.0]], [[0.0, 0.0]])})
    outcome = None
    for _ in range(40):
        _, r, term, trunc, info = env.step([0.0, 1.0])
        if term or trunc:
            outcome = info["outcome"]
            break
    assert outcome == "collision" and info["collision"] and r == -0.25
    # the collision happened at the contact distance: overlap <= speed x timestep (2.5 cm)
    assert -0.025 - 1e-6 <= info["d_min"] <= 0.0
    assert env.time == pytest.approx(3.5, abs=0.26)  # 3.4 m gap at 1 m/s


def test_agents_never_contact_the_floor():
    w = free_world(n_humans=4)
    sp = np.tile([0.5, 0.2], (w.handles.n_agents, 1))
    w.state.set_setpoints(sp)
    mujoco.mj_step(w.model, w.data, nstep=100)
    assert w.data.ncon == 0
    np.testing.assert_allclose(w.data.xpos[w.handles.body_ids, 2], 0.85)


def test_parked_humans_never_interact(staged):
    env = SocNavEnv("SimpleCircle", n_humans=2, n_max=6)
    env.reset(options={"scenario": staged([[1.0, 0.0], [-1.0, 0.0]], [[-1.0, 0.0], [1.0, 0.0]])})
    h = env.world.handles
    parked = np.arange(3, h.n_agents)
    assert np.all(env.world.model.geom_contype[h.collider_geoms[parked]] == 0)
    assert np.all(env.world.model.geom_conaffinity[h.collider_geoms[parked]] == 0)
    start = env.world.state.pos[parked].copy()
    for _ in range(30):
        *_, term, trunc, info = env.step([0.0, 1.0])
        owners = h.geom_agent[env.world.data.contact.geom[: env.world.data.ncon]]
        assert not np.isin(owners, parked).any()
        if term or trunc:
            break
    np.testing.assert_array_equal(env.world.state.pos[parked], start)
    assert np.all(np.hypot(*(start - [500.0, 500.0]).T) < 30)


def _drive_two_humans_head_on(staged, **physics):
    """Gaps (m) between two humans driven into each other at 1 m/s each, and whether
    they touched (a human pair reported)."""
    env = SocNavEnv("SimpleCircle", n_humans=2, robot_visible=False, config={"physics": physics})
    env.reset(options={"scenario": staged([[-2.0, 3.0], [2.0, 3.0]], [[2.0, 3.0], [-2.0, 3.0]])})
    sim = Simulator(env.world)
    sp = np.zeros((env.world.handles.n_agents, 2))
    sp[1], sp[2] = [1.0, 0.0], [-1.0, 0.0]
    touched, gaps = False, []
    for _ in range(12):
        ev = sim.step(sp)
        touched |= len(ev.human_pairs) > 0
        gaps += list(np.hypot(*(ev.trace[:, 1] - ev.trace[:, 2]).T) - 0.6)
    return np.array(gaps), touched


def test_two_humans_crossing_collide_physically(staged):
    # default: the human-pair margin (8 cm) starts the solver before they touch, so they
    # stop short of each other and are held apart, pushing, within the margin
    gaps, touched = _drive_two_humans_head_on(staged)
    assert not touched and gaps.min() > -0.02
    assert 0.0 < gaps[-1] < 0.08
    # margin 0 (before): contact only once they overlap; the transient overlap at impact is
    # at most closing speed (2 m/s) x timestep (5 cm), then the solver pushes them back
    gaps, touched = _drive_two_humans_head_on(staged, human_margin=0.0)
    assert touched and -0.05 - 1e-6 <= gaps.min() < -0.02
    assert -0.01 < gaps[-1] <= 0.0


def test_divergence_is_reported_not_hidden():
    w = free_world()
    w.data.qvel[0] = np.nan
    with pytest.raises(SimulationError, match="diverged"):
        Simulator(w).step(np.zeros((w.handles.n_agents, 2)))


def test_diverged_reads_the_watched_warnings_and_every_position():
    from socnav_mj.sim import _DIVERGENCE, diverged

    counts = np.zeros(int(mujoco.mjtWarning.mjNWARNING), dtype=np.int32)
    pos = np.zeros((6, 2))
    assert not diverged(counts, _DIVERGENCE, pos)
    counts[int(mujoco.mjtWarning.mjWARN_CONTACTFULL)] = 3  # not a divergence warning
    assert not diverged(counts, _DIVERGENCE, pos)
    for w in _DIVERGENCE.tolist():
        fired = counts.copy()
        fired[w] = 1
        assert diverged(fired, _DIVERGENCE, pos)
    for bad in (np.nan, np.inf, -np.inf):
        off = pos.copy()
        off[5, 1] = bad
        assert diverged(counts, _DIVERGENCE, off)


@pytest.mark.parametrize("scene", [None, "corridor"])
def test_damping_and_applied_force_are_the_velocity_actuators_floats(scene):
    """Agents are driven by joint damping kv plus the applied force kv u instead of SPEC's
    velocity actuators (builder, state.VelocityDrive): over random setpoints, contacts
    between humans (pairs), with the robot and with walls, the state, the contact forces
    and the events are the actuated world's bit for bit."""
    from socnav_mj.world.scene import Scene, scene_path

    arena = Scene.load(scene_path(scene)).spec if scene else None
    cfg = PhysicsConfig()
    worlds = [build_world(6, cfg, arena=arena, actuated=a) for a in (True, False)]
    assert (worlds[0].model.nu, worlds[1].model.nu) == (14, 0)
    rng = np.random.default_rng(4)
    positions = rng.uniform(-1.5, 1.5, (7, 2))
    for w in worlds:
        w.state.reset(positions, np.full(7, 0.3), np.ones(7, dtype=bool))
    sims = [Simulator(w) for w in worlds]
    contacts = walls = 0
    for _ in range(40):
        setpoints = rng.normal(0.0, 1.5, (7, 2))
        a, b = (sim.step(setpoints) for sim in sims)
        assert a.trace.tobytes() == b.trace.tobytes()
        assert (a.robot_human_contact, a.robot_obstacle_contact) == (
            b.robot_human_contact,
            b.robot_obstacle_contact,
        )
        np.testing.assert_array_equal(a.human_pairs, b.human_pairs)
        da, db = worlds[0].data, worlds[1].data
        assert da.qvel.tobytes() == db.qvel.tobytes()
        assert da.efc_force.tobytes() == db.efc_force.tobytes()
        contacts += da.ncon
        owners = worlds[0].handles.geom_agent[da.contact.geom]
        walls += int((owners == -1).any(axis=1).sum())
    assert contacts > 40 and (walls > 0) == (scene is not None), (contacts, walls)
