"""Learning-curve figure from run directories (matplotlib, imported only here)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from socnav_mj.types import Outcome


def read_csv(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.open())) if path.exists() else []


def plot_runs(runs: list[Path], out: Path, *, window: int = 200) -> Path:
    """Validation success/collision (markers) and rolling training success (line) per run.
    A run folder with neither curve is a ConfigError; where no run kept its train.csv (a
    shipped model keeps val.csv only) the figure has the validation panel alone."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from socnav_mj.errors import ConfigError

    for run in runs:
        if not ((run / "val.csv").is_file() or (run / "train.csv").is_file()):
            raise ConfigError(f"{run} holds no val.csv or train.csv (a socnav-train run folder)")
    trained = any((run / "train.csv").is_file() for run in runs)
    fig, axes = plt.subplots(1, 2 if trained else 1, figsize=(11 if trained else 6, 4))
    axes = np.atleast_1d(axes)
    if trained:
        axes[0].sharex(axes[1])
    windows: set[int] = set()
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
        if train and trained:
            ok = np.array([r["outcome"] == Outcome.SUCCESS for r in train], dtype=float)
            k = min(window, max(1, len(ok) // 5))  # a short run still draws a curve
            windows.add(k)
            rolling = np.convolve(ok, np.ones(k) / k, mode="valid")
            axes[1].plot(np.arange(k - 1, len(ok)), rolling, label=label)
    counts = {_val_episodes(run) for run in runs}
    each = f"{counts.pop()} " if len(counts) == 1 and None not in counts else ""
    axes[0].set(title=f"validation ({each}greedy episodes)", xlabel="RL episode", ylabel="rate")
    axes[0].set_ylim(0, 1.02)
    if trained:
        k = f"{windows.pop()}" if len(windows) == 1 else f"up to {window}"
        axes[1].set(
            title=f"training success (rolling {k}, with exploration)",
            xlabel="RL episode",
            ylim=(0, 1.02),
        )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    from socnav_mj.files import atomic_output

    with atomic_output(out) as tmp:  # an interrupted save keeps the old figure
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out


def _val_episodes(run: Path) -> int | None:
    """Greedy episodes per validation, from the run's config.json (None if unknown)."""
    import json

    try:
        return int(json.loads((run / "config.json").read_text())["train"]["val_episodes"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
