"""One training run from the library: check or prepare its directory, then train; or
start a run from another run's checkpoint where the two are the same run so far.

``socnav-train`` and the sweep both start runs here, so a sweep's trial is the same
run as the command line's with the same arguments.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import sys
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from socnav_mj.config import to_dict
from socnav_mj.errors import SocNavError
from socnav_mj.files import finite_or_null, write_json_atomic
from socnav_mj.learning.run_config import RunConfig, TrainConfig

ADDED_LATER = {"standing_share": 0.0}
"""Train options added with a default other than the behaviour before them: a run whose
config.json predates the option ran with this value (so its resume needs it set)."""


RUN_FILES = (
    "config.json",
    "machines.json",
    "il_model.pt",
    "checkpoint.pt",
    "checkpoint_*.pt",
    "model.pt",
    "train.csv",
    "val.csv",
    "probe.csv",
    "timing.json",
    "fork.json",
    "tb",
    "eval_*.json",
    ".*.tmp*",
)
"""What a run directory may hold (globs): a folder holding anything else is refused with
every flag, so ``--overwrite`` never deletes what a run did not write."""


def foreign_entry(out: Path) -> str | None:
    """The name of something in ``out`` that no run writes (a user's notes, videos, another
    tool's folder), which ``--overwrite`` would delete with the run."""
    for entry in sorted(out.iterdir()):
        if not any(entry.match(pattern) for pattern in RUN_FILES):
            return entry.name
    return None


def _clear(out: Path) -> None:
    """Empty a run directory, keeping the directory itself (its lock is held on it)."""
    for entry in out.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def lock_run_dir(out: Path) -> int | None:
    """Hold ``out`` for one trainer: a second one (``--resume`` typed in another terminal
    while the first runs, a second sweep on the same OUT) would interleave the logs and
    both write the checkpoint. An advisory lock on the directory itself, which the kernel
    releases when the process ends (no stale lock file after a crash); the descriptor to
    close to release it, None where there is no flock (Windows: no guard)."""
    try:
        import fcntl
    except ImportError:
        return None
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise SocNavError(
            f"another trainer is running in {out}: let it finish, or stop it "
            "(Ctrl-C) and then continue with --resume"
        ) from None
    return fd


@contextlib.contextmanager
def exclusive_run_dir(out: Path) -> Iterator[None]:
    """``lock_run_dir`` for the block."""
    fd = lock_run_dir(out)
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)


def prepare_run_dir(out: Path, run: RunConfig, *, resume: bool, overwrite: bool) -> bool:
    """Check, create or clear the run directory and write config.json; True to resume
    from checkpoint.pt. Refuses to mix a run with other arguments, to clobber it, or to
    clear a directory that is not a run."""
    ckpt, il_model = out / "checkpoint.pt", out / "il_model.pt"
    occupied = out.exists() and any(out.iterdir())
    foreign = foreign_entry(out) if occupied else None
    if foreign is not None:
        raise SocNavError(
            f"{out} holds {foreign!r}, which no training run writes: move it out, or give "
            "--out a new or empty folder"
        )
    if occupied and not (resume or overwrite):
        if not ckpt.exists():  # stopped before RL began: nothing --resume could continue
            raise SocNavError(
                f"{out} already exists, with no checkpoint to resume (stopped before RL "
                "began?): pass --overwrite to start it again"
            )
        raise SocNavError(f"{out} already exists: pass --resume to continue it or --overwrite")
    if resume and not ckpt.exists():
        if il_model.exists():
            raise SocNavError(f"{out} has il_model.pt but no checkpoint.pt: rerun with --overwrite")
        again = "rerun with --overwrite" if occupied else "start without --resume"
        raise SocNavError(f"nothing to resume in {out} (no checkpoint.pt): {again}")
    if resume and not (out / "config.json").is_file():
        raise SocNavError(
            f"{out} has checkpoint.pt but no config.json, so these arguments cannot be "
            "checked against the run's: restore config.json, or start again with --overwrite"
        )
    if overwrite and out.exists():
        _clear(out)
    out.mkdir(parents=True, exist_ok=True)
    if resume:
        difference = config_difference(out, run)
        if difference is not None and difference.carries_on:
            print(
                f"{out}: carrying the run on from {difference.saved_episodes} to "
                f"{run.train.rl_episodes} RL episodes",
                file=sys.stderr,
            )
        elif difference is not None:
            longer = (
                " (a run carries on only to more episodes, in one stage, without overlap_sampling)"
            )
            raise SocNavError(
                f"{out}/config.json differs from these arguments ({difference.which} there): "
                "resume with the original ones (or start a new --out)"
                + (longer if difference.keys == ["rl_episodes"] else "")
            )
    write_json_atomic(out / "config.json", to_dict(run))
    return resume


@dataclass(frozen=True)
class ConfigDifference:
    """How a run directory's config.json differs from a run's arguments."""

    keys: list[str]
    """The train.* keys that differ (empty: policy, regime, seed, device or stages)."""
    which: str
    """The saved values, as ``train.KEY=VALUE; ...`` or the kind of difference."""
    carries_on: bool
    """Only more RL episodes of a one-stage run: resuming carries it on (carries_on)."""
    saved_episodes: int


