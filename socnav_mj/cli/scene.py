"""``socnav-scene``: create, edit, list and preview scenes without writing Python.

    socnav-scene new my_scene.xml --from corridor          # a copy of a packaged scene
    socnav-scene new hall.xml                               # an empty floor
    socnav-scene add-wall hall.xml --name north --from -5 3 --to 5 3 [--thickness 0.2]
    socnav-scene add-box hall.xml --name table --at 1 1 --half 0.6 0.4 [--yaw 0.3]
    socnav-scene add-cylinder hall.xml --name pillar --at -2 0 --radius 0.3
    socnav-scene move hall.xml --name table --at 2 1 [--yaw 0]
    socnav-scene remove hall.xml --name table
    socnav-scene list hall.xml
    socnav-scene preview hall.xml --out hall.png

Every edit rewrites the file atomically and re-validates the scene; a bad option or value
is a one-line error before anything is written. Use a scene in an env with
``gymnasium.make(ID, scene="hall.xml")`` or ``--set scene=hall.xml``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path

from socnav_mj.cli.common import Parser, finite_float, one_line_errors, positive_float
from socnav_mj.errors import ConfigError, suggest
from socnav_mj.types import ObstacleKind

EMPTY = """<mujoco model="scene">
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="0" offsamples="0" numslices="20"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <worldbody>
    <geom name="floor" type="plane" size="30 30 0.1" rgba="0.9 0.9 0.9 1"/>
    <light name="sun" pos="0 0 20" dir="0.3 0.3 -1" directional="true" castshadow="false"/>
  </worldbody>
