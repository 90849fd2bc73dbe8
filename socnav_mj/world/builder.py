"""Build the MuJoCo model of a crowd world with ``mujoco.MjSpec``.

The static look (floor, light, cameras) comes from ``assets/arena.xml``; the
robot and ``n_max`` humans are added in code. Each agent is a body on two
slide joints (x, y) under velocity control, with a vertical capsule for contacts
and a cylinder for looks. Structure is compiled once per layout; per-episode
changes (positions, radii, which humans take part) are state.

Physics choices (tested in tests/test_physics.py):

* Velocity control kv (u - v) for a setpoint u, as a velocity actuator applies it,
  but built as the joint's damping kv plus the applied force kv u
  (socnav_mj.world.state.VelocityDrive): the same two terms, so the same floats,
  without MuJoCo's actuator stages (a sixth of an ``mj_step``;
  ``actuated=True`` builds SPEC's actuators, bench/bench_actuation.py).
* ``implicitfast`` integrates that damping implicitly, so a stiff drive is
  stable at a large step: one substep shrinks the tracking error by 1 / (1 + a)
  with a = timestep / tau, whatever tau.
* tau = m / kv = 0.02 s and timestep 0.025 s (10 substeps per 0.25 s control
  step): after 0.1 s (4 substeps) the error is (1 / 2.25)^4 = 3.9 %, so a free
  body reaches >= 95 % of a new setpoint within 0.1 s. A 0.05 s step would
  need tau <= 0.011 s and penetrates deeper in contacts; 0.025 s keeps
  contact penetration to millimetres at 1.5 m/s closing speeds.
* Robot-human contacts use margin 0, so such a contact (a collision) means the
  bodies really touch. Being discrete, a contact is found one substep after
  first overlap: at impact, the robot overlaps a human by up to closing speed x
  timestep (2.5 cm at 1 m/s); the solver then separates them to millimetres.
* Contacts are capsule-capsule (same planar geometry as cylinders, ~5x
  cheaper) and frictionless (condim 1): agents have no yaw joint, and
  tangential friction between upright bodies would only add stiffness.
* Two humans touch with margin ``physics.human_margin`` (8 cm): the solver starts
  separating them before they touch, so fast meetings no longer overlap (up to ~8 cm
  with margin 0) (bench/human_overlap.py). Robot-human contacts keep margin 0. How
  (``HumanContacts``): in open scenes signed capsule margins (humans +4 cm, the robot
  -4 cm: MuJoCo adds them), with obstacles explicit pairs (a vector world: a shell per
  human, ``_add_shell``); the same contacts each way.
* Bits: robot contype 1 / conaffinity 2, humans 4 / 3 (4 / 7 with signed margins, so
  that humans touch humans), walls 2 / 0, floor 0 / 0: the robot touches humans and
  walls, humans touch walls, nothing touches the floor; shells are 8 / 8 and touch only
  shells.
"""

from __future__ import annotations

import enum
import importlib.resources
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from socnav_mj.config import AGENT_RADIUS, PhysicsConfig
from socnav_mj.errors import ConfigError
from socnav_mj.world.handles import COLLIDER, HUMAN, NOT_AGENT, ROBOT, SHELL, VISUAL, Handles
from socnav_mj.world.scene import OBSTACLE_CONAFFINITY, OBSTACLE_CONTYPE, OBSTACLE_RGBA
from socnav_mj.world.state import (
    HUMAN_CONAFFINITY,
    HUMAN_CONTYPE,
    ROBOT_CONAFFINITY,
    ROBOT_CONTYPE,
    SHELL_CONAFFINITY,
    SHELL_CONTYPE,
    AgentState,
    VectorState,
)

# MuJoCo appends warnings to MUJOCO_LOG.TXT in the working directory by default;
# a library must not litter the user's folders (errors are raised instead).
_log = mujoco.MjLogConfig.get()
_log.logto_file = False
_log.set()

ROBOT_RGBA = (0.95, 0.78, 0.1, 1.0)
HUMAN_RGBA = (0.25, 0.45, 0.85, 1.0)
COLLIDER_GROUP = 3  # hidden in the default renderer


