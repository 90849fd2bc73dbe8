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


@dataclass(frozen=True)
class Reference:
    """Weights trained elsewhere (the study's own CrowdNav checkpoint, say), evaluated on
    the sweep's suites with the plain planner and tabled beside one cell: the same
    episodes tell a trainer's gap from the simulator's."""

    cell: str  # the cell it sits beside, e.g. "cd-sarl"
    path: str

    @property
    def trial(self) -> Trial:
        """The cell as a trial (seed 0): its regime and policy."""
        for policy in POLICIES:
            for regime in REGIMES:
                t = Trial(policy, regime)
                if t.cell == self.cell:
                    return t
        cells = ", ".join(Trial(p, r).cell for r in REGIMES for p in POLICIES)
        raise ConfigError(f"--reference: unknown cell {self.cell!r} (one of {cells})")

    @property
    def label(self) -> str:
        """``snt_sarl_curr_div/rl_model.pth``: enough of the path to tell weights apart."""
        p = Path(self.path)
        return f"{p.parent.name}/{p.name}"

    @classmethod
    def parse(cls, item: str) -> Reference:
        """``CELL=PATH`` from the command line; the cell must exist (checked here)."""
        cell, sep, path = item.partition("=")
        if not sep or not cell or not path:
            raise ConfigError(
                f"--reference takes CELL=PATH (e.g. cd-sarl=rl_model.pth), got {item!r}"
            )
        ref = cls(cell.strip().lower(), str(Path(path).resolve()))
        ref.trial  # noqa: B018 (validates the cell)
        return ref


def reference_eval_path(ref: Reference, settings: Settings, suite: str) -> Path:
    """Where a reference's evaluation summary on ``suite`` goes (OUT/reference/CELL/)."""
    return Path(settings.out) / "reference" / ref.cell / f"eval_{suite}.json"


def trials(policies: list[str], regimes: list[str], seeds: list[int]) -> list[Trial]:
    """Every combination, slowest policy first (SARL), so a pool finishes sooner."""
    order = sorted(policies, key=lambda p: -POLICIES.index(p))
    return [Trial(p, r, s) for s in seeds for p in order for r in regimes]


def model_dir(trial: Trial, settings: Settings) -> Path:
    """The trial's model folder: its shipped one under ``--eval-only``, else OUT/NAME."""
    if settings.models is not None:
        return shipped_dir(trial, Path(settings.models))
    return Path(settings.out) / trial.name


def shipped_seed(cell_dir: Path) -> int | None:
    """The training seed of a shipped model directory (its config.json), None if absent."""
    try:
        return int(json.loads((cell_dir / "config.json").read_text()).get("seed", 0))
    except (OSError, json.JSONDecodeError, TypeError, ValueError):
        return None


def shipped_dir(trial: Trial, models: Path, seeds: list[int] | None = None) -> Path:
    """Where a cell's model ships: its first seed under the cell's own name (``c-sarl``,
    what users load, whatever seed trained it), further seeds as ``c-sarl-s2``. The first
    is the one ``models/<cell>`` already holds or, for a new cell, the lowest of
    ``seeds`` (default: seed 0 first)."""
    held = shipped_seed(models / trial.cell)
    if held is None:
        held = min(seeds) if seeds else 0
    return models / (trial.cell if trial.seed == held else trial.name)


def eval_dir(trial: Trial, settings: Settings) -> Path:
    """Where the trial's evaluation summaries go (OUT/NAME, also under --eval-only)."""
    return Path(settings.out) / trial.name


def eval_path(trial: Trial, settings: Settings, suite: str, horizon: float | None) -> Path:
    """The summary of one suite (``_gh<M>`` with a goal horizon)."""
    tag = "" if horizon is None else f"_gh{horizon:g}"
    return eval_dir(trial, settings) / f"eval_{suite}{tag}.json"


def suites_for(settings: Settings, horizon: float | None) -> list[str]:
    """The suites evaluated without a goal horizon, or those named for ``horizon``."""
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
