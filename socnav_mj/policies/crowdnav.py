"""CrowdNav / SNT ``ValueNetwork`` state dicts as socnav_mj networks.

CrowdNav (vita-epfl/CrowdNav) and the study's fork (RAISE-Lab/soc-nav-training) save
``rl_model.pth`` / ``il_model.pth`` as a plain ``state_dict`` of their value network.
Its input is the same 13-feature rotated joint state as ours (SPEC section 5), so
the weights run unchanged once their keys are renamed onto our modules:

========  ==============================================  ========================
network   CrowdNav keys                                   ours
========  ==============================================  ========================
CADRL     value_network.{0,2,4,6}                         value.{0,2,4,6}
LSTM-RL   lstm.{weight,bias}_{ih,hh}_l0, mlp.{0,2,4,6}     lstm.cell.*, value.*
SARL      mlp1, mlp2, attention, mlp3                     embed, feature, attention,
                                                          value
========  ==============================================  ========================

Supported layouts are the configurations the study trained (CrowdNav's defaults):
LSTM-RL without the interaction module (``ValueNetwork1``), SARL with the global
state and no occupancy map. Anything else gets a one-line error naming what differs.
"""

from __future__ import annotations

import configparser
from collections.abc import Mapping
from pathlib import Path

import torch

from socnav_mj.errors import SocNavError
from socnav_mj.policies.networks import make_network
from socnav_mj.robot import Kinematics
from socnav_mj.study import PolicyKind
from socnav_mj.types import HumanOrder, Prediction

LINEAR = ("weight", "bias")


def _linears(theirs: str, ours: str, indices: tuple[int, ...]) -> dict[str, str]:
    return {f"{theirs}.{i}.{p}": f"{ours}.{i}.{p}" for i in indices for p in LINEAR}


# CrowdNav key -> our key, per network kind
KEY_MAPS: dict[str, dict[str, str]] = {
    PolicyKind.CADRL: _linears("value_network", "value", (0, 2, 4, 6)),
    PolicyKind.LSTM_RL: {
        **{f"lstm.{p}_{g}_l0": f"lstm.cell.{p}_{g}" for p in LINEAR for g in ("ih", "hh")},
        **_linears("mlp", "value", (0, 2, 4, 6)),
    },
    PolicyKind.SARL: {
        **_linears("mlp1", "embed", (0, 2)),
        **_linears("mlp2", "feature", (0, 2)),
        **_linears("attention", "attention", (0, 2, 4)),
        **_linears("mlp3", "value", (0, 2, 4, 6)),
    },
}
LAYOUT_NOTES = {
    PolicyKind.CADRL: "CADRL (value_network 13 -> 150 -> 100 -> 100 -> 1)",
    PolicyKind.LSTM_RL: (
        "LSTM-RL without the interaction module (LSTM 13 -> 50, mlp 56 -> ... -> 1)"
    ),
    PolicyKind.SARL: "SARL with global state, no occupancy map (attention input 200)",
}


class CrowdNavLayoutError(SocNavError):
    """A state dict that is not one of the CrowdNav layouts we can run."""


def looks_like_crowdnav(blob: object) -> bool:
    """A plain mapping of tensors (CrowdNav's ``torch.save(model.state_dict())``)."""
    return (
        isinstance(blob, Mapping)
        and len(blob) > 0
        and all(isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in blob.items())
    )


def detect_kind(state_dict: Mapping[str, torch.Tensor]) -> str:
    """The network kind whose CrowdNav key set ``state_dict`` has exactly."""
    keys = set(state_dict)
    for kind, mapping in KEY_MAPS.items():
        if keys == set(mapping):
            return kind
    near = min(KEY_MAPS, key=lambda k: len(keys ^ set(KEY_MAPS[k])))
    extra = sorted(keys - set(KEY_MAPS[near]))[:3]
    missing = sorted(set(KEY_MAPS[near]) - keys)[:3]
    parts = ([f"unexpected {extra}"] if extra else []) + ([f"missing {missing}"] if missing else [])
    detail = ", ".join(parts)
    supported = "; ".join(LAYOUT_NOTES.values())
    raise CrowdNavLayoutError(
        f"a state dict whose keys match no supported CrowdNav layout (closest: "
        f"{PolicyKind(near).label}, {detail}); supported: {supported}"
    )