class HumanContacts(enum.Enum):
    """How two humans make contacts within ``physics.human_margin`` of each other while the
    robot's contacts with humans keep margin 0 (MuJoCo adds two geoms' margins).

    SIGNED: the humans' capsules carry margin m / 2, the robot's -m / 2, and humans touch
    humans through their contact bits: the sums are m and 0 exactly (halving and doubling
    are exact). Open scenes only: a wall's margin would add to both. No per-pair work, so
    the default without obstacles (the explicit pairs' contacts, tests/test_vector.py, and
    episodes bit for bit, bench/episode_digest.py; bench/bench_shells.py).
    PAIRS: an explicit MuJoCo pair per two humans, each tested every physics step (~28 ns
    a pair: 190 with 20 humans); the single world's default with obstacles.
    SHELLS: a transparent twin capsule per human with margin m / 2 that touches only
    shells (``_add_shell``); a vector world's default with obstacles (its N worlds of pairs
    would cost a third of an ``mj_step``).
    """

    SIGNED = "signed"
    PAIRS = "pairs"
    SHELLS = "shells"


def arena_path() -> Path:
    """Path of the packaged arena MJCF (also ``assets/arena.xml`` in a checkout)."""
    return Path(str(importlib.resources.files("socnav_mj.assets") / "arena.xml"))


@dataclass
class World:
    """A compiled model with its data, resolved ids and agent-state views."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    handles: Handles
    state: AgentState
    n_substeps: int
    sample_stride: int = 1
    """Physics steps per trace sample (socnav_mj.sim)."""


def _add_agent(
    spec: mujoco.MjSpec,
    name: str,
    mass: float,
    rgba: tuple,
    bits: tuple,
    cfg: PhysicsConfig,
    *,
    visual: bool = True,
    actuated: bool = False,
    margin: float = 0.0,
) -> None:
    half = cfg.agent_height / 2
    body = spec.worldbody.add_body(name=name, pos=[0, 0, half])
    body.explicitinertial = True
    body.mass = mass
    body.inertia = [mass * 0.1, mass * 0.1, mass * 0.1]
    for axis, suffix in (([1, 0, 0], "_x"), ([0, 1, 0], "_y")):
        body.add_joint(name=name + suffix, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    body.add_geom(
        name=name + COLLIDER,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=_capsule_size(cfg),
        contype=bits[0],
        conaffinity=bits[1],
        condim=1,
        margin=margin,
        group=COLLIDER_GROUP,
        rgba=[1, 0, 0, 0.3],
    )
    if visual:
        _add_visual(body, name + VISUAL, half, rgba)
    kv = mass / cfg.actuator_time_constant
    for suffix in ("_x", "_y"):
        if not actuated:  # the actuator's -kv v as damping; state.VelocityDrive adds kv u
            spec.joint(name + suffix).damping = [kv, 0.0, 0.0]
            continue
        act = spec.add_actuator(
            name=name + "_v" + suffix[1], target=name + suffix, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.set_to_velocity(kv=kv)


def _capsule_size(cfg: PhysicsConfig) -> list[float]:
    """A contact capsule at the default radius (set_radii resizes it per episode): its end
    caps stay inside the cylinder's height, so only the flanks ever touch."""
    return [AGENT_RADIUS, cfg.agent_height / 2 - AGENT_RADIUS, 0]


def _add_visual(body: mujoco.MjsBody, name: str, half: float, rgba: tuple) -> None:
    """The cylinder that renders an agent (no contacts, no mass: the body's inertia is
    explicit)."""
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.3, half, 0],
        contype=0,
        conaffinity=0,
        rgba=list(rgba),
        group=0,
    )


def prepare_scene_geoms(spec: mujoco.MjSpec, margin: float = 0.05) -> int:
    """Floor never collides; every other static geom is an obstacle that agents touch,
    with contact ``margin`` (``physics.wall_margin``: the solver starts braking an agent
    that far from the surface; at 0.025 s steps 5 cm keep 1.5 m/s impacts from
    overlapping, 2 cm let them overlap by 2 cm, tests/test_scenes.py).
    Returns the number of obstacles."""
    obstacles = 0
    for g in spec.worldbody.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
            g.contype, g.conaffinity = 0, 0
        else:
            g.contype, g.conaffinity, g.condim = OBSTACLE_CONTYPE, OBSTACLE_CONAFFINITY, 1
            g.margin = margin
            obstacles += 1
    if obstacles:
        # MuJoCo's BVH midphase over the world body's many static geoms cost more than it
        # saved here (20 walls: 16.7 -> 7.6 us per mj_step with it off; bench_scene.py).
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    glob = spec.visual.global_
    glob.offwidth, glob.offheight = max(glob.offwidth, 1920), max(glob.offheight, 1080)
    return obstacles


