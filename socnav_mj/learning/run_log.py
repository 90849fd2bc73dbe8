"""What a training run records besides weights: CSV logs, TensorBoard, CPU seconds and the
machines it ran on."""

from __future__ import annotations

import csv
import io
import json
import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from socnav_mj.files import write_json_atomic, write_text_atomic

# the wall-clock phases of a run's timing.json (seconds, summed over resumes)
TIMING_PHASES = ("il_sampling", "il_sgd", "rl_sampling", "rl_sgd", "validation")

_cpu_mark = [time.process_time()]


def cpu_tick(timing: dict[str, float]) -> dict[str, float]:
    """Add this process's CPU seconds since the last tick to ``timing["cpu"]``: with one
    torch thread that is the run's cost on one free core, however busy the machine."""
    now = time.process_time()
    timing["cpu"] = timing.get("cpu", 0.0) + now - _cpu_mark[0]
    _cpu_mark[0] = now
    return timing


class Logger:
    """Append-only CSV logs (one row per episode / validation) plus optional TensorBoard."""

    def __init__(self, out: Path, *, resume_episode: int | None) -> None:
        self.paths = {
            "train": out / "train.csv",
            "val": out / "val.csv",
            "probe": out / "probe.csv",
        }
        if resume_episode is not None:  # drop rows written after the checkpoint
            for path in self.paths.values():
                if path.exists():
                    rows = list(csv.DictReader(path.open()))
                    keep = [r for r in rows if int(r["episode"]) < resume_episode]
                    self._rewrite(path, keep)
        self.tb = None
        try:
            from torch.utils.tensorboard import SummaryWriter

            # on resume, TensorBoard hides the events the checkpoint dropped, as the CSVs do
            self.tb = SummaryWriter(str(out / "tb"), purge_step=resume_episode)
        except ImportError:
            pass

    @staticmethod
    def _rewrite(path: Path, rows: list[dict]) -> None:
        if not rows:
            path.unlink()
            return
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        write_text_atomic(path, buf.getvalue())

    def log(self, kind: str, row: dict[str, Any]) -> None:
        path = self.paths[kind]
        new = not path.exists()
        with path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row), lineterminator="\n")
            if new:
                w.writeheader()
            w.writerow(row)
        if self.tb is not None:
            for k, v in row.items():
                if isinstance(v, (int, float)) and k != "episode":
                    self.tb.add_scalar(f"{kind}/{k}", v, row["episode"])


# environment variables that pick other float kernels (so other bits) on the same CPU
KERNEL_ENV = (
    "ATEN_CPU_CAPABILITY",
    "MKL_CBWR",
    "NPY_DISABLE_CPU_FEATURES",
    "MKL_ENABLE_INSTRUCTIONS",
)
MACHINES_FILE = "machines.json"


def _cpu_model() -> str:
    """The CPU's name, vendor, family and model (a VM may shorten the name to "AMD EPYC")."""
    fields: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if not key.strip():
                break  # the first processor is enough
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    if "model name" in fields:
        ident = ", ".join(
            f"{k} {fields[k]}" for k in ("vendor_id", "cpu family", "model") if k in fields
        )
        return f"{fields['model name']} ({ident})"
    import platform

    return platform.processor() or platform.machine()


def _version(dist: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return None


def _source_commit() -> str | None:
    """The git commit of the socnav_mj code that runs (with ``+dirty`` for local edits),
    None outside a checkout."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    if not ((root / ".git").exists() and (root / "pyproject.toml").exists()):
        return None  # an installed copy: no checkout of its own
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if head.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "socnav_mj"],
            capture_output=True,
            text=True,
            timeout=30,
        )
        return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def _rvo2() -> dict[str, str]:
    """The rvo2 extension's build (make's optimized one or pip's -O0: the same results at
    other speeds) and the first 16 hex digits of its SHA-256."""
    import hashlib

    import rvo2

    from socnav_mj.crowd.orca import rvo2_build

    digest = hashlib.sha256(Path(rvo2.__file__).read_bytes()).hexdigest()[:16]
    return {"build": rvo2_build(), "sha256": digest}


def machine_record() -> dict[str, Any]:
    """What decides a run's bits besides its config: the CPU (torch and MKL pick their float
    kernels by instruction set, so another CPU trains other weights from the same seed;
    docs/results/clean/README.md), the kernel-picking environment, the library versions, the
    rvo2 build and the code's commit."""
    import numpy as np
    import torch

    try:  # numpy's SIMD dispatch (private, hence guarded)
        from numpy._core._multiarray_umath import __cpu_features__ as features

        numpy_simd = sorted(k for k, on in features.items() if on)
    except ImportError:
        numpy_simd = None
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "numpy_simd": numpy_simd,
        "kernel_env": {k: os.environ[k] for k in KERNEL_ENV if k in os.environ},
        "versions": {
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "torch": torch.__version__,
            "mujoco": _version("mujoco"),
            "gymnasium": _version("gymnasium"),
            "pyrvo2-danieldugas": _version("pyrvo2-danieldugas"),
            "socnav_mj": _version("socnav_mj"),
        },
        "rvo2": _rvo2(),
        "commit": _source_commit(),
    }


def record_machine(out: Path, *, resumed: bool) -> Path:
    """Append this process's ``machine_record`` to ``out/machines.json`` (one entry per
    start or resume, so a run trained over several machines lists them all)."""
    path = out / MACHINES_FILE
    entries = json.loads(path.read_text()) if path.exists() else []
    started = datetime.now(UTC).isoformat(timespec="seconds")
    entries.append({"started": started, "resumed": resumed, **machine_record()})
    write_json_atomic(path, entries)
    return path
