"""What a user hands SocNavEnv, resolved before anything is built: a preset name, config
updates (a dict or an EnvConfig), keyword shortcuts and a scene (a path, a bare name from
socnav_mj/assets/scenes, a Scene or an MjSpec) become one validated EnvConfig and the
Scene, with the scene's robot sites applied where the config leaves them open.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import mujoco

from socnav_mj.config import EnvConfig, deep_merge, merge, nest, to_dict
from socnav_mj.errors import ConfigError, suggest
from socnav_mj.presets import env_config
from socnav_mj.world.scene import Scene, scene_path

SHORTCUTS = {
    "human_model": "scenario.human_model",
    "robot_visible": "crowd.robot_visible",
    "randomize_attributes": "scenario.randomize_attributes",
    "n_humans": "scenario.n_humans",
    "n_max": "n_max",
    "time_limit": "time_limit",
}
"""Keyword shortcuts accepted by the env (and gymnasium.make) -> dotted config keys."""

SceneLike = Scene | mujoco.MjSpec | str | os.PathLike | None


def resolve_env(
    env_name: str,
    config: EnvConfig | dict[str, Any] | None = None,
    scene: SceneLike = None,
    options: dict[str, Any] | None = None,
) -> tuple[EnvConfig, Scene | None]:
    """(config, scene) of an env; every bad name or value is a one-line ConfigError."""
    options = options or {}
    unknown = [k for k in options if k not in SHORTCUTS]
    if unknown:
        raise ConfigError(f"unknown env option {unknown[0]!r}{suggest(unknown[0], SHORTCUTS)}")
    if isinstance(config, EnvConfig):
        base = to_dict(config)
        env_name = config.name
    elif config is None or isinstance(config, Mapping):
        base = dict(config or {})
    else:
        raise ConfigError(
            f"config must be a dict of config values or an EnvConfig, got {type(config).__name__}"
        )
    if not (scene is None or isinstance(scene, (Scene, mujoco.MjSpec, str, os.PathLike))):
        raise ConfigError(
            f"scene must be a scene file path, a Scene or an MjSpec, got {type(scene).__name__}"
        )
    updates = deep_merge(base, nest({SHORTCUTS[k]: v for k, v in options.items()}))
    updates.pop("name", None)
    if isinstance(scene, (str, os.PathLike)):
        updates = deep_merge(updates, {"scene": str(scene)})
        scene = None
    cfg = env_config(env_name, updates)
    resolved = Scene.coerce(scene) or (Scene.load(scene_path(cfg.scene)) if cfg.scene else None)
    if resolved is not None:  # the scene's sites place the robot unless the config does
        ends = {k: resolved.site(k) for k in ("robot_start", "robot_goal")}
        upd = {
            k: v.tolist()
            for k, v in ends.items()
            if v is not None and getattr(cfg.scenario, k) is None
        }
        if upd:
            cfg = merge(cfg, {"scenario": upd}).validate()
    return cfg, resolved
