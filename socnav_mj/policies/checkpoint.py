"""Saving and loading value networks with their metadata, atomically and with clear errors."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from socnav_mj.errors import SocNavError
from socnav_mj.policies.networks import NETWORKS, make_network


class CheckpointError(SocNavError):
    """A missing, unreadable or mismatched model file."""


def save_torch_atomic(obj: Any, path: str | os.PathLike) -> Path:
    """torch.save to ``<name>.tmp`` beside the target, then os.replace (NOTES: torch needs
    a real suffix on the temp name)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)
    return path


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


def resolve_model_path(path: str | os.PathLike) -> Path:
    """A run directory (-> its model.pt), a .pt file, or a shipped model's name (cd-sarl)."""
    p = Path(path)
    if not p.exists() and len(p.parts) == 1 and (shipped_models_dir() / p / "model.pt").is_file():
        p = shipped_models_dir() / p
    if p.is_dir():
        p = p / "model.pt"
    if not p.is_file():
        names = shipped_models()
        hint = f" or name a shipped model ({', '.join(names)})" if names else ""
        raise CheckpointError(f"no model at {p}: train one with socnav-train, check the path{hint}")
    return p


def load_model(
    path: str | os.PathLike, *, expected_kind: str | None = None
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Network and metadata from a file written by ``save_model``."""
    p = resolve_model_path(path)
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
        kind = blob["kind"]
    except Exception as exc:  # unpickling errors come in many types
        raise CheckpointError(f"{p} is not a socnav_mj model file ({type(exc).__name__})") from None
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
