"""What one training run is: policy, regime stages, seed, device and hyper-parameters.

Plain dataclasses (no torch), so the CLI, the sweep and the trainer share one
definition and ``config.json`` round-trips through ``socnav_mj.config``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from socnav_mj.learning.regimes import StageEnvSettings, parse_curriculum, regime_stages
from socnav_mj.robot import Kinematics
from socnav_mj.study import PolicyKind
from socnav_mj.types import CollisionTest, FarLayout, MemoryAtSwitch, Prediction, StandingPlace

FAR_GOAL_SCALE = (1.0, 2.0)
"""Default factor range of the far demonstrations' (and far RL episodes') goal distance."""

TRAIN_SEED_BASE = 2000  # CrowdNav: training episode k uses seed 2000 + k

POLICY_TRAIN_DEFAULTS: dict[PolicyKind, dict[str, Any]] = {PolicyKind.LSTM_RL: {"epsilon_end": 0.0}}
"""Per-policy defaults over TrainConfig's (a ``--set`` still wins). LSTM-RL explores down to
greedy instead of CrowdNav's lasting 0.1: with 0.1 kept, its V-learning values states beside
people as the exploring robot's and it learns to freeze in square crossings
(docs/generalization.md, H19-H20; docs/differences.md)."""


@dataclass(frozen=True)
class TrainConfig:
    """Hyper-parameters; defaults are CrowdNav's (SPEC section 6)."""

    il_episodes: int = 3000
    il_epochs: int = 50
    il_lr: float = 0.01
    rl_episodes: int = 10000
    rl_lr: float = 0.001
    momentum: float = 0.9
    batch_size: int = 100
    train_batches: int = 100
    capacity: int = 100000
    target_update_interval: int = 50
    epsilon_start: float = 0.5
    epsilon_end: float = 0.1
    """Epsilon after the decay; LSTM-RL's own default is 0 (POLICY_TRAIN_DEFAULTS)."""
    epsilon_decay: int = 4000
    val_interval: int = 1000
    val_episodes: int = 100
    checkpoint_interval: int = 250
    gamma: float = 0.9
    fresh_optimizer_at_switch: bool = True
    memory_at_switch: MemoryAtSwitch = MemoryAtSwitch.KEEP
    """The replay memory at a curriculum switch (socnav_mj.types.MemoryAtSwitch): kept, or
    emptied and refilled with ``refill_episodes`` episodes at ``epsilon_end`` as SNT's
    restarted second stage (docs/generalization.md, H9)."""
    refill_episodes: int = 100
    prediction: Prediction = Prediction.QUERY
    kinematics: Kinematics = Kinematics.HOLONOMIC
    cadrl_humans: int = 1
    threads: int = 1
    il_goal_scale: tuple[float, float] | None = FAR_GOAL_SCALE
    """Each imitation demonstration's start-goal distance is the first stage's own times a
    factor drawn uniformly from this range (8-16 m on SimpleCircle; the robot keeps its
    axis, the crowd is the stage's), so the value net learns how far goals compare instead
    of extrapolating past its training distance (docs/generalization.md, H7). Stages with
    obstacles keep their own draw. None: CrowdNav's demonstrations (the stage's scenario)."""
    rl_far_share: float = 0.3
    """Share of RL episodes whose robot start and goal are drawn as the demonstrations'
    (``il_goal_scale``, default 1-2x the stage's distance; decided per episode seed), so
    RL keeps seeing far goals after the demonstrations have left the replay memory
    (docs/generalization.md, "The first retrain" and H10-H11: D-LSTM-RL's far-goal heading
    decayed then). 0: CrowdNav's RL episodes (the stage's own scenario)."""
    far_layout: FarLayout = FarLayout.ENDPOINTS
    """How the far demonstrations and far RL episodes are drawn (socnav_mj.types.FarLayout):
    the robot's ends moved apart around the stage's crowd (the default), or the whole
    scenario grown, optionally with a sparser crowd. Experimental (docs/generalization.md,
    H10)."""
    il_epsilon: float = 0.0
    """Chance that the ORCA demonstrator takes a uniformly random action of the planner's
    action set at an imitation step instead of its own (0: CrowdNav's pure demonstrations)."""
    store_timeouts: bool = True
    """Also store RL episodes that hit the time limit, bootstrapping their last target
    (a time limit truncates an episode, it does not end the task), so wandering costs the
    discount it takes (docs/generalization.md, H10). False: CrowdNav, which drops them."""
    probe_interval: int = 250
    """Log the goal-distance probe (socnav_mj.learning.probe) to probe.csv every this many
    RL episodes and at the end of imitation; 0 turns it off."""
    init_model: str | None = None
    """Start RL from these weights instead of imitation SGD: a socnav_mj model file or a
    CrowdNav ``il_model.pth``. The ORCA demonstrations still fill the replay memory."""
    collision_test: CollisionTest = CollisionTest.CONTACT
    """The training envs' collision test (socnav_mj.types.CollisionTest): MuJoCo contacts,
    or ``crowdnav``, CrowdNav's test of the humans' previous velocities, which the study's
    models trained under (docs/generalization.md, H9). Validation uses it too."""
    standing_share: float = 0.25
    """The training envs' ``scenario.standing_share``: each human stands at its start the
    whole episode with this probability, so the net also meets people who do not move out
    of the way, as the study's diverse crowd had them (docs/generalization.md, H11).
    Validation uses it too. 0: CrowdNav's."""
    standing_place: StandingPlace = StandingPlace.START
    """Where those humans stand (``scenario.standing_place``): at their start (on a
    circle's rim), or near the robot's path, where the robot must pass them, as in a dense
    square. Experimental: it did not stop LSTM-RL's freeze (docs/generalization.md, H15)."""
    pinned_demonstrations: float = 0.0
    """Share of the replay memory's capacity kept for demonstration samples that RL never
    overwrites (as DQfD keeps its demonstrations), so the expert's values of far goals and
    of passing near people stay in every minibatch after the ring has turned over
    (docs/generalization.md, H13). 0: CrowdNav, whose RL samples replace them all."""
    overlap_sampling: bool = False
    """Explore the next episode in a second process while SGD runs (both cores busy; a
    one-episode policy lag, so not CrowdNav's exact loop; socnav_mj.learning.sampler).
    Validation then also runs in a process of its own (same weights, same rows)."""

    @property
    def env_settings(self) -> StageEnvSettings:
        """The training envs' settings of this configuration."""
        return StageEnvSettings(
            self.cadrl_humans,
            self.kinematics,
            self.collision_test,
            self.standing_share,
            self.standing_place,
        )

    def validate(self) -> None:
        """One-line errors for values the learner would only reject mid-run (or never)."""
        from socnav_mj.errors import ConfigError

        positive = ("il_lr", "rl_lr", "batch_size", "capacity", "target_update_interval")
        positive += ("val_interval", "checkpoint_interval", "threads", "epsilon_decay")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"train.{name} must be > 0, got {getattr(self, name)}")
        for name in ("il_epochs", "train_batches"):
            if getattr(self, name) < 0:
                raise ConfigError(f"train.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("val_episodes", "cadrl_humans"):  # 0 validation episodes: no rates
            if getattr(self, name) < 1:
                raise ConfigError(f"train.{name} must be >= 1, got {getattr(self, name)}")
        if self.capacity < self.batch_size:
            raise ConfigError(
                f"train.capacity ({self.capacity}) must be at least train.batch_size "
                f"({self.batch_size}): a minibatch is drawn from the replay memory"
            )
        if not 0 <= self.momentum < 1:
            raise ConfigError(f"train.momentum must be in [0, 1), got {self.momentum}")
        if not 0 < self.gamma <= 1:
            raise ConfigError(f"train.gamma must be in (0, 1], got {self.gamma}")
        for name in ("epsilon_start", "epsilon_end"):
            if not 0 <= getattr(self, name) <= 1:
                raise ConfigError(f"train.{name} must be in [0, 1], got {getattr(self, name)}")


@dataclass(frozen=True)
class RunConfig:
    policy: str = "sarl"
    regime: str = "baseline"
    seed: int = 0
    device: str = "cpu"
    stages: list[dict[str, Any]] = field(default_factory=list)
    train: TrainConfig = field(default_factory=TrainConfig)

    @property
    def label(self) -> str:
        """``CD-SARL``; ``custom-SARL`` for a custom curriculum."""
        from socnav_mj.study import Regime, model_label

        if self.regime in {r.value for r in Regime}:
            return model_label(self.regime, self.policy)
        return f"custom-{PolicyKind(self.policy).label}"


def make_run_config(
    policy: str,
    regime: str = "baseline",
    *,
    seed: int = 0,
    device: str = "cpu",
    episodes: int | None = None,
    il_episodes: int | None = None,
    overrides: Sequence[str] = (),
    curriculum: str | None = None,
) -> RunConfig:
    """A checked RunConfig from what ``socnav-train`` and the sweep are given: every bad
    value is a one-line ConfigError here, before any work (``overrides`` are
    ``train.KEY=VALUE`` strings; ``curriculum`` replaces the regime's stages)."""
    from socnav_mj.config import from_dict, parse_overrides
    from socnav_mj.errors import ConfigError, suggest

    kinds = [k.value for k in PolicyKind]
    if policy not in kinds:
        raise ConfigError(f"unknown policy {policy!r}{suggest(policy, kinds)}")
    parsed = parse_overrides(list(overrides))
    extra = set(parsed) - {"train"}
    if extra:
        raise ConfigError(f"--set keys must start with 'train.' (got {sorted(extra)[0]!r})")
    given = {**POLICY_TRAIN_DEFAULTS.get(PolicyKind(policy), {}), **parsed.get("train", {})}
    train = from_dict(TrainConfig, given, prefix="train.")
    for flag, value, key in (
        ("--episodes", episodes, "rl_episodes"),
        ("--il-episodes", il_episodes, "il_episodes"),
    ):
        if value is not None and key in parsed.get("train", {}):
            raise ConfigError(f"{flag} and --set train.{key} both give the count: give one")
    if curriculum and (episodes is not None or "rl_episodes" in parsed.get("train", {})):
        given = "--episodes" if episodes is not None else "train.rl_episodes"
        raise ConfigError(f"--curriculum gives each stage's RL episodes: leave {given} out")
    if episodes is not None:
        train = replace(train, rl_episodes=episodes)
    if il_episodes is not None:
        train = replace(train, il_episodes=il_episodes)
    for name, flag in (("rl_episodes", "--episodes"), ("il_episodes", "--il-episodes")):
        if getattr(train, name) < 0:
            raise ConfigError(f"{flag} (train.{name}) must be >= 0, got {getattr(train, name)}")
    train.validate()
    scale = train.il_goal_scale
    if scale is not None and not (
        len(scale) == 2
        and all(isinstance(v, (int, float)) for v in scale)
        and 0 < scale[0] <= scale[1]
    ):
        raise ConfigError(
            f"train.il_goal_scale must be [low, high] with 0 < low <= high (or null), got {scale}"
        )
    if not 0 <= train.rl_far_share <= 1:
        raise ConfigError(f"train.rl_far_share must be in [0, 1], got {train.rl_far_share}")
    if not 0 <= train.pinned_demonstrations < 1:
        raise ConfigError(
            f"train.pinned_demonstrations must be in [0, 1), got {train.pinned_demonstrations}"
        )
    if not 0 <= train.standing_share <= 1:
        raise ConfigError(f"train.standing_share must be in [0, 1], got {train.standing_share}")
    if not 0 <= train.il_epsilon <= 1:
        raise ConfigError(f"train.il_epsilon must be in [0, 1], got {train.il_epsilon}")
    if train.probe_interval < 0:
        raise ConfigError(f"train.probe_interval must be >= 0 (0: off), got {train.probe_interval}")
    if train.refill_episodes < 0:
        raise ConfigError(f"train.refill_episodes must be >= 0, got {train.refill_episodes}")
    if train.memory_at_switch == MemoryAtSwitch.REFILL and train.overlap_sampling:
        raise ConfigError(
            "train.memory_at_switch=refill does not combine with train.overlap_sampling "
            "(the sampler would already be exploring the switch episode)"
        )
    if train.init_model:
        from socnav_mj.policies.checkpoint import CheckpointError, load_model

        try:
            load_model(train.init_model, expected_kind=policy)  # a bad file fails before work
        except CheckpointError as exc:  # its advice is socnav-eval's --policy: not here
            text = str(exc).split(": pass --policy")[0]
            raise CheckpointError(f"train.init_model: {text}") from None
    stages = (
        parse_curriculum(curriculum) if curriculum else regime_stages(regime, train.rl_episodes)
    )
    if curriculum:
        train = replace(train, rl_episodes=sum(s.episodes for s in stages))
    from socnav_mj.env_setup import resolve_env
    from socnav_mj.learning.regimes import stage_options

    for stage in stages:  # every env the run trains in resolves, before any work
        options = stage_options(stage, policy, train.env_settings)
        resolve_env(stage.env, options.pop("config", {}), options=options)
    if device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise ConfigError("--device cuda: no CUDA device is available here (use --device cpu)")
    return RunConfig(
        policy,
        "custom" if curriculum else regime,
        seed,
        device,
        [asdict(s) for s in stages],
        train,
    )