</mujoco>
"""


# the preview's formats: imageio picks its writer by the extension, so check it first
PREVIEW_SUFFIXES = (".png", ".jpg", ".jpeg")
NAME = re.compile(r"\w[\w.:-]{0,63}")


def obstacle_name(text: str) -> str:
    """argparse type for a new obstacle's name: ``list`` prints names in a column and
    ``move`` / ``remove`` take them back as options, so no spaces, control characters or
    leading dash."""
    if not NAME.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"invalid name {text!r}: use up to 64 letters, digits, '_', '.', ':' or '-', "
            "starting with a letter, digit or '_'"
        )
    return text


def yaw_degrees(text: str) -> float:
    """argparse type for --yaw: finite, and at most one turn either way (more is a typo)."""
    value = finite_float(text)
    if abs(value) > 360:
        raise argparse.ArgumentTypeError(f"invalid yaw {text!r}: give degrees in -360..360")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="socnav-scene", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    new = sub.add_parser("new", help="create a scene file")
    new.add_argument("file")
    new.add_argument(
        "--from",
        dest="template",
        help="a packaged scene (corridor, doorway, room) or a scene file's path",
    )
    new.add_argument("--overwrite", action="store_true")
    for name, helptext in (
        ("add-wall", "a wall segment"),
        ("add-box", "a box"),
        ("add-cylinder", "a vertical cylinder"),
        ("move", "move an obstacle"),
        ("remove", "delete an obstacle"),
    ):
        q = sub.add_parser(name, help=helptext)
        q.add_argument("file")
        q.add_argument(
            "--name", required=True, type=obstacle_name if name.startswith("add-") else str
        )
        if name == "add-wall":
            q.add_argument("--from", dest="start", nargs=2, type=finite_float, required=True)
            q.add_argument("--to", dest="end", nargs=2, type=finite_float, required=True)
            q.add_argument("--thickness", type=positive_float, default=0.2)
        if name in ("add-box", "add-cylinder", "move"):
            q.add_argument("--at", nargs=2, type=finite_float, required=True)
        if name == "add-box":
            q.add_argument("--half", nargs=2, type=positive_float, required=True)
        if name == "add-cylinder":
            q.add_argument("--radius", type=positive_float, required=True)
        if name in ("add-box", "move"):
            q.add_argument(
                "--yaw",
                type=yaw_degrees,
                default=None if name == "move" else 0.0,
                help="rotation about the vertical axis, degrees",
            )
    ls = sub.add_parser("list", help="list the obstacles")
    ls.add_argument("file")
    pv = sub.add_parser("preview", help="a top-down still PNG of the scene")
    pv.add_argument("file")
    pv.add_argument("--out", required=True, help=f"the image: {', '.join(PREVIEW_SUFFIXES)}")
    pv.add_argument("--size", default="640x480")
    return p


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    args = build_parser().parse_args(argv)
    from socnav_mj.files import check_writable_file, write_text_atomic
    from socnav_mj.world.scene import Scene, SceneError

    path = Path(args.file)
    if args.cmd == "new":
        text = _template_text(args.template) if args.template is not None else EMPTY
        try:
            Scene.from_string(text)  # validate before writing
        except SceneError as exc:
            raise SceneError(f"--from {args.template}: {exc}") from None
        check_writable_file(args.file, "scene file")  # the str: Path("") is "."
        if path.exists() and not args.overwrite:
            raise ConfigError(f"{path} exists: pass --overwrite to replace it")
        write_text_atomic(path, text)
        print(f"wrote {path}")
        return 0
    if args.cmd == "preview":
        from socnav_mj.recording.video import parse_size, scene_still

        w, h = parse_size(args.size)
    if args.cmd in ("list", "preview"):  # read only: a packaged name too, as --scene takes
        from socnav_mj.world.scene import scene_path

        path = scene_path(path)
    scene = Scene.load(path)
    if args.cmd == "list":
        for o in scene.obstacles():
            size = (
                f"half {o.half[0]:.2f} x {o.half[1]:.2f} m"
                if o.kind == ObstacleKind.BOX
                else f"radius {o.half[0]:.2f} m"
            )
            print(
                f"{o.name:16s} {o.kind:8s} at ({o.center[0]:.2f}, {o.center[1]:.2f}) "
                f"{size}, yaw {math.degrees(o.yaw):.0f} deg"
            )
        return 0
    if args.cmd == "preview":
        check_writable_file(args.out, "--out", PREVIEW_SUFFIXES)
        print(f"wrote {scene_still(scene, args.out, width=w, height=h)}")
        return 0
    check_writable_file(path, "scene file")  # the edit replaces it: prove that can work first
    if args.cmd == "add-wall":
        scene.add_wall(args.name, tuple(args.start), tuple(args.end), thickness=args.thickness)
    elif args.cmd == "add-box":
        scene.add_box(args.name, tuple(args.at), tuple(args.half), yaw=math.radians(args.yaw))
    elif args.cmd == "add-cylinder":
        scene.add_cylinder(args.name, tuple(args.at), args.radius)
    elif args.cmd == "move":
        yaw = None if args.yaw is None else math.radians(args.yaw)
        scene.move(args.name, tuple(args.at), yaw=yaw)
    elif args.cmd == "remove":
        scene.remove(args.name)
    scene.save(path)
    print(f"wrote {path}")
    return 0


def _template_text(name: str) -> str:
    """The text ``new --from`` copies: a packaged scene's name or a scene file's path; a name
    that is neither is an error that lists the packaged scenes."""
    from socnav_mj.world.scene import scene_path, scenes_dir

    p = scene_path(name)
    if p.is_file():
        try:
            return p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            raise ConfigError(f"--from {name}: cannot read {p} ({reason})") from None
    bare = Path(name)
    if not name or (bare.parent == Path(".") and bare.suffix in ("", ".xml") and not p.exists()):
        packaged = sorted(f.stem for f in scenes_dir().glob("*.xml"))
        raise ConfigError(
            f"unknown template {name!r}{suggest(bare.stem, packaged)}; "
            "--from also takes the path of a scene file"
        )
    what = "is not a file" if p.exists() else "does not exist"
    raise ConfigError(f"--from {name}: scene file {p} {what}")


if __name__ == "__main__":
    sys.exit(main())
