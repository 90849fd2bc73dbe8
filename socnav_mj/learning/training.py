"""One training run from the library: check or prepare its directory, then train.

``socnav-train`` and the sweep both start runs here, so a sweep's trial is the same
run as the command line's with the same arguments.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict
from pathlib import Path

from socnav_mj.config import to_dict
from socnav_mj.errors import SocNavError
from socnav_mj.files import write_json_atomic
from socnav_mj.learning.run_config import RunConfig, TrainConfig


def prepare_run_dir(out: Path, run: RunConfig, *, resume: bool, overwrite: bool) -> bool:
    """Check, create or clear the run directory and write config.json; True to resume
    from checkpoint.pt. Refuses to mix a run with other arguments or to clobber it."""
    ckpt, il_model = out / "checkpoint.pt", out / "il_model.pt"
    if out.exists() and any(out.iterdir()) and not (resume or overwrite):
        raise SocNavError(f"{out} already exists: pass --resume to continue it or --overwrite")
    if resume and not ckpt.exists():
        if il_model.exists():
            raise SocNavError(f"{out} has il_model.pt but no checkpoint.pt: rerun with --overwrite")
        raise SocNavError(f"nothing to resume in {out} (no checkpoint.pt): start without --resume")
    if overwrite and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    if resume and (out / "config.json").exists():
        saved = json.loads((out / "config.json").read_text())
        # options added after a run started are at their defaults in that run
        saved["train"] = {**asdict(TrainConfig()), **saved.get("train", {})}
        if saved != json.loads(json.dumps(to_dict(run))):
            raise SocNavError(
                f"{out}/config.json differs from these arguments: resume with the "
                "original ones (or start a new --out)"
            )
    write_json_atomic(out / "config.json", to_dict(run))
    return resume


def train(run: RunConfig, out: Path, *, resume: bool, progress: bool = True) -> dict[str, float]:
    """Imitation (or the checkpoint), RL, model.pt in a prepared ``out``; the final
    validation's rates."""
    from socnav_mj.learning.trainer import Trainer

    trainer = Trainer(run, out, progress=progress)
    if resume:
        trainer.resume()
    else:
        trainer.imitate()
    trainer.reinforce()
    return trainer.finish()
