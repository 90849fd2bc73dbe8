"""The study's four training regimes as data (SPEC section 6).

A regime is a list of stages; each stage trains in one environment with one
crowd model for a fraction of the RL episodes. The phase switch is at half.
"""

from __future__ import annotations

from dataclasses import dataclass

from socnav_mj.errors import ConfigError, suggest
from socnav_mj.presets import ENVIRONMENTS


@dataclass(frozen=True)
class Stage:
    env: str
    human_model: str
    episodes: int


# name -> (prefix, [(env, human model, share of the RL episodes)])
REGIMES: dict[str, tuple[str, list[tuple[str, str, float]]]] = {
    "baseline": ("BL", [("SimpleCircle", "orca", 1.0)]),
    "curriculum": ("C", [("SimpleCircle", "orca", 0.5), ("SimpleSquare", "orca", 0.5)]),
    "diverse": ("D", [("SimpleCircle", "diverse", 1.0)]),
    "curriculum_diverse": ("CD", [("SimpleCircle", "orca", 0.5), ("SimpleSquare", "diverse", 0.5)]),
}


def regime_stages(name: str, episodes: int) -> list[Stage]:
    """Stages of a named regime for a run of ``episodes`` RL episodes."""
    if name not in REGIMES:
        raise ConfigError(f"unknown regime {name!r}{suggest(name, REGIMES)}")
    parts = REGIMES[name][1]
    counts = [round(episodes * share) for _, _, share in parts]
    counts[-1] = episodes - sum(counts[:-1])
    return [Stage(e, m, c) for (e, m, _), c in zip(parts, counts, strict=False)]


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
        if model not in ("orca", "sf", "diverse"):
            raise ConfigError(f"unknown human model {model!r} in curriculum (orca, sf, diverse)")
        if not count.isdigit() or int(count) < 1:
            raise ConfigError(f"curriculum stage {item!r}: episodes must be a positive integer")
        stages.append(Stage(env, model, int(count)))
    return stages


def stage_env(stage: Stage, policy: str, cadrl_humans: int = 1):
    """The env a stage trains in. CADRL (pairwise) trains with ``cadrl_humans`` humans."""
    from socnav_mj.env import SocNavEnv

    opts: dict = {"human_model": stage.human_model}
    if policy == "cadrl":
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