UNSTYLED_RGBA = (0.5, 0.5, 0.5, 1.0)
"""MuJoCo's default geom colour: a geom left at it, with no material, styles nothing."""


def give_arena_look(spec: mujoco.MjSpec) -> None:
    """Give what a scene leaves unstyled the arena's look: its light and headlight, its
    checker floor, the packaged scenes' dark obstacles. Why: a hand-written scene (a plane
    and boxes) otherwise renders MuJoCo's grey boxes on a grey floor under a dim light, its
    walls invisible. Only colours and lights change, never the physics."""
    arena = mujoco.MjSpec.from_file(str(arena_path()))
    head, blank = spec.visual.headlight, mujoco.MjSpec().visual.headlight
    keys = ("ambient", "diffuse", "specular")
    if all(np.array_equal(getattr(head, k), getattr(blank, k)) for k in keys):
        for k in keys:
            setattr(head, k, getattr(arena.visual.headlight, k))
    if not spec.lights:
        sun = arena.worldbody.lights[0]
        spec.worldbody.add_light(
            name=_free_name(spec, "socnav_sun"),
            type=sun.type,
            pos=sun.pos,
            dir=sun.dir,
            castshadow=False,
            diffuse=sun.diffuse,
            specular=sun.specular,
        )
    floor_material = None
    for g in spec.geoms:
        if g.material or not np.array_equal(g.rgba, UNSTYLED_RGBA):
            continue
        if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
            floor_material = floor_material or _add_floor_material(spec, arena)
            g.material, g.rgba = floor_material, [1.0, 1.0, 1.0, 1.0]
        else:
            g.rgba = list(OBSTACLE_RGBA)


def _add_floor_material(spec: mujoco.MjSpec, arena: mujoco.MjSpec) -> str:
    """The arena's checker texture and floor material, under names the scene leaves free."""
    grid, floor = arena.textures[0], arena.materials[0]
    texture = spec.add_texture(
        name=_free_name(spec, "socnav_grid"),
        type=grid.type,
        builtin=grid.builtin,
        rgb1=grid.rgb1,
        rgb2=grid.rgb2,
        width=grid.width,
        height=grid.height,
    )
    material = spec.add_material(
        name=_free_name(spec, "socnav_floor"),
        texrepeat=floor.texrepeat,
        texuniform=floor.texuniform,
        reflectance=floor.reflectance,
    )
    material.textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = texture.name
    return material.name


def _free_name(spec: mujoco.MjSpec, base: str) -> str:
    taken = {x.name for x in list(spec.textures) + list(spec.materials) + list(spec.lights)}
    name, i = base, 1
    while name in taken:
        name, i = f"{base}_{i}", i + 1
    return name


def build_spec(
    n_max: int,
    cfg: PhysicsConfig,
    *,
    arena: mujoco.MjSpec | None = None,
    actuated: bool = False,
    human_contacts: HumanContacts | None = None,
) -> mujoco.MjSpec:
    """Arena (or a scene, copied) plus one robot and ``n_max`` humans, robot first;
    ``actuated``: SPEC's velocity actuators instead of damping plus applied forces;
    ``human_contacts``: default SIGNED in open scenes, PAIRS with obstacles."""
    cfg.validate()
    spec = arena.copy() if arena is not None else mujoco.MjSpec.from_file(str(arena_path()))
    if arena is not None:
        give_arena_look(spec)
    walls = prepare_scene_geoms(spec, cfg.wall_margin) > 0
    _set_options(spec, cfg, walls=walls)
    contacts = _human_contacts(human_contacts, walls, HumanContacts.PAIRS)
    _add_crowd(spec, n_max, cfg, contacts, actuated=actuated)
    return spec


