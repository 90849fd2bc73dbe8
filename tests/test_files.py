"""Atomic writes: a failed write leaves the old file and no temp file behind."""

import json
import math
import os
import stat

import pytest

from socnav_mj.errors import ConfigError
from socnav_mj.files import (
    atomic_output,
    check_writable_file,
    copy_atomic,
    write_json_atomic,
    write_text_atomic,
)


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = write_text_atomic(tmp_path / "a.json", "old")
    with pytest.raises(RuntimeError), atomic_output(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".json" and tmp != path
        tmp.write_text("half")
        raise RuntimeError("killed mid-write")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_writes_replace_whole_files_with_normal_permissions(tmp_path):
    path = write_json_atomic(tmp_path / "sub" / "x.json", {"a": 1})
    assert path.read_text() == '{\n  "a": 1\n}\n'
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    copy = copy_atomic(path, tmp_path / "y.json")
    assert copy.read_bytes() == path.read_bytes()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["sub", "x.json", "y.json"]


def test_an_output_path_that_is_a_folder_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="is a directory; give a file name"):
        check_writable_file(tmp_path, "--json")


def test_a_write_through_a_symlink_replaces_its_target_and_keeps_the_link(tmp_path):
    target = write_text_atomic(tmp_path / "real.json", "old")
    link = tmp_path / "link.json"
    link.symlink_to(target.name)
    assert check_writable_file(link, "--json") == link
    write_text_atomic(link, "new")
    assert link.is_symlink() and os.readlink(link) == "real.json"
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_a_pipe_or_device_is_refused_before_work_and_left_in_place(tmp_path):
    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match=r"^--json .*out.json is not a regular file"):
        check_writable_file(fifo, "--json")
    with pytest.raises(ConfigError, match="is not a regular file"), atomic_output(fifo):
        pass
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    with pytest.raises(ConfigError, match="not a regular file"):
        check_writable_file("/dev/null", "--json")


def test_an_empty_name_or_a_wrong_extension_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="^--json needs a file name$"):
        check_writable_file("", "--json")
    pngs = {".png", ".jpg"}
    with pytest.raises(ConfigError, match=r"unsupported file type \('.txt'\); use .jpg, .png$"):
        check_writable_file(tmp_path / "a.txt", "--out", pngs)
    with pytest.raises(ConfigError, match=r"\(no extension\)"):
        check_writable_file(tmp_path / "a", "--out", pngs)
    assert check_writable_file(tmp_path / "a.PNG", "--out", pngs) == tmp_path / "a.PNG"
    assert list(tmp_path.iterdir()) == []


def test_json_files_are_standard_json_with_null_for_non_finite_numbers(tmp_path):
    doc = {"min_ttc": math.inf, "per_episode": [{"d": -math.inf, "h": math.nan}, (1.5, 2)]}
    path = write_json_atomic(tmp_path / "e.json", doc)

    def refuse(token):
        raise AssertionError(f"non-standard JSON token {token}")

    back = json.loads(path.read_text(), parse_constant=refuse)
    assert back == {"min_ttc": None, "per_episode": [{"d": None, "h": None}, [1.5, 2]]}
    assert doc["min_ttc"] == math.inf  # the caller's object is left as it was


def test_the_same_weights_save_to_the_same_bytes(tmp_path):
    """Saved through a random temp name, a model file's bytes still depend only on its
    content (torch names a zip's root folder after a path it is given)."""
    import torch

    from socnav_mj.policies.checkpoint import save_torch_atomic

    blob = {"w": torch.arange(6.0).reshape(2, 3), "meta": {"kind": "sarl"}}
    a, b = save_torch_atomic(blob, tmp_path / "a.pt"), save_torch_atomic(blob, tmp_path / "b.pt")
    assert a.read_bytes() == b.read_bytes()
    assert torch.equal(torch.load(a, weights_only=True)["w"], blob["w"])


def test_folders_made_by_a_failed_command_are_removed_and_others_kept(tmp_path):
    from socnav_mj.files import check_writable_dir, folders_undone_on_error

    kept = tmp_path / "kept"
    kept.mkdir()
    with pytest.raises(RuntimeError), folders_undone_on_error(kept / "a" / "b", None):
        check_writable_dir(kept / "a" / "b", "--out")
        assert (kept / "a" / "b").is_dir()
        raise RuntimeError("the first episode failed")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["kept"]
    with pytest.raises(RuntimeError), folders_undone_on_error(tmp_path / "full" / "x"):
        check_writable_dir(tmp_path / "full" / "x", "--out")
        (tmp_path / "full" / "note.txt").write_text("written before the failure")
        raise RuntimeError
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["full", "kept", "note.txt"]
    with folders_undone_on_error(tmp_path / "ok"):
        check_writable_dir(tmp_path / "ok", "--out")
    assert (tmp_path / "ok").is_dir()
