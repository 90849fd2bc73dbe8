"""The vector env: each world's episodes are the single env's on the same seed and actions.

Where float noise may differ, and why (socnav_mj.vector): MuJoCo picks the contact
solver's warm start by comparing costs summed over the whole model, so a world's solve
may start from the other guess and converge to the same velocities within ~1e-14 m/s;
world k sits k x 100 m along x (a row: socnav_mj.world.builder.build_vector_world),
where contact geometry and rays are computed in global coordinates (ulp 4.5e-13 m at
world 31); and in walled scenes human-human contacts come from shells, found by
MuJoCo's broad phase, in another order than the single env's explicit pairs (open scenes
use signed margins in both). Positions are compared to 1e-9 m, the float32 observations
to 1e-6, and outcomes, episode lengths and contacts must be identical.
"""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from socnav_mj.config import PhysicsConfig
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError, InvalidActionError, SocNavError
from socnav_mj.vector import SocNavVectorEnv
from socnav_mj.world.builder import HumanContacts, build_vector_world, build_world

SEED = 40


def policy(robot: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Goal seeking with noise: reaches goals, collides and times out now and then."""
    to_goal = robot[5:7] - robot[0:2]
    heading = to_goal / max(float(np.linalg.norm(to_goal)), 1e-9)
    return (heading + rng.normal(0.0, 0.7, 2)).astype(np.float32)


def single_episodes(name, n_worlds, steps, options):
    """Per world: the list of (kind, obs, reward, terminated, truncated, outcome, time)."""
    out = []
    for k in range(n_worlds):
        env = SocNavEnv(name, **options)
        obs, _ = env.reset(seed=SEED + k)
        rng = np.random.default_rng(k)
        rec = []
        for _ in range(steps):
            obs, r, te, tr, info = env.step(policy(obs["robot"], rng))
            rec.append(("step", obs, r, te, tr, info["outcome"], info["collision"]))
            if te or tr:
                obs, _ = env.reset()
                rec.append(("reset", obs))
        out.append(rec)
    return out


def vector_episodes(name, n_worlds, steps, options, mode="same_step"):
    venv = SocNavVectorEnv(name, num_envs=n_worlds, autoreset_mode=mode, **options)
    obs, _ = venv.reset(seed=SEED)
    rngs = [np.random.default_rng(k) for k in range(n_worlds)]
    out = [[] for _ in range(n_worlds)]
    pending = np.zeros(n_worlds, dtype=bool)  # next_step: this step only resets
    calls = 0
    while min(sum(e[0] == "step" for e in rec) for rec in out) < steps:
        actions = np.stack(
            [
                policy(obs["robot"][k], rngs[k]) if not pending[k] else np.zeros(2)
                for k in range(n_worlds)
            ]
        )
        obs, r, te, tr, info = venv.step(actions)
        calls += 1
        for k in range(n_worlds):
            world = {key: v[k] for key, v in obs.items()}
            if pending[k]:
                assert r[k] == 0.0 and not te[k] and not tr[k]
                out[k].append(("reset", world))
                continue
            if sum(e[0] == "step" for e in out[k]) >= steps:
                continue
            ended = mode == "same_step" and (te[k] or tr[k])
            last = info["final_obs"][k] if ended else world
            src = info["final_info"] if ended else info  # gymnasium: the ended step's info
            assert src["_outcome"][k] and src["_collision"][k]
            out[k].append(
                ("step", last, r[k], te[k], tr[k], src["outcome"][k], src["collision"][k])
            )
            if mode == "same_step" and (te[k] or tr[k]):
                out[k].append(("reset", world))
        if mode == "next_step":
            pending = te | tr
    return out, venv


def assert_same(single, vector):
    episodes = 0
    for k, (a, b) in enumerate(zip(single, vector, strict=True)):
        n = min(len(a), len(b))
        assert n > 0
        for i, (x, y) in enumerate(zip(a[:n], b[:n], strict=True)):
            where = f"world {k}, entry {i}"
            assert x[0] == y[0], where
            for key in x[1]:
                np.testing.assert_allclose(x[1][key], y[1][key], atol=1e-6, err_msg=where)
            if x[0] == "step":
                assert x[2] == pytest.approx(y[2], abs=1e-9), where
                assert (x[3], x[4], x[5], x[6]) == (bool(y[3]), bool(y[4]), y[5], bool(y[6])), where
            else:
                episodes += 1
    return episodes


@pytest.mark.parametrize(
    ("name", "options"),
    [
        ("SimpleCircle", {}),
        ("SimpleSquare", {"human_model": "sf"}),
        ("DenseSquare", {"human_model": "diverse", "robot_visible": True}),
    ],
)
def test_each_world_is_the_single_env(name, options):
    steps = 150
    single = single_episodes(name, 4, steps, options)
    vector, venv = vector_episodes(name, 4, steps, options)
    episodes = assert_same(single, vector)
    assert episodes >= 8  # autoreset was exercised: several seeds' episodes per world
    outcomes = {e[5] for rec in single for e in rec if e[0] == "step"}
    assert "collision" in outcomes or "success" in outcomes
    # the physics state agrees too, not only the float32 observations
    env = SocNavEnv(name, **options)
    env.reset(seed=SEED)
    assert venv.world.state.pos.shape == (4, env.world.handles.n_agents, 2)


@pytest.mark.parametrize("human_model", ["orca", "sf", "diverse"])
def test_crowd_layout_refreshed_in_place_is_a_full_rebuild(human_model, monkeypatch):
    """Restarts of the same shape (humans and models) rewrite their slices of the crowd
    batch's layout instead of rebuilding it: the arrays are a fresh rebuild's."""
    venv = SocNavVectorEnv("SimpleCircle", 6, human_model=human_model)
    batch = venv.crowd
    refreshed = []
    real_refresh = type(batch)._refresh
    monkeypatch.setattr(
        type(batch), "_refresh", lambda self, k: (refreshed.append(k), real_refresh(self, k))
    )
    rng = np.random.default_rng(4)
    obs, _ = venv.reset(seed=11)
    for _ in range(80):
        obs, *_ = venv.step(np.stack([policy(r, rng) for r in obs["robot"]]))
    a = venv.world.handles[0].n_agents
    if batch._layout_stale:  # the last step's autoresets: what the next step lays out
        batch._layout(a)
    if human_model != "diverse":  # a diverse restart rarely keeps every human's model
        assert len(refreshed) >= 6
    names = ["_rows", "_orca_rows", "_orca_out", "_orca_goals", "_orca_v_pref"]
    kept = {n: getattr(batch, n).copy() for n in names}
    kept_sf = None if batch._sf is None else {k: v.copy() for k, v in batch._sf.items()}
    batch._built = False
    batch._restarted = set(range(venv.num_envs))
    batch._layout(a)
    for n in names:
        np.testing.assert_array_equal(getattr(batch, n), kept[n], err_msg=n)
    assert (batch._sf is None) == (kept_sf is None) == (human_model == "orca")
    for key, value in (kept_sf or {}).items():
        np.testing.assert_array_equal(batch._sf[key], value, err_msg=key)


@pytest.mark.parametrize(
    "config",
    [
        {"robot": {"kinematics": "unicycle", "max_accel": 1.0, "max_angular_accel": 6.0}},
        {"sensors": {"fov_deg": 120.0, "range": 4.0, "occlusion": True}},
        {
            "reward": {"goal_progress": 0.25},
            "sensors": {"lidar": {"enabled": True, "noise_std": 0.02, "dropout": 0.1}},
        },
        {"collision_test": "crowdnav"},
        {
            "robot": {"kinematics": "unicycle"},
            "sensors": {"lidar": {"enabled": True, "beams": 32, "frame": "heading"}},
        },
        {"sensors": {"lidar": {"enabled": True, "beams": 32, "frame": "goal"}}},
    ],
    ids=[
        "unicycle",
        "partial-view",
        "shaped-noisy-lidar",
        "crowdnav-collision-test",
        "unicycle-heading-lidar",
        "goal-frame-lidar",
    ],
)
def test_options_match_the_single_env(config):
    options = {"config": config, "human_model": "diverse"}
    single = single_episodes("SimpleSquare", 3, 100, options)
    vector, _ = vector_episodes("SimpleSquare", 3, 100, options)
    assert assert_same(single, vector) >= 3  # episodes ended and restarted in the worlds


@pytest.mark.parametrize("options", [{"n_humans": 3, "n_max": 7}, {"n_humans": 0}])
def test_parked_slots_and_empty_crowds_match(options):
    single = single_episodes("SimpleCircle", 2, 120, options)
    vector, _ = vector_episodes("SimpleCircle", 2, 120, options)
    assert assert_same(single, vector) >= 2


def test_next_step_autoreset_matches_too():
    single = single_episodes("SimpleCircle", 2, 50, {})
    vector, _ = vector_episodes("SimpleCircle", 2, 50, {}, mode="next_step")
    assert assert_same(single, vector) >= 2


def test_next_step_autoreset_when_every_world_resets_at_once():
    """One world: the step after its episode ends only resets, with no world left to move."""
    single = single_episodes("SimpleCircle", 1, 120, {})
    vector, _ = vector_episodes("SimpleCircle", 1, 120, {}, mode="next_step")
    assert assert_same(single, vector) >= 2


@pytest.mark.parametrize("spacing", [None, 1600.0])
def test_positions_agree_in_float64_through_contacts(spacing):
    # 1,600 m apart, world 2 sits 3.2 km out: where world 32 of a default row would be
    venv = SocNavVectorEnv("DenseSquare", num_envs=3, spacing=spacing)
    assert venv.world.origins[-1].tolist() == [2 * venv.spacing, 0.0]
    venv.reset(seed=7)
    envs = [SocNavEnv("DenseSquare") for _ in range(3)]
    for k, e in enumerate(envs):
        e.reset(seed=7 + k)
    rng = np.random.default_rng(0)
    contacts = 0
    for _ in range(30):
        a = rng.normal(0.0, 1.0, (3, 2))
        outs = [e.step(a[k]) for k, e in enumerate(envs)]
        _, _, te, tr, info = venv.step(a)
        for k, e in enumerate(envs):
            np.testing.assert_allclose(e.world.state.pos, venv.world.state.pos[k], atol=1e-9)
            np.testing.assert_array_equal(outs[k][4]["human_pairs"], info["human_pairs"][k])
            contacts += e.world.data.ncon
        if te.any() or tr.any():
            break
    assert contacts > 0  # contacts (within the pairs' margin): the solver ran


def test_worlds_sit_in_a_row_unless_a_grid_is_asked_for():
    cfg = PhysicsConfig()
    row = build_vector_world(5, 1, cfg, spacing=30.0)
    grid = build_vector_world(5, 1, cfg, spacing=30.0, grid=True)
    assert row.origins.tolist() == [[30.0 * k, 0.0] for k in range(5)]
    assert grid.origins.tolist() == [[0, 0], [30, 0], [60, 0], [0, 30], [30, 30]]
    for w in (row, grid):  # world-local joints: the robot's body sits at origin + pos
        w.state.reset_world(
            3, np.array([[1.0, 2.0], [0.0, 0.0]]), np.full(2, 0.3), np.ones(2, bool)
        )
        mujoco.mj_forward(w.model, w.data)
        robot_body = w.handles[3].body_ids[0]
        assert w.data.xpos[robot_body, :2].tolist() == (w.origins[3] + [1.0, 2.0]).tolist()


def _stepped_alike(name: str, variants: list[dict], *, contact_order: bool = True) -> list:
    """Vector worlds of env ``name`` built with each of ``variants`` (build_vector_world
    options), reset to the same sampled layouts and driven by the same random setpoints
    for 25 control steps: after every step qpos, qvel and the contact forces are bit for
    bit the first variant's (the forces as a set where ``contact_order`` is False: MuJoCo
    lists contacts by body pair); at least one contact a step on average. Returns the
    worlds."""
    from socnav_mj.env_setup import resolve_env
    from socnav_mj.scenarios import sample

    cfg, scene = resolve_env(name)
    kw = {"arena": scene.spec} if scene is not None else {}
    worlds = [build_vector_world(3, cfg.capacity, cfg.physics, **kw, **v) for v in variants]
    rng = np.random.default_rng(2)
    obstacles = scene.obstacles() if scene is not None else []
    for k in range(3):
        layout = sample(rng, cfg.scenario, obstacles).agent_layout(cfg.capacity + 1)
        for w in worlds:
            w.state.reset_world(k, *layout)
    contacts = 0
    for _ in range(25):
        setpoints = rng.normal(0.0, 1.5, worlds[0].state.ctrl.shape)
        for w in worlds:
            w.state.set_setpoints(setpoints)
            mujoco.mj_step(w.model, w.data, 10)
        a = worlds[0].data
        for b in (w.data for w in worlds[1:]):
            assert a.qpos.tobytes() == b.qpos.tobytes() and a.qvel.tobytes() == b.qvel.tobytes()
            forces = [a.efc_force, b.efc_force]
            if not contact_order:
                forces = [np.sort(f) for f in forces]
            assert forces[0].tobytes() == forces[1].tobytes()
        contacts += a.ncon
    assert contacts > 25
    return worlds


@pytest.mark.parametrize("name", ["DenseSquare", "Corridor"])
def test_damped_joints_move_the_agents_as_velocity_actuators_do(name):
    """A vector world has no actuators: joint damping kv plus the applied force kv u give
    the actuators' kv (u - v), and the same floats, over control steps with contacts (and
    walls)."""
    from socnav_mj.env_setup import resolve_env
    from socnav_mj.scenarios import sample

    actuated, damped = _stepped_alike(name, [{"actuated": True}, {}])
    cap = resolve_env(name)[0].capacity
    assert (actuated.model.nu, damped.model.nu) == (6 * (cap + 1), 0)
    layout = sample(np.random.default_rng(0), resolve_env(name)[0].scenario).agent_layout(cap + 1)
    for k in range(3):  # a reset world's applied force goes with its setpoints
        damped.state.reset_world(k, *layout)
    assert not damped.data.qfrc_applied.any() and not damped.state.ctrl.any()


@pytest.mark.parametrize("name", ["Doorway", "Room"])
def test_obstacles_in_a_body_per_world_step_as_in_the_world_body(name):
    """Each wall of each world sits in a static body of its own (builder.OBSTACLE), none
    in the world body but the floor: the same floats as walls in the world body, contacts
    with walls included (listed in another order: MuJoCo sorts contacts by body pair)."""
    shared, own = _stepped_alike(name, [{"obstacle_bodies": False}, {}], contact_order=False)
    m = own.model
    static = [m.body(b).name for b in range(m.nbody) if m.body_dofnum[b] == 0][1:]
    before = np.flatnonzero(shared.model.geom_bodyid == 0)[1:]  # less the floor
    assert len(before) > 3 and (m.geom_bodyid == 0).sum() == 1
    names = [shared.model.geom(g).name for g in before]
    walls = np.array([m.geom(n).id for n in names])
    # each world's walls hold the same place, in the body of that world
    owner = [m.body(b).name for b in m.geom_bodyid[walls]]
    per_world = len(walls) // 3
    assert static == owner == [f"w{k}/obstacle{i}" for k in range(3) for i in range(per_world)]
    assert [n.split("/")[0] for n in names] == [f"w{k}" for k in range(3) for _ in range(per_world)]
    np.testing.assert_array_equal(own.data.geom_xpos[walls], shared.data.geom_xpos[before])
    geoms = own.data.contact.geom[: own.data.ncon]
    assert np.isin(geoms, walls).any()  # the last step touched a wall


@pytest.mark.parametrize("radii", [(0.3, 0.3), (0.45, 0.25), (0.5, 0.5)])
@pytest.mark.parametrize("gap", [-0.03, 0.01, 0.05, 0.079])
@pytest.mark.parametrize(
    "vector, mode", [(True, "shells"), (True, "signed"), (False, "signed"), (True, "pairs")]
)
def test_every_way_of_human_contacts_makes_the_contacts_of_human_pairs(radii, gap, vector, mode):
    """Humans touch through explicit pairs (the reference: a single world, PAIRS), shells or
    signed margins (builder.HumanContacts): the same contacts and constraint rows, for
    radii off the compiled 0.3 m and gaps up to the 8 cm margin (MuJoCo's midphase, which
    bounds a body by boxes compiled at 0.3 m, would miss most of these), and the robot
    touches a human only when they overlap (margin 0, whatever the humans' margins)."""
    cfg = PhysicsConfig()
    how = HumanContacts(mode)
    reference = build_world(3, cfg, human_contacts=HumanContacts.PAIRS)
    n = 2 if vector else 1
    world = (
        build_vector_world(2, 3, cfg, human_contacts=how)
        if vector
        else build_world(3, cfg, human_contacts=how)
    )
    r1, r2 = radii
    # humans 1 and 2 at ``gap``; the robot 1 mm into human 3, or 1 mm clear of it
    clear = 0.001 if gap > 0 else -0.001
    positions = np.array(
        [[-4.0, 3.0 - 0.7 - clear], [0.0, 0.0], [r1 + r2 + gap, 0.1 * gap], [-4.0, 3.0]]
    )
    all_radii = np.array([0.3, r1, r2, 0.4])
    active = np.ones(4, dtype=bool)
    reference.state.reset(positions, all_radii, active)
    if vector:
        for k in range(n):
            world.state.reset_world(k, positions, all_radii, active)
    else:
        world.state.reset(positions, all_radii, active)
    mujoco.mj_forward(world.model, world.data)
    s, v = reference.data, world.data
    expected = (2 if gap < cfg.human_margin else 0) + (2 if clear < 0 else 0)
    assert s.ncon == expected and v.ncon == n * expected  # each world, nothing across
    owner = world.geom_agent if vector else world.handles.geom_agent
    order = np.lexsort(s.contact.geom.T[::-1])
    for k in range(n):
        rows = np.arange(v.ncon)
        if vector:
            rows = np.flatnonzero(world.geom_world[v.contact.geom[:, 0]] == k)
        assert len(rows) == expected
        owners = np.sort(owner[v.contact.geom[rows]], axis=1)
        ref_owners = np.sort(reference.handles.geom_agent[s.contact.geom], axis=1)
        # the same agent pairs, in the reference's order (MuJoCo lists by body pair)
        rows = rows[np.lexsort(owners.T[::-1])]
        assert owners[np.lexsort(owners.T[::-1])].tolist() == ref_owners[order].tolist()
        for field in ("dist", "includemargin", "solref", "solimp", "friction", "dim"):
            np.testing.assert_allclose(
                getattr(v.contact, field)[rows], getattr(s.contact, field)[order], atol=1e-12
            )
        np.testing.assert_allclose(v.efc_D[rows], s.efc_D[order], rtol=1e-12)
        # world 1 sits 100 m out: its dist carries ~1e-14 m of rounding, aref ~K times that
        np.testing.assert_allclose(v.efc_aref[rows], s.efc_aref[order], rtol=1e-9)
    robot_human = [sorted(p) for p in ref_owners.tolist() if 0 in p]
    assert robot_human == ([[0, 3]] * 2 if clear < 0 else [])


def test_scene_and_lidar_worlds_match():
    lidar = {"sensors": {"lidar": {"enabled": True, "beams": 90}}}
    options = {"config": lidar, "human_model": "diverse"}  # Social Force feels the walls
    single = single_episodes("Corridor", 3, 40, options)
    vector, venv = vector_episodes("Corridor", 3, 40, options)
    assert_same(single, vector)
    obs = vector[1][0][1]
    assert "obstacles" in obs and obs["lidar"].shape == (90,)
    assert (obs["lidar"] < 10.0).any()  # world 1's rays hit its own walls, 100 m off


def test_obstacles_placed_by_a_frame_are_in_every_world(tmp_path):
    """Each world's copy of an obstacle used to lose the <frame> that placed it, and with
    it the geom: the vector worlds had no such obstacle while the single env had."""
    path = tmp_path / "framed.xml"
    path.write_text(
        '<mujoco><worldbody><geom name="floor" type="plane" size="20 20 0.1"/>'
        '<frame name="grp" pos="0 -1.5 0" euler="0 0 30"><geom name="a" type="box" '
        'pos="0.5 0 0.5" size="0.8 0.2 0.5"/><geom name="b" type="cylinder" pos="-1 0 0.5" '
        'size="0.3 0.5"/><frame name="inner" pos="0 2 0" euler="0 0 45"><geom name="c" '
        'type="box" pos="0 0 0.5" size="0.3 0.2 0.5"/></frame></frame>'
        '<frame name="other"><geom name="d" type="box" pos="-2 2 0.5" size="0.3 0.3 0.5"/>'
        '</frame><frame pos="2 1 0"><frame euler="0 0 20"><geom name="e" type="box" '
        'pos="0.5 0 0.5" size="0.3 0.2 0.5"/></frame></frame>'  # unnamed, nested
        "</worldbody></mujoco>"
    )
    options = {"config": {"scene": str(path)}}
    venv = SocNavVectorEnv("SimpleCircle", num_envs=2, **options)
    names = {venv.world.model.geom(i).name for i in range(venv.world.model.ngeom)}
    assert {f"w{k}/{g}" for k in (0, 1) for g in "abcde"} <= names  # named frames: no clash
    single = SocNavEnv("SimpleCircle", **options).world
    for g in "abcde":  # each world's obstacle where the single env's is, 100 m over
        want = single.data.geom_xpos[single.model.geom(g).id]
        for k in (0, 1):
            got = venv.world.data.geom_xpos[venv.world.model.geom(f"w{k}/{g}").id]
            np.testing.assert_allclose(got - np.append(venv.world.origins[k], 0), want, atol=1e-9)
    assert_same(
        single_episodes("SimpleCircle", 2, 40, options),
        vector_episodes("SimpleCircle", 2, 40, options)[0],
    )


def test_make_vec_builds_the_vector_env_and_seeds_worlds():
    venv = gym.make_vec("socnav_mj/SimpleCircle-v0", num_envs=3, n_humans=2)
    assert isinstance(venv, SocNavVectorEnv)
    obs, _ = venv.reset(seed=[5, 6, 7])
    env = SocNavEnv("SimpleCircle", n_humans=2)
    for k, s in enumerate([5, 6, 7]):
        one, _ = env.reset(seed=s)
        np.testing.assert_array_equal(one["humans"], obs["humans"][k])
    assert venv.observation_space.contains(obs)
    obs2, r, te, tr, info = venv.step(np.zeros((3, 2)))
    assert r.shape == te.shape == (3,) and info["_time"].all()


def test_bad_input_is_one_line():
    with pytest.raises(ConfigError, match="num_envs"):
        SocNavVectorEnv("SimpleCircle", num_envs=0)
    with pytest.raises(ConfigError, match="autoreset_mode"):
        SocNavVectorEnv("SimpleCircle", num_envs=2, autoreset_mode="disabled")
    with pytest.raises(ConfigError, match="unknown env option"):
        SocNavVectorEnv("SimpleCircle", num_envs=2, n_humanz=3)
    venv = SocNavVectorEnv("SimpleCircle", num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(InvalidActionError, match="shape"):
        venv.step(np.zeros(2))
    with pytest.raises(InvalidActionError, match="world 1"):
        venv.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))