def _human_contacts(
    asked: HumanContacts | None, walls: bool, with_walls: HumanContacts
) -> HumanContacts:
    """The asked mode, or the default (SIGNED in open scenes, ``with_walls`` otherwise)."""
    if asked is None:
        return with_walls if walls else HumanContacts.SIGNED
    if asked == HumanContacts.SIGNED and walls:
        raise ConfigError(
            "human_contacts=SIGNED needs a scene without obstacles (a wall's margin would "
            "add to the robot's and the humans' signed margins); use PAIRS or SHELLS"
        )
    return asked


def _set_options(spec: mujoco.MjSpec, cfg: PhysicsConfig, *, walls: bool) -> None:
    spec.option.timestep = cfg.step_for(walls=walls)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def _add_crowd(
    spec: mujoco.MjSpec,
    n_max: int,
    cfg: PhysicsConfig,
    contacts: HumanContacts,
    *,
    visual: bool = True,
    actuated: bool = False,
) -> None:
    signed = contacts == HumanContacts.SIGNED
    half = cfg.human_margin / 2 if signed else 0.0
    robot_bits = (ROBOT_CONTYPE, ROBOT_CONAFFINITY)
    agent = {"visual": visual, "actuated": actuated}
    _add_agent(spec, ROBOT, cfg.robot_mass, ROBOT_RGBA, robot_bits, cfg, **agent, margin=-half)
    humans = [HUMAN.format(i) for i in range(n_max)]
    # SIGNED: humans also touch humans through their bits (the margins sum to human_margin)
    human_bits = (HUMAN_CONTYPE, HUMAN_CONAFFINITY | (HUMAN_CONTYPE if signed else 0))
    for name in humans:
        _add_agent(spec, name, cfg.human_mass, HUMAN_RGBA, human_bits, cfg, **agent, margin=half)
        if contacts == HumanContacts.SHELLS:
            _add_shell(spec.body(name), name, cfg)
    if contacts == HumanContacts.PAIRS:
        # Two humans collide through explicit pairs: a pair's margin is its own (geom
        # margins would also widen robot-human and wall contacts), and the contact bits
        # exclude them.
        for i, a in enumerate(humans):
            for b in humans[i + 1 :]:
                pair = spec.add_pair(geomname1=a + COLLIDER, geomname2=b + COLLIDER)
                pair.condim, pair.margin = 1, cfg.human_margin


def _add_shell(body: mujoco.MjsBody, name: str, cfg: PhysicsConfig) -> None:
    """A second capsule, the collider's twin, that touches only other humans' shells, with
    half the human margin: MuJoCo adds the two geoms' margins, so two shells make the
    contacts of the humans' explicit pair (same geometry, margin, condim; the default
    solref and solimp mix to themselves). Fully transparent, so rays skip it.

    Why: MuJoCo tests every explicit pair each physics step (~28 ns a pair); 32 worlds of
    20 humans hold 6,080 pairs, a third of an ``mj_step``, while the broad phase finds the
    few shells that come close in half the time (``python bench/bench_shells.py``)."""
    body.add_geom(
        name=name + SHELL,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=_capsule_size(cfg),
        contype=SHELL_CONTYPE,
        conaffinity=SHELL_CONAFFINITY,
        condim=1,
        margin=cfg.human_margin / 2,
        group=COLLIDER_GROUP,
        rgba=[1, 0, 0, 0],
    )


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise ConfigError(f"MuJoCo could not compile the scene: {exc}".replace("\n", " ")) from None


def build_world(
    n_max: int,
    cfg: PhysicsConfig,
    *,
    arena: mujoco.MjSpec | None = None,
    actuated: bool = False,
    human_contacts: HumanContacts | None = None,
) -> World:
    """Compile a world with capacity for ``n_max`` humans (``actuated``, ``human_contacts``:
    as build_spec)."""
    spec = build_spec(n_max, cfg, arena=arena, actuated=actuated, human_contacts=human_contacts)
    model = _compile(spec)
    data = mujoco.MjData(model)
    handles = Handles.resolve(model, n_max)
    state = AgentState(model, data, handles)
    state.reset(
        np.zeros((handles.n_agents, 2)),
        np.full(handles.n_agents, AGENT_RADIUS),
        np.zeros(handles.n_agents, dtype=bool),
    )
    ts = model.opt.timestep
    return World(
        spec, model, data, handles, state, round(cfg.control_dt / ts), cfg.sample_stride(ts)
    )


