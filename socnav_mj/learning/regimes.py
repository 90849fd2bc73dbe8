"""Training stages: a regime of the study (``socnav_mj.study.Regime``) or a custom
curriculum becomes a list of stages, each training in one environment with one crowd
model for a number of RL episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

from socnav_mj.errors import ConfigError, suggest
from socnav_mj.presets import ENVIRONMENTS
from socnav_mj.study import PolicyKind, Regime
from socnav_mj.types import CrowdMix


@dataclass(frozen=True)
class Stage:
    env: str
    human_model: str
    episodes: int


def regime_stages(name: str, episodes: int) -> list[Stage]:
    """Stages of a named regime for a run of ``episodes`` RL episodes."""
    names = [r.value for r in Regime]
    if name not in names:
        raise ConfigError(f"unknown regime {name!r}{suggest(name, names)}")
    parts = Regime(name).stages
    counts = [round(episodes * part.share) for part in parts]
    counts[-1] = episodes - sum(counts[:-1])
    return [Stage(p.env, p.human_model.value, c) for p, c in zip(parts, counts, strict=True)]


def parse_curriculum(text: str) -> list[Stage]:
    """``"SimpleCircle:orca:5000,SimpleSquare:diverse:5000"`` -> stages."""
    stages = []
    for item in text.split(","):
        parts = item.strip().split(":")
        if len(parts) != 3:
            raise ConfigError(f"curriculum stage {item!r} must look like ENV:MODEL:EPISODES")
        env, model, count = parts
        if env not in ENVIRONMENTS:
            raise ConfigError(
                f"unknown environment {env!r} in curriculum{suggest(env, ENVIRONMENTS)}"
            )
        models = [m.value for m in CrowdMix]
        if model not in models:
            raise ConfigError(f"unknown human model {model!r} in curriculum ({', '.join(models)})")
        if not count.isdigit() or int(count) < 1:
            raise ConfigError(f"curriculum stage {item!r}: episodes must be a positive integer")
        stages.append(Stage(env, model, int(count)))
    return stages


def stage_env(stage: Stage, policy: str, cadrl_humans: int = 1):
    """The env a stage trains in. CADRL (pairwise) trains with ``cadrl_humans`` humans."""
    from socnav_mj.env import SocNavEnv

    opts: dict = {"human_model": stage.human_model}
    if policy == PolicyKind.CADRL:
        opts["n_humans"] = cadrl_humans
    return SocNavEnv(stage.env, **opts)


def stage_at(stages: list[Stage], episode: int) -> int:
    """Index of the stage that RL episode ``episode`` belongs to."""
    end = 0
    for i, s in enumerate(stages):
        end += s.episodes
        if episode < end:
            return i
    return len(stages) - 1