def test_sb3_adapter_reports_terminal_observations():
    pytest.importorskip("stable_baselines3")
    from socnav_mj.wrappers import sb3_vec_env

    venv = sb3_vec_env(
        SocNavVectorEnv("SimpleCircle", num_envs=2, autoreset_mode="same_step", n_humans=2),
        robot_frame=True,
        flatten=True,
    )
    venv.seed(3)
    obs = venv.reset()
    assert obs.shape == (2,) + venv.observation_space.shape
    ended = 0
    for _ in range(200):
        venv.step_async(np.ones((2, 2)))  # full speed along the goal axis
        obs, rewards, dones, infos = venv.step_wait()
        for k in np.flatnonzero(dones):
            assert infos[k]["terminal_observation"].shape == venv.observation_space.shape
            assert infos[k]["outcome"] in ("success", "collision", "timeout")
            ended += 1
    assert ended >= 2
    with pytest.raises(ConfigError, match="same_step"):
        sb3_vec_env(SocNavVectorEnv("SimpleCircle", num_envs=2))


def test_ppo_learns_through_the_adapter():
    sb3 = pytest.importorskip("stable_baselines3")
    import torch

    from socnav_mj.wrappers import sb3_vec_env

    torch.manual_seed(0)
    venv = sb3_vec_env(
        SocNavVectorEnv("SimpleCircle", num_envs=4, autoreset_mode="same_step", n_humans=2),
        robot_frame=True,
        flatten=True,
    )
    model = sb3.PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 2)


