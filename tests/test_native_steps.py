"""The substeps in one compiled call (socnav_mj.world.native_steps) against the Python loop:
the same positions, contacts and events, bit for bit, single and vector worlds."""

import copy
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from socnav_mj.env_setup import resolve_env
from socnav_mj.scenarios import sample
from socnav_mj.sim import Simulator, VectorSimulator
from socnav_mj.world import native_steps
from socnav_mj.world.builder import build_vector_world, build_world

pytestmark = pytest.mark.skipif(
    not native_steps.available(), reason=f"native steps off: {native_steps.unavailable_reason()}"
)


def _same_events(a, b) -> None:
    """Two steps' events (PhysicsEvents or VectorEvents) hold the same values."""
    assert a.trace.tobytes() == b.trace.tobytes()
    for field in ("robot_human_contact", "robot_obstacle_contact"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    pairs = (a.human_pairs, b.human_pairs)
    if isinstance(pairs[0], list):  # per world
        assert len(pairs[0]) == len(pairs[1])
        assert all(np.array_equal(p, q) for p, q in zip(*pairs, strict=True))
    else:
        assert np.array_equal(*pairs)


def _layouts(name: str, n: int, seed: int):
    cfg, scene = resolve_env(name)
    obstacles = scene.obstacles() if scene is not None else []
    rng = np.random.default_rng(seed)
    return cfg, scene, [sample(rng, cfg.scenario, obstacles) for _ in range(n)]


@pytest.mark.parametrize("name", ["DenseSquare", "SimpleCircle", "Room"])
def test_single_world_steps_natively_as_in_python(name):
    """Two copies of a world, one stepped natively and one through the Python loop, under
    the same random setpoints: every control step's trace and events are the same, with
    robot-human, human-human and wall contacts among them."""
    cfg, scene, scenarios = _layouts(name, 6, 3)
    kw = {"arena": scene.spec} if scene is not None else {}
    worlds = [build_world(cfg.capacity, cfg.physics, **kw) for _ in range(2)]
    sims = [Simulator(w) for w in worlds]
    assert sims[0]._native is not None
    sims[1]._native = None  # the Python loop
    rng = np.random.default_rng(0)
    seen = {"robot_human": 0, "pairs": 0, "samples_with_contacts": 0}
    for sc in scenarios:
        layout = sc.agent_layout(cfg.capacity + 1)
        for w in worlds:
            w.state.reset(*layout)
        for _ in range(30):
            setpoints = rng.normal(0.0, 1.2, (cfg.capacity + 1, 2))
            native, python = (s.step(setpoints) for s in sims)
            _same_events(native, python)
            seen["robot_human"] += native.robot_human_contact
            seen["pairs"] += len(native.human_pairs)
        assert worlds[0].data.qvel.tobytes() == worlds[1].data.qvel.tobytes()
    assert seen["pairs"] > 0 and (seen["robot_human"] > 0 or name == "Room")


@pytest.mark.parametrize("name", ["DenseSquare", "Corridor"])
def test_vector_world_steps_natively_as_in_python(name):
    """The same for 8 worlds in one model, crowded enough that a step's contacts outgrow
    the native buffers (their growth path)."""
    cfg, scene, scenarios = _layouts(name, 8, 5)
    kw = {"arena": scene.spec} if scene is not None else {}
    worlds = [build_vector_world(8, cfg.capacity, cfg.physics, **kw) for _ in range(2)]
    sims = [VectorSimulator(w) for w in worlds]
    sims[1]._native = None
    for w in worlds:
        for k, sc in enumerate(scenarios):
            w.state.reset_world(k, *sc.agent_layout(cfg.capacity + 1))
    rng = np.random.default_rng(1)
    for _ in range(25):
        setpoints = rng.normal(0.0, 1.5, worlds[0].state.ctrl.shape)
        _same_events(*(s.step(setpoints) for s in sims))
    assert len(sims[0]._native.touching) > 64  # grown past its first size


def test_a_crowded_arena_steps_in_python(monkeypatch):
    """Past the arena headroom the native path declines and the Python loop steps (the
    binding turns MuJoCo errors into exceptions; a native call could not)."""
    world = build_world(2, resolve_env("SimpleCircle")[0].physics)
    sim = Simulator(world)
    called = []
    monkeypatch.setattr(type(sim._native), "run", lambda *a: called.append(1) or 0)
    sim.step(np.zeros((3, 2)))
    assert called == [1]
    monkeypatch.setattr(native_steps, "ARENA_HEADROOM", 0.0)
    before = world.data.time
    sim.step(np.zeros((3, 2)))
    assert called == [1] and world.data.time > before  # stepped, not natively


def test_a_copy_steps_its_own_data():
    """A deep copy of a MjData with its native steps binds them to the copied MjData:
    stepping the copy leaves the original where it was."""
    world = build_world(2, resolve_env("SimpleCircle")[0].physics)
    steps = native_steps.native_steps(world.model, world.data)
    world.data.qvel[:] = 1.0
    data, twin = copy.deepcopy((world.data, steps))
    assert twin._data is data and twin._model is not None
    before = world.data.qpos.copy()
    trace = np.zeros((3, len(world.data.qpos)))
    twin.run(1, 2, data.qpos, trace)
    assert np.array_equal(world.data.qpos, before) and not np.array_equal(data.qpos, before)
    assert np.array_equal(trace[2], data.qpos)


@pytest.mark.parametrize("env", ["SOCNAV_MUJOCO_NATIVE=0", "NUMBA_DISABLE_JIT=1"])
def test_native_steps_can_be_switched_off(env):
    key, value = env.split("=")
    code = (
        "from socnav_mj.world import native_steps as n; "
        "print(n.available(), n.unavailable_reason())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True,
        env={**__import__("os").environ, key: value},
    ).stdout  # fmt: skip
    assert out.startswith("False") and key in out


def test_the_probe_layout_reads_mjdata():
    """The learnt offsets read this MjData's ncon and contacts."""
    layout = native_steps._native()[0]
    cfg = resolve_env("DenseSquare")[0]
    world = build_world(3, cfg.physics)
    world.state.reset(
        np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0], [5.5, 5.0]]),
        np.full(4, 0.3),
        np.ones(4, bool),
    )
    mujoco.mj_forward(world.model, world.data)
    assert world.data.ncon >= 2
    import ctypes

    ncon = ctypes.c_int32.from_address(world.data._address + layout.ncon).value
    assert ncon == world.data.ncon
    steps = native_steps.NativeSteps(world.model, world.data, layout)
    n = world.data.ncon
    assert np.array_equal(steps._geom[:n], world.data.contact.geom)
    assert np.array_equal(steps._dist[:n], world.data.contact.dist)
