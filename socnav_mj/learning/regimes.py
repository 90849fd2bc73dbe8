"""Training stages: a regime of the study (``socnav_mj.study.Regime``) or a custom
curriculum becomes a list of stages, each training in one environment with one crowd
model for a number of RL episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

from socnav_mj.errors import ConfigError, suggest
from socnav_mj.presets import ENVIRONMENTS
from socnav_mj.study import PolicyKind, Regime
from socnav_mj.types import CollisionTest, CrowdMix, Kinematics, StandingPlace


@dataclass(frozen=True)
class StageEnvSettings:
    """What a run changes in every env it trains in (from its TrainConfig), carried as one
    object to the trainer's, the sampler's and the capacity's envs."""

    cadrl_humans: int = 1
    kinematics: Kinematics = Kinematics.HOLONOMIC
    collision_test: CollisionTest = CollisionTest.CONTACT
    standing_share: float = 0.0
    standing_place: StandingPlace = StandingPlace.START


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


def stage_options(stage: Stage, policy: str, settings: StageEnvSettings | None = None) -> dict:
    """The env options of a stage under a run's ``settings``: CADRL (pairwise) trains with
    ``cadrl_humans`` humans, a unicycle policy drives a unicycle robot, and the collision
    test and the standing humans' share and place are the env's."""
    settings = settings or StageEnvSettings()
    opts: dict = {"human_model": stage.human_model}
    if policy == PolicyKind.CADRL:
        opts["n_humans"] = settings.cadrl_humans
    config: dict = {}
    if Kinematics(settings.kinematics) != Kinematics.HOLONOMIC:
        config["robot"] = {"kinematics": Kinematics(settings.kinematics).value}
    if CollisionTest(settings.collision_test) != CollisionTest.CONTACT:
        config["collision_test"] = CollisionTest(settings.collision_test).value
    if settings.standing_share:
        config["scenario"] = {"standing_share": float(settings.standing_share)}
        if StandingPlace(settings.standing_place) != StandingPlace.START:
            config["scenario"]["standing_place"] = StandingPlace(settings.standing_place).value
    if config:
        opts["config"] = config
    return opts


def stage_env(stage: Stage, policy: str, settings: StageEnvSettings | None = None):
    """The env a stage trains in."""
    from socnav_mj.env import SocNavEnv

    return SocNavEnv(stage.env, **stage_options(stage, policy, settings))


def stage_capacity(stages: list[Stage], policy: str, cadrl_humans: int = 1) -> int:
    """The largest crowd any stage holds: the width of the run's replay memory."""
    from socnav_mj.env_setup import resolve_env

    settings = StageEnvSettings(cadrl_humans=cadrl_humans)
    return max(
        resolve_env(s.env, options=stage_options(s, policy, settings))[0].capacity for s in stages
    )


def shared_episodes(a: list[Stage], b: list[Stage]) -> int:
    """How many leading RL episodes two stage lists train in the same env and crowd."""
    done, i, j, left_a, left_b = 0, 0, 0, 0, 0
    while i < len(a) and j < len(b):
        left_a = left_a or a[i].episodes
        left_b = left_b or b[j].episodes
        if (a[i].env, a[i].human_model) != (b[j].env, b[j].human_model):
            break
        step = min(left_a, left_b)
        done, left_a, left_b = done + step, left_a - step, left_b - step
        i, j = i + (left_a == 0), j + (left_b == 0)
    return done


def stage_at(stages: list[Stage], episode: int) -> int:
    """Index of the stage that RL episode ``episode`` belongs to."""
    end = 0
    for i, s in enumerate(stages):
        end += s.episodes
        if episode < end:
            return i
    return len(stages) - 1