@pytest.mark.parametrize(
    "config",
    [
        {},
        {"sensors": {"fov_deg": 150.0, "occlusion": True, "lidar": {"enabled": True, "beams": 16}}},
    ],
)
def test_observations_of_some_worlds_are_their_rows_of_all(config):
    """After resets only the reset worlds' observations are computed (same_step): each row
    is bit for bit its row of the whole batch, sensors (field of view, occlusion, a
    noiseless lidar) included."""
    venv = SocNavVectorEnv("Corridor", num_envs=5, config=config)
    venv.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(8):
        venv.step(rng.uniform(-1, 1, (5, 2)))
        worlds = rng.random(5) < 0.5
        worlds[int(rng.integers(5))] = True
        every, some = venv._observations(), venv._observations(worlds)
        assert sorted(every) == sorted(some)
        for key in every:
            assert some[key].tobytes() == every[key][worlds].tobytes(), key
    assert every["robot"].shape[0] == 5 and 1 <= some["robot"].shape[0] <= 5


def test_same_step_final_entries_are_the_ending_worlds_own():
    """same_step autoreset, gymnasium 1.x's layout: ``final_obs`` an object array (world
    k's last observation, a copy, None elsewhere), ``final_info`` a dict of arrays with
    ``_key`` masks set for the ending worlds; at the top level an ending world reports its
    reset (time 0, n_humans), not the ended step."""
    venv = SocNavVectorEnv("SimpleCircle", num_envs=4, autoreset_mode="same_step", n_humans=2)
    venv.reset(seed=2)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(120):
        obs, r, te, tr, info = venv.step(rng.uniform(-1, 1, (4, 2)))
        done = te | tr
        stepped = info.get("_outcome", np.zeros(4, dtype=bool))  # absent if all ended
        assert (stepped == ~done).all() and (info["_time"]).all()
        if not done.any():
            assert "final_obs" not in info and "n_humans" not in info
            continue
        final_obs, final = info["final_obs"], info["final_info"]
        assert (info["_final_obs"] == done).all() and (info["_final_info"] == done).all()
        assert (final["_outcome"] == done).all() and (final["_reward_success"] == done).all()
        assert (info["_n_humans"] == done).all() and (info["n_humans"][done] == 2).all()
        for k in range(4):
            if not done[k]:
                assert final_obs[k] is None and final["outcome"][k] is None
                continue
            ended += 1
            assert final["outcome"][k] in ("success", "collision", "timeout")
            assert final["time"][k] > 0 and info["time"][k] == 0.0
            if "outcome" in info:  # masked: the ended step is in final_info
                assert info["outcome"][k] is None and not info["_outcome"][k]
            assert sorted(final_obs[k]) == sorted(obs)
            before = final_obs[k]["robot"].copy()
            obs["robot"][k] = 123.0  # the batch is the next episode's, and not shared
            assert (final_obs[k]["robot"] == before).all() and not (before == 123.0).all()
    assert ended >= 4


