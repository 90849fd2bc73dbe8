"""Atomic file writes: a temp file in the same folder, fsynced, then ``os.replace``.

A killed process leaves either the old file or the new one, never half of one. Every
file the package writes goes through ``atomic_output`` (videos, stills, checkpoints,
models, figures, JSON); only the training logs are appended (their rows after the last
checkpoint are dropped on resume).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Collection, Iterator
from pathlib import Path
from typing import Any

from socnav_mj.errors import ConfigError


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temp path beside ``path`` (same suffix, so writers that go by the name pick
    the right format) for the caller to write; on success it is fsynced and replaces
    ``path``, on any error it is removed and ``path`` is left as it was."""
    path = _regular_target(Path(path), str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def copy_atomic(src: str | os.PathLike, dst: str | os.PathLike) -> Path:
    with atomic_output(dst) as tmp:
        shutil.copyfile(src, tmp)
    return Path(dst)


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """Standard JSON: NaN and infinities (e.g. an episode's time to collision when nothing
    came near) become null, which jq, JavaScript and strict parsers read; Python's own
    ``Infinity`` / ``NaN`` tokens are not JSON."""
    text = json.dumps(finite_or_null(obj), indent=2, sort_keys=False, allow_nan=False)
    return write_text_atomic(path, text + "\n")


def finite_or_null(obj: Any) -> Any:
    """``obj`` with every non-finite float, at any depth of dicts, lists and tuples, None."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_null(v) for v in obj]
    return obj


@contextlib.contextmanager
def folders_undone_on_error(*paths: str | os.PathLike | None) -> Iterator[None]:
    """Remove, if the block raises, the folders on the way to ``paths`` that it created and
    left empty: an output check creates its folder before the last checks that need work
    (a first episode), and a command that fails then leaves nothing behind."""
    missing = []
    for p in paths:
        if p is None:
            continue
        for folder in [Path(p), *Path(p).parents]:
            if folder.exists():
                break
            missing.append(folder)
    try:
        yield
    except BaseException:
        for folder in sorted(set(missing), key=lambda f: len(f.parts), reverse=True):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only if empty
        raise


def check_writable_dir(path: str | os.PathLike, what: str) -> Path:
    """Create ``path`` (a directory) if needed and prove a file can be written in it, so a
    bad output location fails in one line before any work; ``what`` names the option."""
    path = Path(path)
    _probe_dir(path, f"{what} {path}")
    return path


def check_writable_file(
    path: str | os.PathLike, what: str, suffixes: Collection[str] | None = None
) -> Path:
    """The same for an output file: its folder must take a new file; it is not a folder,
    a device or a pipe; with ``suffixes``, its extension is one of them (the writer picks
    the format by name, so a wrong one would fail only after the work)."""
    if not str(path):
        raise ConfigError(f"{what} needs a file name")
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what} {path} is a directory; give a file name")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        have = f"'{path.suffix}'" if path.suffix else "no extension"
        raise ConfigError(
            f"{what} {path}: unsupported file type ({have}); use {', '.join(sorted(suffixes))}"
        )
    target = _regular_target(path, f"{what} {path}")
    _probe_dir(target.parent, f"{what} {path}")
    return path


def _regular_target(path: Path, label: str) -> Path:
    """The file an atomic write replaces: a symlink's target (the write goes through the
    link, which stays), the path itself otherwise; a device, pipe or socket is refused,
    since replacing it would delete it rather than write to it."""
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        mode = os.stat(target).st_mode
    except OSError:
        return target  # a new file
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise ConfigError(f"{label} is not a regular file; give a file path")
    return target


def _probe_dir(folder: Path, label: str) -> None:
    blocker = next((p for p in [folder, *folder.parents] if p.exists()), None)
    if blocker is not None and not blocker.is_dir():  # mkdir would say "File exists"
        raise ConfigError(f"{label}: cannot write into {folder} ({blocker} is a file)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-check-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise ConfigError(f"{label}: cannot write into {folder} ({reason})") from None
