"""A persistent worker process under another Python (e.g. CrowdNav's venv: gym 0.15.7,
numpy<2), spoken to in JSON lines over stdin/stdout.

Why: the original CrowdNav and the study's fork need libraries that cannot share a venv
with socnav_mj; the benchmark against CrowdNav (bench/bench_crowdnav.py) and the
evaluation in the study's simulator (eval/snt_crosseval.py) run them in a worker and
exchange one JSON object per line. The worker writes its protocol to stdout only; its
stderr is kept, so a worker that dies is reported by its last stderr line.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import IO, Any


class WorkerError(RuntimeError):
    """The worker could not start or died (its last stderr line)."""


class JsonLinesWorker:
    """Parent-side handle: ``send`` a dict, ``receive`` the next dict, ``close``."""

    def __init__(self, what: str, cmd: list[str], pythonpath: Path | None = None) -> None:
        self.what = what
        env = dict(os.environ)
        if pythonpath is not None:
            parts = (str(pythonpath), env.get("PYTHONPATH", ""))
            env["PYTHONPATH"] = os.pathsep.join(p for p in parts if p)
        self.stderr: IO[str] = tempfile.TemporaryFile("w+")
        self.proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.stderr, text=True,
            env=env,
        )  # fmt: skip

    def receive(self) -> dict[str, Any]:
        line = self.proc.stdout.readline() if self.proc.stdout else ""
        if not line:
            self.proc.wait()
            self.stderr.seek(0)
            lines = [s for s in self.stderr.read().splitlines() if s.strip()]
            last = lines[-1] if lines else f"exit status {self.proc.returncode}"
            raise WorkerError(f"the {self.what} worker failed: {last}")
        return json.loads(line)

    def send(self, message: dict[str, Any]) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(message) + "\n")
        self.proc.stdin.flush()

    def close(self) -> None:
        if self.proc.stdin:
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.stderr.close()