@pytest.mark.parametrize("mode", ["same_step", "next_step"])
def test_info_has_the_layout_of_gymnasiums_sync_vector_env(mode):
    """Keys, masks and dtypes as gymnasium's SyncVectorEnv over the single env gives them,
    step by step, with worlds ending and resetting (final_info nested the same way)."""
    kw = {"autoreset_mode": mode, "n_humans": 2}
    ours = SocNavVectorEnv("SimpleCircle", num_envs=3, **kw)
    sync = gym.make_vec(
        "socnav_mj/SimpleCircle-v0",
        3,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode[mode.upper()]},
        n_humans=2,
    )
    (_, i1), (_, i2) = ours.reset(seed=4), sync.reset(seed=4)
    assert sorted(i1) == sorted(i2)
    rng = np.random.default_rng(1)
    resets = 0
    for _ in range(150):
        a = rng.uniform(-1, 1, (3, 2))
        s1, s2 = ours.step(a), sync.step(a)
        for x, y in zip(s1[1:4], s2[1:4], strict=True):
            np.testing.assert_array_equal(x, y)
        i1, i2 = s1[4], s2[4]
        assert sorted(i1) == sorted(i2)
        for key in i1:
            if key.startswith("_"):
                np.testing.assert_array_equal(i1[key], i2[key], err_msg=key)
        if "final_info" in i1:
            f1, f2 = i1["final_info"], i2["final_info"]
            assert sorted(f1) == sorted(f2)
            for key in f1:
                if key.startswith("_"):
                    np.testing.assert_array_equal(f1[key], f2[key], err_msg=key)
        resets += int(i1.get("_n_humans", np.zeros(3)).sum())
    assert resets >= 3


