"""Learning-curve figure from run directories (matplotlib, imported only here)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from socnav_mj.types import Outcome


def read_csv(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.open())) if path.exists() else []


def plot_runs(runs: list[Path], out: Path, *, window: int = 200) -> Path:
    """Validation success/collision (markers) and rolling training success (line) per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for run in runs:
        label = run.name
        val = read_csv(run / "val.csv")
        if val:
            ep = [int(r["episode"]) for r in val]
            axes[0].plot(ep, [float(r["success"]) for r in val], "o-", label=f"{label} success")
            axes[0].plot(
                ep, [float(r["collision"]) for r in val], "x--", label=f"{label} collision"
            )
        train = [r for r in read_csv(run / "train.csv") if int(r["episode"]) >= 0]
        if train:
            ok = np.array([r["outcome"] == Outcome.SUCCESS for r in train], dtype=float)
            k = min(window, len(ok))
            rolling = np.convolve(ok, np.ones(k) / k, mode="valid")
            axes[1].plot(np.arange(k - 1, len(ok)), rolling, label=label)
    axes[0].set(
        title="validation (100 greedy episodes)", xlabel="RL episode", ylabel="rate", ylim=(0, 1.02)
    )
    axes[1].set(
        title=f"training success (rolling {window}, with exploration)",
        xlabel="RL episode",
        ylim=(0, 1.02),
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
