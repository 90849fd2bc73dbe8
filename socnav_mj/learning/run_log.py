"""What a training run records besides weights: CSV logs, TensorBoard and CPU seconds."""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path
from typing import Any

from socnav_mj.files import write_text_atomic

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

            self.tb = SummaryWriter(str(out / "tb"))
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
