"""Scenes: MJCF files (or specs) with a floor and static obstacles, editable by name.

A scene is an ``mujoco.MjSpec``. Its static geoms in the worldbody are the
obstacles: boxes (walls are thin boxes) and vertical cylinders; the one plane
is the floor. Agents are never part of a scene: the world builder adds them.
Obstacles are extracted once from the compiled scene as plain geometry
(``Obstacle``) so crowd models, samplers and metrics can use them without MuJoCo.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import mujoco
import numpy as np

from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.obstacles import Obstacle
from socnav_mj.types import ObstacleKind

SUPPORTED = ("box", "cylinder")
_TYPE_NAMES = {
    mujoco.mjtGeom.mjGEOM_BOX: ObstacleKind.BOX.value,
    mujoco.mjtGeom.mjGEOM_CYLINDER: ObstacleKind.CYLINDER.value,
    mujoco.mjtGeom.mjGEOM_PLANE: "plane",
}
OBSTACLE_RGBA = (0.3, 0.28, 0.26, 1.0)
"""The packaged scenes' obstacle colour, given to the obstacles ``Scene`` adds (and by the
world builder to a scene's unstyled ones)."""
OBSTACLE_CONTYPE = 2
OBSTACLE_CONAFFINITY = 0
LIMIT = 1e3
"""The editing methods' bound on coordinates and sizes (m): MJCF keeps 6 significant digits,
so below it a file rounds a value by under half a millimetre (MuJoCo's writer also drops a
position's y and z beside an x of 1e12, and writes sizes under about 1e-15 as 0)."""
MIN_SIZE = 1e-3
"""The smallest size (m) the editing methods take: a half size, radius, thickness or length."""


def scenes_dir() -> Path:
    """The packaged example scenes (``assets/scenes`` in a checkout)."""
    import importlib.resources

    return Path(str(importlib.resources.files("socnav_mj.assets") / "scenes"))


def scene_path(name: str | os.PathLike) -> Path:
    """A scene file path; a bare name like 'corridor' or 'corridor.xml' means a packaged one."""
    p = Path(name)
    if p.exists() or p.parent != Path("."):
        return p
    packaged = scenes_dir() / (p.name if p.suffix else f"{p.name}.xml")
    return packaged if packaged.exists() else p


class SceneError(SocNavError):
    """A scene file that does not parse or cannot be used."""