def convert(
    state_dict: Mapping[str, torch.Tensor], *, expected_kind: str | None = None
) -> tuple[torch.nn.Module, str]:
    """(our network with the CrowdNav weights, its kind); eval mode, CPU."""
    kind = detect_kind(state_dict)
    if expected_kind is not None and expected_kind != kind:
        raise CrowdNavLayoutError(
            f"a CrowdNav {PolicyKind(kind).label} state dict, which cannot be loaded as "
            f"{expected_kind}: pass --policy {kind} or leave --policy out"
        )
    net = make_network(kind)
    ours = net.state_dict()
    renamed = {}
    for theirs, mine in KEY_MAPS[kind].items():
        tensor = state_dict[theirs].detach().to("cpu", torch.float32)
        if tuple(tensor.shape) != tuple(ours[mine].shape):
            raise CrowdNavLayoutError(
                f"a CrowdNav {PolicyKind(kind).label} state dict with {theirs} of shape "
                f"{tuple(tensor.shape)} where {tuple(ours[mine].shape)} is expected; "
                f"supported: {LAYOUT_NOTES[kind]}"
            )
        renamed[mine] = tensor
    net.load_state_dict(renamed)
    net.eval()
    return net, kind


# CrowdNav's action space, which our planner implements (SPEC section 5)
ACTION_SPACE = {"speed_samples": "5", "rotation_samples": "16", "sampling": "exponential"}


def planner_settings(policy_config: Path, kind: str) -> dict[str, object]:
    """Planner settings of a CrowdNav network of ``kind`` from CrowdNav's ``policy.config``
    (gamma, kinematics, query_env); CrowdNav's defaults (gamma 0.9, holonomic, query) when
    the file is absent. As in CrowdNav's code, CADRL always queries the env (its
    ``predict`` ignores query_env) and LSTM-RL sees the next humans in CrowdNav's
    lookahead order (socnav_mj.types.HumanOrder)."""
    settings = _config_settings(policy_config)
    if kind == PolicyKind.CADRL.value:
        settings["prediction"] = Prediction.QUERY.value
    if kind == PolicyKind.LSTM_RL.value:
        settings["human_order"] = HumanOrder.CROWDNAV.value
    return settings


def _config_settings(policy_config: Path) -> dict[str, object]:
    settings: dict[str, object] = {
        "gamma": 0.9,
        "kinematics": Kinematics.HOLONOMIC.value,
        "prediction": Prediction.QUERY.value,
    }
    if not policy_config.is_file():
        return settings
    cfg = configparser.ConfigParser()
    try:
        cfg.read(policy_config)
        settings["gamma"] = cfg.getfloat("rl", "gamma", fallback=0.9)
        space = cfg["action_space"] if cfg.has_section("action_space") else {}
        settings["kinematics"] = space.get("kinematics", Kinematics.HOLONOMIC.value).strip()
        query = cfg.getboolean("action_space", "query_env", fallback=True)
    except (configparser.Error, ValueError) as exc:
        msg = str(exc).splitlines()[0]
        raise CrowdNavLayoutError(
            f"{policy_config} is not a readable CrowdNav config: {msg}"
        ) from None
    settings["prediction"] = (Prediction.QUERY if query else Prediction.CONSTANT_VELOCITY).value
    for key, want in ACTION_SPACE.items():
        got = str(space.get(key, want)).strip()
        if got != want:
            raise CrowdNavLayoutError(
                f"{policy_config}: [action_space] {key} = {got}; the planner implements "
                f"CrowdNav's default action space ({want})"
            )
    if settings["kinematics"] not in [k.value for k in Kinematics]:
        raise CrowdNavLayoutError(
            f"{policy_config}: [action_space] kinematics = {settings['kinematics']}; "
            "expected holonomic or unicycle"
        )
    return settings