WORLD_SPACING = 100.0
"""Metres between neighbouring worlds of a vector world: far beyond any contact margin,
lidar range or scenario extent (inactive agents, parked 500 m out, take no contacts)."""


OBSTACLE = "obstacle{}"
"""Name (after the world's prefix; the obstacle's index) of the static body holding one of
a vector world's obstacles. MuJoCo's broad phase pairs the world body's geoms with every
body of the model and then tests each geom against the body's, so walls left there would
be tested against all N worlds' agents (at N = 32 a walled vector world stepped no faster
than 32 single ones); a static body per obstacle enters the sweep with its own bounds,
which keeps each agent's tests to the obstacles near it (bench/bench_obstacle_body.py).
Each body sits at its world's origin, so the obstacle keeps its place and floats."""


def world_prefix(k: int) -> str:
    return f"w{k}/"


@dataclass
class VectorWorld:
    """N worlds of the same layout in one compiled model, stepped together.

    World k is a copy of ``build_world``'s agents (and of the scene's obstacles) attached
    at ``origins[k]``, without the visual cylinders (they take no part in the physics, and
    nothing renders a vector world; rays hit the same-sized capsules). Its joints measure
    positions from that origin, so world-local coordinates (``state.pos``) are the single
    world's. World 0 sits at the origin.
    """

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    handles: list[Handles]
    state: VectorState
    origins: np.ndarray
    n_substeps: int
    sample_stride: int
    geom_world: np.ndarray
    """(ngeom,) world index of each agent's contact geom, -1 for the rest (every contact
    that matters holds an agent geom, and contacts never cross worlds)."""
    geom_agent: np.ndarray
    """(ngeom,) agent index within its world, NOT_AGENT for non-agent geoms."""

    @property
    def n_worlds(self) -> int:
        return len(self.handles)