def config_difference(out: Path, run: RunConfig) -> ConfigDifference | None:
    """None when ``out/config.json`` describes ``run`` (or is absent), else how it differs."""
    try:
        saved = json.loads((out / "config.json").read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise SocNavError(f"{out}/config.json cannot be read ({reason}): restore it") from None
    if not isinstance(saved, dict) or "train" not in saved:
        raise SocNavError(f"{out}/config.json is not a training run's config: restore it")
    # options added after a run started: that run behaved as before they existed
    saved["train"] = {**asdict(TrainConfig()), **ADDED_LATER, **saved.get("train", {})}
    now = json.loads(json.dumps(finite_or_null(to_dict(run))))  # as config.json holds it
    if saved == now:
        return None
    old, new = saved["train"], now["train"]
    keys = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
    which = (
        "; ".join(f"train.{k}={json.dumps(old.get(k))}" for k in keys)
        if keys
        else "policy, regime, seed, device or stages"
    )
    return ConfigDifference(keys, which, carries_on(saved, now), int(old.get("rl_episodes", 0)))


def carries_on(saved: dict[str, Any], now: dict[str, Any]) -> bool:
    """True when ``now`` (a config as ``to_dict`` writes it) is the ``saved`` run with more RL
    episodes in its one stage: nothing a run does before its last episode depends on its
    episode count (epsilon schedule, episode seeds, validation, probes and checkpoints do
    not; only a stage switch would move), so resuming it with the larger count equals a run
    started with it (tests/test_learning.py). Not with ``train.overlap_sampling``, whose
    last episode hands the sampler no next one."""
    (a, *more_a), (b, *more_b) = saved["stages"] or [{}], now["stages"] or [{}]
    if more_a or more_b or not a or now["train"].get("overlap_sampling"):
        return False
    same = {k: v for k, v in saved.items() if k not in ("stages", "train")} == {
        k: v for k, v in now.items() if k not in ("stages", "train")
    }
    same_stage = {**a, "episodes": 0} == {**b, "episodes": 0}
    same_train = {**saved["train"], "rl_episodes": 0} == {**now["train"], "rl_episodes": 0}
    return same and same_stage and same_train and b["episodes"] > a["episodes"]


def train(
    run: RunConfig,
    out: Path,
    *,
    resume: bool,
    progress: bool = True,
    on_checkpoint: Callable[[int], None] | None = None,
) -> dict[str, float]:
    """Imitation (or the checkpoint), RL, model.pt in a prepared ``out``; the final
    validation's rates. ``on_checkpoint(episode)`` runs after each checkpoint is written
    (the sweep forks runs that share this one's first episodes there)."""
    from socnav_mj.learning.run_log import record_machine
    from socnav_mj.learning.trainer import Trainer

    trainer = Trainer(run, out, progress=progress, on_checkpoint=on_checkpoint)
    record_machine(out, resumed=resume)  # after the Trainer has set torch's threads
    if resume:
        trainer.resume()
    else:
        trainer.imitate()
    trainer.reinforce()
    return trainer.finish()


def shared_prefix(donor: RunConfig, run: RunConfig) -> int:
    """RL episodes two runs have in common: everything but the stages equal, then the
    stages' leading episodes in the same env and crowd (0 if anything else differs).
    BL, C and CD of one policy and seed share the first stage: 5,000 of 10,000."""
    from socnav_mj.learning.regimes import Stage, shared_episodes

    same = (donor.policy, donor.seed, donor.device, donor.train) == (
        run.policy,
        run.seed,
        run.device,
        run.train,
    )
    if not same:
        return 0
    a, b = ([Stage(**s) for s in r.stages] for r in (donor, run))
    return shared_episodes(a, b)


def fork_run(donor_dir: Path, out: Path, run: RunConfig, checkpoint: Path | None = None) -> int:
    """Start ``run`` in ``out`` from the donor run's current checkpoint, which must lie
    within the episodes they share (``shared_prefix``): what the donor computed until
    there is, bitwise, what ``run`` would compute (tests/test_learning.py). Copies the
    imitation model (relabelled), the logs, machines.json and, last, the checkpoint;
    writes fork.json (donor, episode, inherited seconds). ``checkpoint`` is a snapshot
    the donor kept (``keep_checkpoint``) instead of its current one. Returns the
    episode; ``train(resume=True)`` goes on."""
    import torch

    from socnav_mj.config import from_dict
    from socnav_mj.files import copy_atomic
    from socnav_mj.learning.run_log import MACHINES_FILE, TIMING_PHASES
    from socnav_mj.policies.checkpoint import load_model, save_model, save_torch_atomic

    donor = from_dict(RunConfig, json.loads((donor_dir / "config.json").read_text()))
    ck = torch.load(checkpoint or donor_dir / "checkpoint.pt", weights_only=False)
    episode, shared = int(ck["episode"]), shared_prefix(donor, run)
    if not 0 < episode <= shared:
        raise SocNavError(
            f"cannot fork {out} from {donor_dir}: its checkpoint is at episode {episode}, "
            f"the runs share {shared}"
        )
    prepare_run_dir(out, run, resume=False, overwrite=True)
    net, meta = load_model(donor_dir / "il_model.pt")
    save_model(out / "il_model.pt", net, {**meta, "name": run.label, "config": to_dict(run)})
    for name in ("train.csv", "val.csv", "probe.csv", MACHINES_FILE):  # the shared part's
        if (donor_dir / name).exists():
            copy_atomic(donor_dir / name, out / name)
    inherited = sum(ck["timing"].get(k, 0.0) for k in TIMING_PHASES)
    write_json_atomic(
        out / "fork.json",
        {"donor": donor_dir.name, "episode": episode, "inherited_s": inherited},
    )
    save_torch_atomic(ck, out / "checkpoint.pt")
    return episode


def snapshot_path(run_dir: Path, episode: int) -> Path:
    return run_dir / f"checkpoint_{episode}.pt"


def keep_checkpoint(run_dir: Path, episode: int) -> Path:
    """Copy the run's current checkpoint (just written at ``episode``) beside it, so runs
    sharing its first ``episode`` episodes can fork from it later."""
    from socnav_mj.files import copy_atomic

    return copy_atomic(run_dir / "checkpoint.pt", snapshot_path(run_dir, episode))