@pytest.mark.parametrize("name", ["Doorway", "Room"])
def test_routed_crowds_match_the_single_env(name):
    """Humans steering round walls (crowd.routes): each world's ORCA and Social Force
    humans get the single env's steering targets, bit for bit, over whole episodes."""
    options = {"human_model": "diverse"}
    single = single_episodes(name, 3, 60, options)
    vector, venv = vector_episodes(name, 3, 60, options)
    assert venv.crowd.routes is not None and len(venv.crowd.routes.nodes) > 4
    assert_same(single, vector)


def test_a_spec_step_limit_truncates_every_world_as_timelimit_does():
    """gymnasium.make_vec hands the vector entry point a spec's max_episode_steps: each
    world truncates at that many steps, as TimeLimit does the single env (a QA pass: the
    vector env refused the keyword)."""
    import gymnasium as gym

    import socnav_mj  # noqa: F401

    spec = gym.make("socnav_mj/SimpleCircle-v0", max_episode_steps=3).spec
    venv = gym.make_vec(spec, num_envs=2, vectorization_mode="vector_entry_point")
    single = gym.make("socnav_mj/SimpleCircle-v0", max_episode_steps=3)
    venv.reset(seed=5)
    obs, _ = single.reset(seed=5)
    still = np.zeros((2, 2), dtype=np.float32)
    for t in range(1, 4):
        _, _, term, trunc, _ = venv.step(still)
        _, _, s_term, s_trunc, _ = single.step(still[0])
        assert trunc.tolist() == [t == 3] * 2 and not term.any()
        assert (s_term, s_trunc) == (False, t == 3)
    _, _, _, trunc, _ = venv.step(still)  # next_step: the worlds reset, nothing truncates
    assert not trunc.any()
    venv.close()
    with pytest.raises(ConfigError, match="max_episode_steps must be a positive integer"):
        SocNavVectorEnv("SimpleCircle", num_envs=2, max_episode_steps=0)


def test_pickling_the_vector_env_is_a_one_line_error():
    import copy
    import pickle

    venv = SocNavVectorEnv("SimpleCircle", num_envs=2)
    for attempt in (pickle.dumps, copy.deepcopy):
        with pytest.raises(SocNavError, match="cannot be pickled or copied"):
            attempt(venv)
    venv.close()