class Scene:
    """An editable scene. Names identify obstacles; ``to_xml`` / ``save`` write MJCF."""

    def __init__(self, spec: mujoco.MjSpec, *, source: str = "<spec>") -> None:
        self.spec = spec
        self.source = source
        self.validate()

    # -- loading --------------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike) -> Scene:
        """A scene from an MJCF .xml file; a missing, foreign or broken file is a one-line
        SceneError."""
        p = Path(path)
        if not p.is_file():
            what = "is not a file" if p.exists() else "does not exist"
            raise SceneError(f"scene file {p} {what}")
        if p.suffix.lower() != ".xml":  # MuJoCo picks its decoder by the extension (and warns)
            raise SceneError(f"scene file {p} is not an MJCF .xml file")
        root = _root_tag(p)
        if root is not None and root != "mujoco":  # MuJoCo also reads URDF, as an empty scene
            raise SceneError(f"scene file {p} is not an MJCF file (its root element is <{root}>)")
        try:
            spec = mujoco.MjSpec.from_file(str(p))
        except ValueError as exc:
            raise SceneError(f"scene file {p} does not parse: {_first_line(exc)}") from None
        return cls(spec, source=str(p))

    @classmethod
    def from_string(cls, xml: str) -> Scene:
        try:
            return cls(mujoco.MjSpec.from_string(xml))
        except ValueError as exc:
            raise SceneError(f"scene XML does not parse: {_first_line(exc)}") from None

    @classmethod
    def coerce(cls, scene: Scene | mujoco.MjSpec | str | os.PathLike | None) -> Scene | None:
        """Accept a Scene, an MjSpec, a path, or None (the open arena)."""
        if scene is None or isinstance(scene, Scene):
            return scene
        if isinstance(scene, mujoco.MjSpec):
            return cls(scene)
        return cls.load(scene)

    # -- inspection -----------------------------------------------------------------------

    def _static_geoms(self) -> list:
        return [g for g in self.spec.worldbody.geoms]

    def validate(self) -> None:
        """Raise SceneError unless the scene has a floor, only supported, named obstacle
        geoms, and compiles (every edit calls this, so a bad edit never stays)."""
        self._check_bodies()
        planes = [g for g in self._static_geoms() if g.type == mujoco.mjtGeom.mjGEOM_PLANE]
        if not planes:
            raise SceneError(
                f"scene {self.source} has no floor: add "
                '<geom name="floor" type="plane" size="20 20 0.1"/> to its worldbody'
            )
        for g in self._static_geoms():
            kind = _TYPE_NAMES.get(g.type)
            if kind is None:
                raise SceneError(
                    f"scene {self.source}: geom {g.name or '(unnamed)'} has unsupported type "
                    f"{str(g.type).split('_')[-1].lower()}; obstacles may be {', '.join(SUPPORTED)}"
                )
            if kind != "plane" and not g.name:
                raise SceneError(
                    f"scene {self.source}: every obstacle needs a name "
                    f"(an unnamed {kind} was found)"
                )
        try:
            self.spec.compile()
        except ValueError as exc:
            raise SceneError(f"scene {self.source} does not compile: {_first_line(exc)}") from None
        self.obstacles()  # checks orientations

    def _check_bodies(self) -> None:
        """Obstacles are the worldbody's own geoms: a child body's geoms would collide in the
        physics yet be missing from the crowd's routes, the samplers and the observation,
        and a joint would make a body move, which a scene's obstacles never do."""
        for body in self.spec.bodies[1:]:
            name = body.name or "(unnamed)"
            if len(body.joints):
                raise SceneError(
                    f"scene {self.source}: body {name!r} has a joint; a scene holds static "
                    "obstacles only (no moving bodies)"
                )
            if len(body.geoms):
                raise SceneError(
                    f"scene {self.source}: body {name!r} holds geoms, which would not be "
                    "obstacles; put obstacle geoms in <worldbody> itself (a <frame> may "
                    "group them)"
                )

    def _posed(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The compiled scene with every element placed in the world (frames and static
        bodies applied)."""
        model = self.spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        return model, data

    def obstacles(self) -> list[Obstacle]:
        """The scene's obstacles as planar geometry (compiles a copy of the spec)."""
        model, data = self._posed()
        out = []
        for gid in range(model.ngeom):
            kind = _TYPE_NAMES.get(mujoco.mjtGeom(model.geom_type[gid]))
            if model.geom_bodyid[gid] != 0 or kind in (None, "plane"):
                continue
            xmat = data.geom_xmat[gid].reshape(3, 3)
            name = model.geom(gid).name
            if abs(xmat[2, 2]) < 1 - 1e-6:
                raise SceneError(
                    f"scene {self.source}: obstacle {name!r} is tilted; only rotations about "
                    "the vertical axis are supported"
                )
            size = model.geom_size[gid]
            half = (
                (float(size[0]), float(size[1]))
                if kind == ObstacleKind.BOX
                else (float(size[0]),) * 2
            )
            out.append(
                Obstacle(
                    name,
                    kind,
                    (float(data.geom_xpos[gid, 0]), float(data.geom_xpos[gid, 1])),
                    half,
                    float(math.atan2(xmat[1, 0], xmat[0, 0])),
                )
            )
        return out

    def names(self) -> list[str]:
        """The obstacles' names, in file order."""
        return [o.name for o in self.obstacles()]

    def site(self, name: str) -> np.ndarray | None:
        """(x, y) of a named site (e.g. robot_start) in the world, where its <frame> or
        static body puts it (compiles a copy of the spec), or None."""
        if not any(s.name == name for s in self.spec.sites):
            return None
        return np.array(self._posed()[1].site(name).xpos[:2], dtype=float)

    # -- editing --------------------------------------------------------------------------

    def _check_new(self, name: str) -> None:
        if not name:
            raise ConfigError("an obstacle needs a name")
        if any(g.name == name for g in self.spec.worldbody.geoms):
            raise ConfigError(f"scene already has a geom named {name!r}")

    def add_box(
        self,
        name: str,
        center: tuple[float, float],
        half: tuple[float, float],
        *,
        yaw: float = 0.0,
        height: float = 1.0,
    ) -> None:
        """A box obstacle; ``half`` are half side lengths (m), ``yaw`` in rad."""
        self._check_new(name)
        _check_coords(f"box {name!r}", "center", center)
        _check_sizes(f"box {name!r}", "half sizes", half)
        _check_yaw(f"box {name!r}", yaw)
        self._put_box(name, center, half, yaw, height)

    def _put_box(
        self,
        name: str,
        center: tuple[float, float],
        half: tuple[float, float],
        yaw: float,
        height: float,
    ) -> None:
        self.spec.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half[0], half[1], height / 2],
            pos=[center[0], center[1], height / 2],
            quat=[math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)],
            rgba=list(OBSTACLE_RGBA),
        )
        self.validate()

    def add_wall(
        self,
        name: str,
        start: tuple[float, float],
        end: tuple[float, float],
        *,
        thickness: float = 0.2,
        height: float = 1.0,
    ) -> None:
        """A wall segment from ``start`` to ``end`` (m): a thin box."""
        self._check_new(name)
        _check_coords(f"wall {name!r}", "start", start)
        _check_coords(f"wall {name!r}", "end", end)
        _check_sizes(f"wall {name!r}", "thickness", (thickness,))
        d = np.subtract(end, start)
        length = float(np.hypot(*d))
        if length < MIN_SIZE:
            raise ConfigError(
                f"wall {name!r} has {'zero length' if length == 0 else f'length {length:g} m'}: "
                f"its start and end must be at least {MIN_SIZE:g} m apart"
            )
        mid = (np.asarray(start) + np.asarray(end)) / 2
        self._put_box(
            name,
            (float(mid[0]), float(mid[1])),
            (length / 2, thickness / 2),
            float(math.atan2(d[1], d[0])),
            height,
        )

    def add_cylinder(
        self, name: str, center: tuple[float, float], radius: float, *, height: float = 1.0
    ) -> None:
        """Add an upright cylinder obstacle (m) named ``name`` at ``center``."""
        self._check_new(name)
        _check_coords(f"cylinder {name!r}", "center", center)
        _check_sizes(f"cylinder {name!r}", "radius", (radius,))
        self.spec.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[radius, height / 2, 0],
            pos=[center[0], center[1], height / 2],
            rgba=list(OBSTACLE_RGBA),
        )
        self.validate()

    def _geom(self, name: str):
        for g in self.spec.worldbody.geoms:
            if g.name == name and g.type != mujoco.mjtGeom.mjGEOM_PLANE:
                return g
        from socnav_mj.errors import suggest

        raise ConfigError(f"scene has no obstacle {name!r}{suggest(name, self.names())}")

    def remove(self, name: str) -> None:
        """Delete the obstacle ``name`` (an unknown name suggests the nearest)."""
        self.spec.delete(self._geom(name))
        self.validate()

    def move(self, name: str, center: tuple[float, float], *, yaw: float | None = None) -> None:
        """Put the obstacle ``name`` at ``center`` (m), turned to ``yaw`` (rad) if given."""
        g = self._geom(name)
        if not math.isnan(g.fromto[0]) or g.frame is not None:  # its pos is not its center
            how = "by its fromto" if g.frame is None else "inside a <frame>"
            raise ConfigError(
                f"obstacle {name!r} is placed {how} in {self.source}: edit the file to move it"
            )
        _check_coords(f"obstacle {name!r}", "center", center)
        if yaw is not None:
            _check_yaw(f"obstacle {name!r}", yaw)
        g.pos = [center[0], center[1], g.pos[2]]
        if yaw is not None:
            g.quat = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
            g.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # else a file's euler wins
        self.validate()

    def to_xml(self) -> str:
        """The scene as MJCF text (MuJoCo's writer: 6 significant digits)."""
        return self.spec.to_xml()

    def save(self, path: str | os.PathLike) -> Path:
        """Write the scene as MJCF, atomically, once its text is known to load back as the
        same obstacles (MuJoCo's writer rounds to 6 digits and can drop far-off values)."""
        from socnav_mj.files import write_text_atomic

        text = self.to_xml()
        self._check_written(text)
        return write_text_atomic(path, text)

    def _check_written(self, text: str) -> None:
        hint = (
            f"keep coordinates between -{LIMIT:g} and {LIMIT:g} m "
            f"and sizes of at least {MIN_SIZE:g} m"
        )
        try:
            spec = mujoco.MjSpec.from_string(text)
            spec.modelfiledir = self.spec.modelfiledir  # assets resolve as in the source
            back = Scene(spec, source=self.source).obstacles()
        except (ValueError, SceneError) as exc:
            raise SceneError(
                f"scene {self.source} would be written as a file that does not load "
                f"({_first_line(exc)}): {hint}"
            ) from None
        mine = self.obstacles()
        for a, b in zip(mine, back, strict=False):
            same = (
                (a.name, a.kind) == (b.name, b.kind)
                and np.allclose(a.center, b.center, rtol=1e-5, atol=1e-6)
                and np.allclose(a.half, b.half, rtol=1e-5, atol=1e-6)
                and abs(math.remainder(a.yaw - b.yaw, 2 * math.pi)) < 1e-4
            )
            if not same:
                raise SceneError(
                    f"scene {self.source}: obstacle {a.name!r} would not be written as it is "
                    f"(center {_numbers(a.center)}, half {_numbers(a.half)}): {hint}"
                )
        if len(mine) != len(back):
            raise SceneError(f"scene {self.source} would be written with obstacles missing")


