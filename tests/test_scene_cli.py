"""socnav-scene: bad input is one ``error:`` line on stderr with exit status 2, given before
any work, and a failed command leaves the scene file byte for byte as it was."""

import math
import os

import pytest

from socnav_mj.cli.scene import main
from socnav_mj.errors import ConfigError
from socnav_mj.world.scene import Scene, SceneError, scene_path

BOX = ["--name", "b", "--at", "1", "1", "--half", "1", "1"]


@pytest.fixture
def hall(tmp_path, monkeypatch):
    """h.xml, an empty floor with one box 'table', in a fresh working directory."""
    monkeypatch.chdir(tmp_path)
    assert main(["new", "h.xml"]) == 0
    table = ["--name", "table", "--at", "1", "1", "--half", "0.5", "0.5"]
    assert main(["add-box", "h.xml", *table]) == 0
    return tmp_path / "h.xml"


def refused(capsys, argv: list[str], match: str) -> str:
    """Run the CLI, expecting exit 2 and one 'error: ...' line on stderr that holds match."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    out = capsys.readouterr()
    assert exit_.value.code == 2
    lines = out.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.err
    assert match in lines[0], lines[0]
    assert "wrote" not in out.out
    return lines[0]


@pytest.mark.parametrize(
    "argv,match",
    [
        # F1: a non-finite wall end wrote size="0 0 0", which no later command could load
        (["add-wall", "--name", "w", "--from", "inf", "0", "--to", "1", "0"], "'inf'"),
        (["add-wall", "--name", "w", "--from", "0", "0", "--to", "1e309", "0"], "'1e309'"),
        (["add-wall", "--name", "w", "--from", "nan", "0", "--to", "1", "0"], "finite"),
        (["add-wall", "--name", "w", "--from", "1", "1", "--to", "1", "1"], "zero length"),
        (["add-wall", "--name", "w", "--from", "0", "0", "--to", "1e-7", "0"], "0.001 m apart"),
        (
            ["add-wall", "--name", "w", "--from", "0", "0", "--to", "1", "0", "--thickness", "0"],
            "--thickness",
        ),
        (
            [
                "add-wall",
                "--name",
                "w",
                "--from",
                "0",
                "0",
                "--to",
                "1",
                "0",
                "--thickness",
                "1e-9",
            ],
            "thickness 1e-09 must be between",
        ),
        (["add-wall", "--name", "w", "--from", "0", "0", "--to", "5000", "0"], "-1000 and 1000"),
        (["add-wall", "--name", "w", "--from", "0", "0"], "required: --to"),
        # F2: a NaN yaw was stored as 0
        (["add-box", *BOX, "--yaw", "nan"], "--yaw"),
        (["add-box", *BOX, "--yaw", "1e300"], "-360..360"),
        # F4: a far-off centre lost its y and z in the file
        (["add-box", "--name", "b", "--at", "1e308", "1", "--half", "1", "1"], "1e+308"),
        (["add-box", "--name", "b", "--at", "1001", "1", "--half", "1", "1"], "-1000 and 1000"),
        (["add-box", "--name", "b", "--at", "1", "1", "--half", "0", "1"], "--half"),
        (["add-box", "--name", "b", "--at", "1", "1", "--half", "-1", "1"], "--half"),
        (["add-box", "--name", "b", "--at", "1", "1", "--half", "1e-4", "1"], "0.001 and 1000"),
        (["add-box", "--name", "b", "--at", "1", "1", "--half", "2000", "1"], "0.001 and 1000"),
        (["add-box", "--name", "b", "--at", "1", "x", "--half", "1", "1"], "invalid number 'x'"),
        (["add-cylinder", "--name", "c", "--at", "1", "1", "--radius", "0"], "--radius"),
        (["add-cylinder", "--name", "c", "--at", "1", "1", "--radius", "nan"], "--radius"),
        (["add-cylinder", "--name", "c", "--at", "1", "1", "--radius", "1e5"], "radius 100000"),
        # names: duplicates and ones `list`, `move` and `remove` could not show or take back
        (["add-box", *BOX[2:], "--name", "table"], "already has a geom named 'table'"),
        (["add-box", *BOX[2:], "--name", "floor"], "already has a geom named 'floor'"),
        (["add-box", *BOX[2:], "--name", "a b"], "invalid name 'a b'"),
        (["add-box", *BOX[2:], "--name", ""], "invalid name ''"),
        (["add-box", *BOX[2:], "--name=-x"], "invalid name '-x'"),
        (["add-box", *BOX[2:], "--name", "a\nb"], "invalid name 'a\\nb'"),
        (["add-box", *BOX[2:], "--name", "x" * 65], "up to 64"),
        # F3: a NaN position dropped the pos attribute (the table jumped to 0, 0)
        (["move", "--name", "table", "--at", "nan", "1"], "--at"),
        (["move", "--name", "table", "--at", "5000", "1"], "-1000 and 1000"),
        (["move", "--name", "table", "--at", "1", "1", "--yaw", "inf"], "--yaw"),
        (["move", "--name", "tabel", "--at", "1", "1"], "did you mean 'table'"),
        (["remove", "--name", "floor"], "no obstacle 'floor'"),
        (["remove", "--name", "nothing"], "no obstacle 'nothing'"),
        (["add-box", *BOX, "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_edits_are_one_line_errors_and_leave_the_file(hall, capsys, argv, match):
    before = hall.read_bytes()
    refused(capsys, [argv[0], "h.xml", *argv[1:]], match)
    assert hall.read_bytes() == before
    assert sorted(os.listdir(hall.parent)) == ["h.xml"]  # no temp file left behind


def test_missing_or_unusable_scene_files(hall, capsys):
    refused(capsys, ["add-box", "nofile.xml", *BOX], "scene file nofile.xml does not exist")
    refused(capsys, ["add-box", "no/dir/h.xml", *BOX], "does not exist")
    assert not (hall.parent / "no").exists()  # no folder made for a command that failed
    refused(capsys, ["list", "."], "scene file . is not a file")
    (hall.parent / "bad.xml").write_text("garbage")
    refused(capsys, ["list", "bad.xml"], "does not parse: XML parse error")
    refused(capsys, [], "required: cmd")


def test_a_file_that_is_not_mjcf_is_one_line_without_mujocos_warning(hall, capfd):
    """MuJoCo picks its decoder by the extension and prints a warning (C-level stderr, so
    capfd) for one it does not know: a scene that is no .xml file is refused before."""
    (hall.parent / "notes").write_text("<mujoco/>")
    with pytest.raises(SystemExit) as exit_:
        main(["list", "notes"])
    err = capfd.readouterr().err
    assert exit_.value.code == 2
    assert err.splitlines() == ["error: scene file notes is not an MJCF .xml file"], err


def test_new_refuses_bad_targets_and_templates(hall, capsys):
    before = hall.read_bytes()
    refused(capsys, ["new", "h.xml"], "pass --overwrite")
    refused(capsys, ["new", "h.xml", "--from", "nope", "--overwrite"], "unknown template 'nope'")
    assert hall.read_bytes() == before
    # F11: a name that is no packaged scene lists them; a path keeps working
    line = refused(capsys, ["new", "d.xml", "--from", "nope"], "unknown template 'nope'")
    assert "corridor, doorway, room" in line and "path of a scene file" in line
    refused(capsys, ["new", "d.xml", "--from", "corridr"], "did you mean 'corridor'")
    refused(capsys, ["new", "d.xml", "--from", "sc/nope.xml"], "sc/nope.xml does not exist")
    refused(capsys, ["new", "d.xml", "--from", "."], "is not a file")
    (hall.parent / "bad.xml").write_text("garbage")
    refused(capsys, ["new", "d.xml", "--from", "bad.xml"], "--from bad.xml: scene XML")
    assert not (hall.parent / "d.xml").exists()
    # F10: a folder, or a place no file can be written
    (hall.parent / "isdir").mkdir()
    refused(capsys, ["new", "isdir"], "isdir is a directory")
    refused(capsys, ["new", "isdir", "--overwrite"], "isdir is a directory")
    refused(capsys, ["new", "/proc/x.xml"], "cannot write into /proc")
    refused(capsys, ["new", ""], "needs a file name")


def test_new_from_a_template_or_a_file_and_through_a_symlink(hall):
    assert main(["new", "c.xml", "--from", "corridor"]) == 0
    assert (hall.parent / "c.xml").read_bytes() == scene_path("corridor").read_bytes()
    assert main(["new", "c2.xml", "--from", "corridor.xml"]) == 0
    assert main(["new", "copy.xml", "--from", "h.xml"]) == 0
    assert (hall.parent / "copy.xml").read_bytes() == hall.read_bytes()
    link = hall.parent / "link.xml"
    link.symlink_to("copy.xml")
    assert main(["new", "link.xml", "--overwrite"]) == 0  # the write goes through the link
    assert link.is_symlink() and os.readlink(link) == "copy.xml"
    assert Scene.load(hall.parent / "copy.xml").names() == []


def test_preview_checks_its_output_before_rendering(hall, capsys):
    refused(capsys, ["preview", "h.xml", "--out", "p.txt"], "use .jpeg, .jpg, .png")
    refused(capsys, ["preview", "h.xml", "--out", "p"], "no extension")
    (hall.parent / "isdir").mkdir()
    refused(capsys, ["preview", "h.xml", "--out", "isdir"], "isdir is a directory")
    refused(capsys, ["preview", "h.xml", "--out", "/proc/x.png"], "cannot write into /proc")
    refused(capsys, ["preview", "h.xml", "--out", "p.png", "--size", "10x10"], "--size")
    refused(capsys, ["preview", "nofile.xml", "--out", "p.png"], "does not exist")
    assert sorted(os.listdir(hall.parent)) == ["h.xml", "isdir"]


def test_valid_edits_round_trip_through_list(hall, capsys):
    for argv in (
        ["add-wall", "h.xml", "--name", "north", "--from", "-5", "3", "--to", "5", "3"],
        [
            "add-box",
            "h.xml",
            "--name",
            "crate",
            "--at",
            "-2",
            "1.5",
            "--half",
            "0.6",
            "0.4",
            "--yaw",
            "30",
        ],
        ["add-cylinder", "h.xml", "--name", "pillar", "--at", "-2", "-1", "--radius", "0.3"],
        ["move", "h.xml", "--name", "table", "--at", "2", "-1", "--yaw", "-45"],
        [
            "add-box",
            "h.xml",
            "--name",
            "far",
            "--at",
            "-999.999",
            "1000",
            "--half",
            "1000",
            "0.001",
        ],
        ["add-box", "h.xml", "--name", "b.2:x-y", "--at", "0", "0", "--half", "0.1", "0.1"],
        ["remove", "h.xml", "--name", "b.2:x-y"],
    ):
        assert main(argv) == 0
    capsys.readouterr()
    assert main(["list", "h.xml"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert [r[0] for r in rows] == ["table", "north", "crate", "pillar", "far"]
    assert rows[0][3:5] == ["(2.00,", "-1.00)"] and rows[0][-2] == "-45"
    assert rows[1][3:9] == ["(0.00,", "3.00)", "half", "5.00", "x", "0.10"]
    assert rows[2][-2] == "30" and rows[3][3:7] == ["(-2.00,", "-1.00)", "radius", "0.30"]
    far = Scene.load(hall).obstacles()[-1]  # the largest values the file holds exactly
    assert far.center == (-999.999, 1000.0) and far.half == (1000.0, 0.001)


def test_move_turns_an_obstacle_given_by_euler(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["new", "r.xml", "--from", "room"]) == 0  # its desk has euler="0 0 0.4"
    assert main(["move", "r.xml", "--name", "desk", "--at", "1", "1", "--yaw", "90"]) == 0
    desk = next(o for o in Scene.load("r.xml").obstacles() if o.name == "desk")
    assert desk.center == pytest.approx((1, 1)) and desk.yaw == pytest.approx(math.pi / 2)


def test_scene_methods_refuse_what_the_file_could_not_hold(tmp_path):
    """The same checks for Python callers; a scene whose text would not load back as the
    same obstacles is never written."""
    s = Scene.from_string(
        '<mujoco><worldbody><geom name="floor" type="plane" size="20 20 0.1"/>'
        '<geom name="far" type="box" pos="1e13 1 0.5" size="1 1 0.5"/></worldbody></mujoco>'
    )
    for bad in (
        lambda: s.add_box("b", (1, 1), (1, 1), yaw=math.nan),
        lambda: s.add_cylinder("c", (math.inf, 1), 1),
        lambda: s.add_wall("w", (0, 0), (1, 0), thickness=math.nan),
        lambda: s.move("far", (math.nan, 0)),
    ):
        with pytest.raises(ConfigError):
            bad()
    with pytest.raises(SceneError, match="'far' would not be written as it is"):
        s.save(tmp_path / "far.xml")
    assert not (tmp_path / "far.xml").exists()


def test_one_tiny_preview(hall, capsys):
    assert main(["preview", "h.xml", "--out", "p.png", "--size", "32x32"]) == 0
    assert (hall.parent / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_list_and_preview_take_a_packaged_name_and_edits_do_not(hall, capsys):
    """``--scene room`` worked everywhere else while ``socnav-scene list room`` said the
    file does not exist; editing a packaged scene stays refused."""
    assert main(["list", "room"]) == 0
    assert "wall_north" in capsys.readouterr().out
    refused(capsys, ["move", "room", "--name", "desk", "--at", "1", "1"], "room does not exist")
