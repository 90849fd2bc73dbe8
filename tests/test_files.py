"""Atomic writes: a failed write leaves the old file and no temp file behind."""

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