def _check_coords(what: str, label: str, values: tuple[float, ...]) -> None:
    """Refuse NaN, infinities and far-off points before they reach the spec: MuJoCo compiles
    them, then writes a file that no longer loads or has lost coordinates."""
    if not all(math.isfinite(v) and abs(v) <= LIMIT for v in values):
        raise ConfigError(
            f"{what}: {label} {_numbers(values)} must be between -{LIMIT:g} and {LIMIT:g} m"
        )


def _check_sizes(what: str, label: str, values: tuple[float, ...]) -> None:
    if not all(math.isfinite(v) and MIN_SIZE <= v <= LIMIT for v in values):
        raise ConfigError(
            f"{what}: {label} {_numbers(values)} must be between {MIN_SIZE:g} and {LIMIT:g} m"
        )


def _check_yaw(what: str, yaw: float) -> None:
    if not math.isfinite(yaw):
        raise ConfigError(f"{what}: yaw {yaw} must be a finite angle")


def _numbers(values: tuple[float, ...]) -> str:
    text = ", ".join(f"{float(v):g}" for v in values)
    return text if len(values) == 1 else f"({text})"


def _root_tag(path: Path) -> str | None:
    """The name of a file's root XML element (None if it does not parse: MuJoCo's parser
    then says why)."""
    import xml.etree.ElementTree as ET

    try:
        for _, element in ET.iterparse(path, events=("start",)):
            return element.tag
    except ET.ParseError:
        return None
    return None


def _first_line(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    if len(text) > 1 and text[0].endswith(":"):  # "XML parse error 8:" says where next
        return f"{text[0]} {text[1]}"
    return text[0] if text else type(exc).__name__