def _obstacles_only(scene: mujoco.MjSpec, margin: float) -> mujoco.MjSpec:
    """A copy of a scene without its floor, lights and cameras (the parent has those), its
    obstacles prepared (``prepare_scene_geoms``)."""
    spec = scene.copy()
    for g in list(spec.worldbody.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
            spec.delete(g)
    for item in list(spec.worldbody.lights) + list(spec.worldbody.cameras):
        spec.delete(item)
    prepare_scene_geoms(spec, margin)
    return spec


def _one_obstacle_each(scene: mujoco.MjSpec, margin: float) -> list[mujoco.MjSpec]:
    """One spec per obstacle of ``scene``: ``_obstacles_only``'s copy less everything but
    that geom (its attributes as the scene gives them, defaults included); only the first
    keeps the scene's assets, which the others' references find once attached."""
    obstacles = _obstacles_only(scene, margin)
    out = []
    for i in range(len(obstacles.worldbody.geoms)):
        spec = obstacles.copy()
        body = spec.worldbody
        for k, f in enumerate(body.frames):  # names tell frames apart; unique per copy
            f.name = f"{f.name or 'frame'}~{k}~{i}"
        chain, frame = set(), body.geoms[i].frame  # the <frame>s placing the kept geom stay
        while frame is not None:
            chain.add(frame.name)
            frame = frame.frame
        for j, g in enumerate(list(body.geoms)):
            if j != i:
                spec.delete(g)
        others = [  # the outermost of the others: deleting a frame deletes what it holds
            f
            for f in body.frames
            if f.name not in chain and (f.frame is None or f.frame.name in chain)
        ]
        for item in list(body.sites) + list(body.bodies) + others:
            spec.delete(item)
        if i > 0:
            assets = spec.textures + spec.materials + spec.meshes + spec.hfields
            for asset in list(assets):
                spec.delete(asset)
        out.append(spec)
    return out


def build_vector_world(
    n_worlds: int,
    n_max: int,
    cfg: PhysicsConfig,
    *,
    arena: mujoco.MjSpec | None = None,
    spacing: float = WORLD_SPACING,
    human_contacts: HumanContacts | None = None,
    grid: bool = False,
    actuated: bool = False,
    obstacle_bodies: bool = True,
) -> VectorWorld:
    """Compile ``n_worlds`` copies of ``build_world(n_max, cfg, arena=arena)`` into one
    model, in a row along x ``spacing`` apart. Contacts stay within a world: worlds are far
    apart and only shells touch shells. A row, not a square grid: MuJoCo's broadphase sweeps
    along the main axis of all geoms' spread, and in a row no two worlds overlap along it
    (``grid=True``, the earlier layout, puts a column's worlds into one sweep: a third more
    collision time, bench/bench_world_layout.py). ``actuated=True`` drives the agents by
    velocity actuators instead of damping and applied forces (the same floats;
    bench/bench_actuation.py). ``human_contacts``: default SIGNED in open scenes, SHELLS
    with obstacles (PAIRS lists each world's human pairs: the same contacts, slower;
    bench/bench_shells.py).
    Each obstacle of a world sits in a static body of its own (``OBSTACLE``);
    ``obstacle_bodies=False`` leaves them in the world body (the same floats, slower:
    bench/bench_obstacle_body.py)."""
    if n_worlds < 1:
        raise ConfigError(f"a vector world needs at least 1 world, got {n_worlds}")
    cfg.validate()
    parent = mujoco.MjSpec.from_file(str(arena_path()))
    prepare_scene_geoms(parent, cfg.wall_margin)
    parent.copy_during_attach = True  # each obstacle's spec is attached once per world
    obstacles = _one_obstacle_each(arena, cfg.wall_margin) if arena is not None else []
    walls = len(obstacles) > 0
    contacts = _human_contacts(human_contacts, walls, HumanContacts.SHELLS)
    cols = math.ceil(math.sqrt(n_worlds)) if grid else n_worlds
    origins = spacing * np.array([[k % cols, k // cols] for k in range(n_worlds)], dtype=float)
    for k, (x, y) in enumerate(origins):
        prefix = world_prefix(k)
        if walls and obstacle_bodies:  # a static body each (OBSTACLE: why)
            for i, single in enumerate(obstacles):
                holder = parent.worldbody.add_body(name=prefix + OBSTACLE.format(i), pos=[x, y, 0])
                parent.attach(single, prefix=prefix, frame=holder.add_frame())
        elif walls:
            frame = parent.worldbody.add_frame(pos=[x, y, 0])
            parent.attach(_obstacles_only(arena, cfg.wall_margin), prefix=prefix, frame=frame)
        crowd = mujoco.MjSpec()  # nothing renders a vector world: no visual cylinders
        _add_crowd(crowd, n_max, cfg, contacts, visual=False, actuated=actuated)
        parent.attach(crowd, prefix=prefix, frame=parent.worldbody.add_frame(pos=[x, y, 0]))
    # Off with or without walls: the midphase would bound a human's collider and shell by
    # boxes compiled at the default radius, missing contacts of larger humans (with one
    # collidable geom per body, the single world never reaches it).
    parent.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    _set_options(parent, cfg, walls=walls)
    model = _compile(parent)
    data = mujoco.MjData(model)
    handles = [Handles.resolve(model, n_max, world_prefix(k)) for k in range(n_worlds)]
    state = VectorState(model, data, handles)
    geom_world = np.full(model.ngeom, -1, dtype=np.int64)
    geom_agent = np.full(model.ngeom, NOT_AGENT, dtype=np.int64)
    for k, h in enumerate(handles):
        geom_world[h.collider_geoms] = k
        geom_agent[h.collider_geoms] = np.arange(h.n_agents)
        geom_world[h.shell_geoms] = k
        geom_agent[h.shell_geoms] = np.arange(1, 1 + len(h.shell_geoms))
    a = handles[0].n_agents
    for k in range(n_worlds):
        state.reset_world(k, np.zeros((a, 2)), np.full(a, AGENT_RADIUS), np.zeros(a, dtype=bool))
    mujoco.mj_forward(model, data)
    ts = model.opt.timestep
    return VectorWorld(
        parent,
        model,
        data,
        handles,
        state,
        origins,
        round(cfg.control_dt / ts),
        cfg.sample_stride(ts),
        geom_world,
        geom_agent,
    )
