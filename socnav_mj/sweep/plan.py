"""What a sweep is: its trials (policy x regime x seed), the settings they share and
where each trial's files live. A trial directory ``OUT/<prefix>-<policy>-s<seed>`` is an
ordinary socnav-train run directory plus ``eval_<suite>.json`` files, so a sweep resumes
by looking at what exists."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.study import PolicyKind, Regime, model_label

POLICIES = tuple(k.value for k in PolicyKind)
REGIMES = tuple(r.value for r in Regime)
SUITES = ("original", "diverse-4", "simple")


@dataclass(frozen=True)
class Trial:
    policy: str
    regime: str
    seed: int = 0

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ConfigError(f"unknown policy {self.policy!r} (one of {', '.join(POLICIES)})")
        if self.regime not in REGIMES:
            raise ConfigError(f"unknown regime {self.regime!r} (one of {', '.join(REGIMES)})")

    @property
    def prefix(self) -> str:
        return Regime(self.regime).prefix

    @property
    def cell(self) -> str:
        """``cd-sarl``: the shipped model's name."""
        return f"{self.prefix.lower()}-{self.policy.replace('_', '-')}"

    @property
    def name(self) -> str:
        return f"{self.cell}-s{self.seed}"

    @property
    def label(self) -> str:
        return model_label(self.regime, self.policy)


@dataclass(frozen=True)
class Settings:
    """What every trial shares. Paths are absolute (Ray workers run elsewhere)."""

    out: str
    suites: tuple[str, ...] = SUITES
    eval_episodes: int = 200
    eval_seed: int = 1000
    episodes: int | None = None
    il_episodes: int | None = None
    overrides: tuple[str, ...] = ()
    goal_horizons: tuple[float | None, ...] = (None,)
    horizon_suites: tuple[str, ...] = ("diverse-4",)
    """Suites evaluated again with each goal horizon (the training ones, whose goals lie
    within 8 m, would give the plain planner's numbers again)."""
    device: str = "cpu"
    models: str | None = None  # --eval-only: trained models live here, not under out


def trials(policies: list[str], regimes: list[str], seeds: list[int]) -> list[Trial]:
    """Every combination, slowest policy first (SARL), so a pool finishes sooner."""
    order = sorted(policies, key=lambda p: -POLICIES.index(p))
    return [Trial(p, r, s) for s in seeds for p in order for r in regimes]


def model_dir(trial: Trial, settings: Settings) -> Path:
    if settings.models is not None:
        return Path(settings.models) / (trial.cell if trial.seed == 0 else trial.name)
    return Path(settings.out) / trial.name


def eval_dir(trial: Trial, settings: Settings) -> Path:
    return Path(settings.out) / trial.name


def eval_path(trial: Trial, settings: Settings, suite: str, horizon: float | None) -> Path:
    tag = "" if horizon is None else f"_gh{horizon:g}"
    return eval_dir(trial, settings) / f"eval_{suite}{tag}.json"


def suites_for(settings: Settings, horizon: float | None) -> list[str]:
    if horizon is None:
        return list(settings.suites)
    return [s for s in settings.suites if s in settings.horizon_suites]


def shipped_trials(models: str | Path) -> list[Trial]:
    """Trials of the model directories under ``models`` (from their config.json)."""
    out = []
    for cfg in sorted(Path(models).glob("*/config.json")):
        c = json.loads(cfg.read_text())
        if (cfg.parent / "model.pt").exists() and c.get("regime") in REGIMES:
            out.append(Trial(c["policy"], c["regime"], int(c.get("seed", 0))))
    if not out:
        raise SocNavError(f"no trained models under {models} (each needs model.pt + config.json)")
    return out
