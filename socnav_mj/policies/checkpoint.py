"""Saving and loading value networks with their metadata, atomically and with clear errors."""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import torch

from socnav_mj.errors import SocNavError
from socnav_mj.files import atomic_output
from socnav_mj.policies import crowdnav
from socnav_mj.policies.networks import NETWORKS, make_network


class CheckpointError(SocNavError):
    """A missing, unreadable or mismatched model file."""


def save_torch_atomic(obj: Any, path: str | os.PathLike) -> Path:
    """torch.save through ``files.atomic_output``, into an open file: given a path, torch
    names the archive's root folder after the (random) temp file, so the same weights
    would give other bytes each time; given a file, the root is always ``archive``."""
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        torch.save(obj, f)
    return Path(path)


def save_model(path: str | os.PathLike, net: torch.nn.Module, meta: dict[str, Any]) -> Path:
    """Weights plus ``meta`` (policy kind, planner settings, training config)."""
    weights = {k: v.detach().cpu() for k, v in net.state_dict().items()}
    return save_torch_atomic({"kind": net.kind, "state_dict": weights, "meta": meta}, path)


def shipped_models_dir() -> Path:
    """The trained models that come with the package (``models/`` at the repository top)."""
    return Path(__file__).resolve().parent.parent / "models"


def shipped_models() -> list[str]:
    d = shipped_models_dir()
    return sorted(p.parent.name for p in d.glob("*/model.pt")) if d.is_dir() else []


CROWDNAV_WEIGHTS = ("resumed_rl_model.pth", "rl_model.pth")
"""What CrowdNav's train.py leaves in its output directory, in the order its test.py
prefers them (``resumed_`` after a ``--resume``)."""
CROWDNAV_IL_WEIGHTS = "il_model.pth"


def resolve_model_path(path: str | os.PathLike) -> Path:
    """A run directory (-> its model.pt, or a CrowdNav output directory's rl_model.pth),
    a model file, or a shipped model's name (cd-sarl)."""
    p = Path(path)
    if not p.exists() and len(p.parts) == 1 and (shipped_models_dir() / p / "model.pt").is_file():
        p = shipped_models_dir() / p
    if p.is_dir():
        folder, p = p, p / "model.pt"
        theirs = [folder / name for name in CROWDNAV_WEIGHTS if (folder / name).is_file()]
        if theirs and not p.is_file():
            p = theirs[0]
        elif not p.is_file() and any(
            (folder / name).is_file() for name in ("il_model.pt", "checkpoint.pt", "config.json")
        ):
            il = folder / "il_model.pt"
            raise CheckpointError(
                f"{folder} is an unfinished socnav-train run (no model.pt yet): finish it "
                "with its socnav-train command and --resume (or --overwrite, before RL)"
                + (f", or pass {il} to evaluate its imitation model" if il.is_file() else "")
            )
        elif not p.is_file() and (folder / CROWDNAV_IL_WEIGHTS).is_file():
            raise CheckpointError(
                f"{folder} holds CrowdNav's imitation weights only (its train.py writes "
                f"rl_model.pth every checkpoint_interval RL episodes): pass "
                f"{folder / CROWDNAV_IL_WEIGHTS} to evaluate them"
            )
    if not p.is_file():
        names = shipped_models()
        hint = f" or name a shipped model ({', '.join(names)})" if names else ""
        raise CheckpointError(f"no model at {p}: train one with socnav-train, check the path{hint}")
    return p


def model_name(meta: dict[str, Any], kind: str) -> str:
    """A model's label in tables and file names: its recorded name, with ``-s<seed>`` for
    a training seed other than 0 (the shipped ``cd-sarl`` and ``cd-sarl-s1`` are both
    named CD-SARL: their videos would overwrite each other in one folder)."""
    name = str(meta.get("name", kind))
    config = meta.get("config")
    seed = config.get("seed") if isinstance(config, dict) else None
    if isinstance(seed, int) and seed != 0 and not name.endswith(f"-s{seed}"):
        name = f"{name}-s{seed}"
    return name


def load_model(
    path: str | os.PathLike, *, expected_kind: str | None = None
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Network and metadata from a file written by ``save_model``, or from a CrowdNav /
    SNT ``ValueNetwork`` state dict (``rl_model.pth``; see socnav_mj.policies.crowdnav)."""
    p = resolve_model_path(path)
    try:
        with warnings.catch_warnings():  # torch warns about foreign pickles; we judge the content
            warnings.simplefilter("ignore")
            blob = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:  # unpickling errors come in many types
        raise CheckpointError(
            f"{p} is not a socnav_mj model file or a CrowdNav state dict ({type(exc).__name__})"
        ) from None
    if crowdnav.looks_like_crowdnav(blob):
        return _load_crowdnav(p, blob, expected_kind)
    kind = blob.get("kind") if isinstance(blob, dict) else None
    if not isinstance(kind, str):
        what = "no policy 'kind' name" if isinstance(blob, dict) else f"a {type(blob).__name__}"
        raise CheckpointError(
            f"{p} is not a socnav_mj model file or a CrowdNav state dict ({what})"
        )
    if kind not in NETWORKS:
        raise CheckpointError(f"{p} holds an unknown policy kind {kind!r}")
    if expected_kind is not None and kind != expected_kind:
        raise CheckpointError(
            f"{p} holds a {kind} model, which cannot be loaded as {expected_kind}: "
            f"pass --policy {kind} or leave --policy out"
        )
    net = make_network(kind)
    try:
        net.load_state_dict(blob["state_dict"])
    except RuntimeError:
        raise CheckpointError(f"{p}: weights do not fit the {kind} network") from None
    net.eval()
    return net, blob.get("meta", {})


def _load_crowdnav(
    p: Path, state_dict: dict, expected_kind: str | None
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """A CrowdNav network with CrowdNav's planner: gamma and kinematics from the
    ``policy.config`` beside the file when there is one, CrowdNav's defaults otherwise."""
    try:
        net, _ = crowdnav.convert(state_dict, expected_kind=expected_kind)
        planner = crowdnav.planner_settings(p.parent / "policy.config", net.kind)
    except crowdnav.CrowdNavLayoutError as exc:
        raise CheckpointError(f"{p}: {exc}") from None
    name = f"{p.parent.name}-{p.stem}" if p.parent.name else p.stem
    return net, {"name": name, "planner": planner, "source": "crowdnav"}
