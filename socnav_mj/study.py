"""The study's facts as data (Sigal, Lin, Moon; SPEC sections 6 and 7).

The three policies, the four training regimes (their prefixes and stages) and the
study's Table 2 are defined here once; the trainer, the sweep, the figures and the
CLIs read them. Pure data over enums, so any layer may import it.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

from socnav_mj.types import CrowdMix


class PolicyKind(StrEnum):
    """A value network the study trains (CrowdNav's names)."""

    CADRL = "cadrl"
    LSTM_RL = "lstm_rl"
    SARL = "sarl"

    @property
    def label(self) -> str:
        """``LSTM-RL``: how the study writes it."""
        return _POLICY_LABELS[self]


_POLICY_LABELS = {PolicyKind.CADRL: "CADRL", PolicyKind.LSTM_RL: "LSTM-RL", PolicyKind.SARL: "SARL"}


class StageShare(NamedTuple):
    """One stage of a regime: an environment, its crowd, a share of the RL episodes."""

    env: str
    human_model: CrowdMix
    share: float


class Regime(StrEnum):
    """A training regime (SPEC section 6); the phase switch is at half the episodes."""

    BASELINE = "baseline"
    CURRICULUM = "curriculum"
    DIVERSE = "diverse"
    CURRICULUM_DIVERSE = "curriculum_diverse"

    @property
    def prefix(self) -> str:
        """``CD``: the study's model-name prefix."""
        return _REGIME_PREFIXES[self]

    @property
    def stages(self) -> tuple[StageShare, ...]:
        return _REGIME_STAGES[self]


_REGIME_PREFIXES = {
    Regime.BASELINE: "BL",
    Regime.CURRICULUM: "C",
    Regime.DIVERSE: "D",
    Regime.CURRICULUM_DIVERSE: "CD",
}

_REGIME_STAGES = {
    Regime.BASELINE: (StageShare("SimpleCircle", CrowdMix.ORCA, 1.0),),
    Regime.CURRICULUM: (
        StageShare("SimpleCircle", CrowdMix.ORCA, 0.5),
        StageShare("SimpleSquare", CrowdMix.ORCA, 0.5),
    ),
    Regime.DIVERSE: (StageShare("SimpleCircle", CrowdMix.DIVERSE, 1.0),),
    Regime.CURRICULUM_DIVERSE: (
        StageShare("SimpleCircle", CrowdMix.ORCA, 0.5),
        StageShare("SimpleSquare", CrowdMix.DIVERSE, 0.5),
    ),
}


def model_label(regime: Regime | str, policy: PolicyKind | str) -> str:
    """``CD-SARL``: the study's name of a trained model."""
    return f"{Regime(regime).prefix}-{PolicyKind(policy).label}"


class Table2Cell(NamedTuple):
    """One model's row of the study's Table 2 (Diverse-4, 200 episodes per model)."""

    success: float
    collision: float
    timeout: float
    time_mean: float
    time_std: float
    discomfort: float
    danger_mean: float
    danger_std: float


_P, _R = PolicyKind, Regime
STUDY_TABLE2: dict[tuple[Regime, PolicyKind], Table2Cell] = {
    (_R.BASELINE, _P.CADRL): Table2Cell(0.73, 0.16, 0.11, 16.04, 4, 0.10, 0.13, 0.06),
    (_R.BASELINE, _P.LSTM_RL): Table2Cell(0.56, 0.38, 0.06, 15.75, 5, 0.21, 0.09, 0.06),
    (_R.BASELINE, _P.SARL): Table2Cell(0.83, 0.17, 0.00, 11.20, 1, 0.21, 0.13, 0.05),
    (_R.CURRICULUM, _P.CADRL): Table2Cell(0.77, 0.21, 0.02, 13.51, 3, 0.19, 0.13, 0.06),
    (_R.CURRICULUM, _P.LSTM_RL): Table2Cell(0.25, 0.38, 0.37, 21.94, 5, 0.14, 0.09, 0.06),
    (_R.CURRICULUM, _P.SARL): Table2Cell(0.80, 0.07, 0.13, 14.61, 4, 0.12, 0.13, 0.05),
    (_R.DIVERSE, _P.CADRL): Table2Cell(0.73, 0.12, 0.15, 17.46, 4, 0.13, 0.14, 0.05),
    (_R.DIVERSE, _P.LSTM_RL): Table2Cell(0.61, 0.33, 0.06, 14.16, 4, 0.19, 0.10, 0.06),
    (_R.DIVERSE, _P.SARL): Table2Cell(0.84, 0.15, 0.01, 12.17, 1, 0.18, 0.13, 0.05),
    (_R.CURRICULUM_DIVERSE, _P.CADRL): Table2Cell(0.74, 0.24, 0.02, 13.77, 3, 0.22, 0.13, 0.06),
    (_R.CURRICULUM_DIVERSE, _P.LSTM_RL): Table2Cell(0.49, 0.34, 0.17, 17.00, 5, 0.18, 0.10, 0.06),
    (_R.CURRICULUM_DIVERSE, _P.SARL): Table2Cell(0.95, 0.04, 0.01, 12.56, 2, 0.13, 0.14, 0.05),
}
"""SPEC section 7. Keys are enums; as StrEnums they also match plain strings."""
