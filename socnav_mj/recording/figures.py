"""Figures of the study, with matplotlib (imported only by this module, lazily).

* ``trajectory_figure``: agents' discs every second with time labels and the
  robot's path (a recorded Trajectory).
* ``value_heatmap``: the planner's 80 non-stop action values on a polar grid
  (16 headings x 5 speeds), side by side for several models at the same state,
  as in the study's BL-SARL vs CD-SARL figure.
* ``generalization_bars``: success on the training environment vs Diverse-4 per
  policy and regime (the study's Figure 3), from result rows (socnav_mj.sweep.report).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from socnav_mj.robot import N_HEADINGS, N_SPEEDS, headings, speed_fractions
from socnav_mj.types import HumanModel, ObstacleKind

MODEL_COLOURS = {HumanModel.ORCA: "#3373e6", HumanModel.SOCIAL_FORCE: "#e04040"}
ROBOT_COLOUR = "#f2c71a"
OBSTACLE_COLOUR = "#9a9a9a"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _scene_obstacles(traj) -> list:
    """The walls and furniture of the trajectory's scene (its MJCF travels in the file's
    metadata, as for videos); none for open arenas."""
    xml = traj.meta.get("scene_xml") if isinstance(traj.meta, dict) else None
    if not xml:
        return []
    from socnav_mj.world.scene import Scene

    return Scene.from_string(xml).obstacles()


def disc_steps(n_steps: int, dt: float, every_s: float) -> list[int]:
    """The states a trajectory figure draws: every ``every_s`` seconds from the start, and
    the last one, where the episode ended, even off that grid."""
    ticks = list(range(0, n_steps + 1, max(1, round(every_s / dt))))
    return ticks if ticks[-1] == n_steps else [*ticks, n_steps]


def trajectory_figure(traj, out: str | Path, *, every_s: float = 1.0, title: str = "") -> Path:
    """PNG of a trajectory: discs every ``every_s`` seconds, later ones darker, with times,
    over the scene's obstacles in grey."""
    plt = _pyplot()
    from matplotlib.patches import Circle, Polygon

    fig, ax = plt.subplots(figsize=(7, 7))
    obstacles = _scene_obstacles(traj)
    for o in obstacles:
        if o.kind == ObstacleKind.CYLINDER:
            shape = Circle(o.center, o.half[0], fc=OBSTACLE_COLOUR, ec="k", lw=0.5, zorder=1)
        else:
            shape = Polygon(o.polygon(), closed=True, fc=OBSTACLE_COLOUR, ec="k", lw=0.5, zorder=1)
        ax.add_patch(shape)
    ticks = disc_steps(traj.n_steps, traj.dt, every_s)
    ax.plot(traj.robot_pos[:, 0], traj.robot_pos[:, 1], color=ROBOT_COLOUR, lw=1.5, zorder=3)
    for rank, t in enumerate(ticks):
        alpha = 0.25 + 0.75 * rank / max(len(ticks) - 1, 1)
        ax.add_patch(
            Circle(
                traj.robot_pos[t],
                traj.robot_radius,
                fc=ROBOT_COLOUR,
                ec="k",
                lw=0.5,
                alpha=alpha,
                zorder=4,
            )
        )
        ax.text(
            *traj.robot_pos[t], f"{t * traj.dt:g}", ha="center", va="center", fontsize=6, zorder=5
        )
        for i in range(traj.n_humans):
            colour = MODEL_COLOURS[HumanModel(int(traj.human_models[i]))]
            ax.add_patch(
                Circle(
                    traj.human_pos[t, i],
                    traj.human_radii[i],
                    fc=colour,
                    ec="k",
                    lw=0.3,
                    alpha=alpha * 0.8,
                    zorder=2,
                )
            )
            if rank == len(ticks) - 1 or rank % 4 == 0:
                ax.text(
                    *traj.human_pos[t, i],
                    f"{t * traj.dt:g}",
                    ha="center",
                    va="center",
                    fontsize=5,
                    color="white",
                    zorder=2,
                )
    ax.plot(*traj.robot_goal, marker="*", color="green", ms=14, zorder=6)
    points = [traj.robot_pos, traj.human_pos.reshape(-1, 2), traj.robot_goal[None]]
    points += [o.polygon() for o in obstacles]  # the goal too: an episode may end short of it
    lim = np.abs(np.concatenate(points)).max() + (0.3 if obstacles else 1.0)
    ax.set(
        xlim=(-lim, lim),
        ylim=(-lim, lim),
        aspect="equal",
        xlabel="x (m)",
        ylabel="y (m)",
        title=title or f"{traj.env_name} seed {traj.seed}: {traj.outcome} at {traj.duration:.2f} s",
    )
    handles = [
        plt.Line2D([], [], marker="o", ls="", color=c, label=m.name.replace("_", " ").lower())
        for m, c in MODEL_COLOURS.items()
    ]
    handles.append(plt.Line2D([], [], marker="o", ls="", color=ROBOT_COLOUR, label="robot"))
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def value_grid(values: np.ndarray) -> np.ndarray:
    """The 80 non-stop values of an 81-action vector as (16 headings, 5 speeds)."""
    values = np.asarray(values, dtype=float)
    if values.shape != (1 + N_HEADINGS * N_SPEEDS,):
        raise ValueError(f"expected 81 action values, got shape {values.shape}")
    return values[1:].reshape(N_HEADINGS, N_SPEEDS)


def value_heatmap(
    panels: list[tuple[str, np.ndarray]],
    out: str | Path,
    *,
    suptitle: str = "",
    goal_angle: float | None = None,
) -> tuple[Path, list[int]]:
    """Polar heat maps (heading x speed) of lookahead values, one panel per model.

    Returns the PNG path and the number of cells drawn in each panel (80 each).
    Headings are world-frame angles; the white dot marks each model's chosen action
    and the dashed ray the direction to the goal.
    """
    plt = _pyplot()
    n = len(panels)
    fig = plt.figure(figsize=(5.2 * n, 4.4))
    fig.subplots_adjust(wspace=0.45)
    theta_c = headings()
    half = np.pi / N_HEADINGS
    theta_edges = np.append(theta_c - half, theta_c[-1] + half)
    speeds = speed_fractions()
    r_edges = np.concatenate([[0.0], (speeds[:-1] + speeds[1:]) / 2, [1.0 + (1 - speeds[-2]) / 2]])
    grids = [value_grid(v) for _, v in panels]
    vmin = min(float(np.nanmin(g)) for g in grids)
    vmax = max(float(np.nanmax(g)) for g in grids)
    cells = []
    mesh = None
    for k, ((label, values), grid) in enumerate(zip(panels, grids, strict=True)):
        ax = fig.add_subplot(1, n, k + 1, projection="polar")
        mesh = ax.pcolormesh(
            theta_edges, r_edges, grid.T, cmap="viridis", vmin=vmin, vmax=vmax, shading="flat"
        )
        cells.append(int(mesh.get_array().size))
        best = int(np.nanargmax(values))
        if best > 0:
            h, s = divmod(best - 1, N_SPEEDS)
            ax.plot(theta_c[h], speeds[s], "o", color="white", ms=7, mec="k")
        if goal_angle is not None:
            ax.plot([goal_angle, goal_angle], [0, r_edges[-1]], "--", color="w", lw=1)
        ax.set_title(
            f"{label}\nbest: {'stop' if best == 0 else f'{theta_c[h] * 180 / np.pi:.0f} deg'}"
            f", value {np.nanmax(values):.3f}",
            fontsize=9,
        )
        ax.set_yticks(speeds)  # the inner rings crowd: label every other speed
        ax.set_yticklabels(
            [
                f"{s:.2f}" if i % 2 == 0 or i == len(speeds) - 1 else ""
                for i, s in enumerate(speeds)
            ],
            fontsize=6,
        )
        ax.set_ylim(0, r_edges[-1])
    # pad: clear of the 0 deg label; the suptitle above the panels' two-line titles (the
    # tight bounding box keeps it in the file)
    fig.colorbar(
        mesh, ax=fig.axes, shrink=0.8, pad=max(0.05, 0.12 / n), label="r + gamma_bar V(s')"
    )
    if suptitle:
        fig.suptitle(suptitle, fontsize=10, y=1.04)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out, cells


def generalization_bars(
    rows: list[dict],
    out: str | Path,
    reference: Mapping[tuple[str, str], float] | None = None,
    labels: Mapping[str, str] | None = None,
    weights: Mapping[tuple[str, str], float] | None = None,
) -> Path:
    """One panel per regime: for each policy, success on ``original`` and ``diverse-4``
    (mean over seeds, with their std as error bars), then Diverse-4 again with the first
    goal horizon the rows hold, if any; a black tick marks ``reference`` (the study's
    Diverse-4 success by (regime, policy)) and a red diamond ``weights`` (the Diverse-4
    success of reference weights trained elsewhere, e.g. the study's, played on this
    simulator). ``labels`` names the
    policies on the axis."""
    import io

    from socnav_mj.files import write_bytes_atomic

    plt = _pyplot()
    by = {(r["regime"], r["policy"], r["suite"], r["goal_horizon"]): r for r in rows}
    horizons = sorted({r["goal_horizon"] for r in rows if r["goal_horizon"] is not None})
    bars = [("original", None, "original", "#7a9cc6"), ("diverse-4", None, "diverse-4", "#d9823b")]
    if horizons:
        h = horizons[0]
        bars.append(("diverse-4", h, f"diverse-4, goal horizon {h:g} m", "#5a9e6f"))
    regimes = list(dict.fromkeys(r["regime"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    fig, axes = plt.subplots(1, len(regimes), figsize=(3.6 * len(regimes), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    x = np.arange(len(policies))
    width = 0.8 / len(bars)
    over_diverse4 = (1 - (len(bars) - 1) / 2) * width  # offset of our diverse-4 bar
    for ax, regime in zip(axes, regimes, strict=True):
        for k, (suite, horizon, label, colour) in enumerate(bars):
            cells = [by.get((regime, p, suite, horizon)) for p in policies]
            vals = [c["success"] if c else 0.0 for c in cells]
            errs = [c["success_std"] if c and len(c["seeds"]) > 1 else 0.0 for c in cells]
            offset = (k - (len(bars) - 1) / 2) * width
            ax.bar(x + offset, vals, width, yerr=errs, color=colour, label=label)
        for i, p in enumerate(policies):  # an empty slot would read as a success of 0
            if not any(by.get((regime, p, suite, h)) for suite, h, _, _ in bars):
                ax.text(i, 0.03, "not run", ha="center", va="bottom", rotation=90,
                        fontsize=8, color="#777777")  # fmt: skip
        study = [(i, (reference or {}).get((regime, p))) for i, p in enumerate(policies)]
        study = [(i, v) for i, v in study if v is not None]
        if study:
            xs, ys = zip(*study, strict=True)
            at = np.array(xs) + over_diverse4
            ax.hlines(ys, at - width / 2, at + width / 2, color="black", linewidths=2,
                      label="study, diverse-4", zorder=3)  # fmt: skip
        theirs = [(i, (weights or {}).get((regime, p))) for i, p in enumerate(policies)]
        theirs = [(i, v) for i, v in theirs if v is not None]
        if theirs:
            xs, ys = zip(*theirs, strict=True)
            ax.plot(np.array(xs) + over_diverse4, ys, "D", color="#c0392b", markersize=5,
                    zorder=4, label="reference weights on this simulator, diverse-4")  # fmt: skip
        prefix = next(r["prefix"] for r in rows if r["regime"] == regime)
        ax.set_title(f"{prefix}: {regime.replace('_', ' + ')}", fontsize=10)
        ax.set_xticks(x, [(labels or {}).get(p, p) for p in policies])
        ax.set_ylim(0, 1.05)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("success rate")
    legend: dict[str, Any] = {}  # every panel's entries, once each (a marker may be in one)
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=len(legend),
               fontsize=8, frameon=False)  # fmt: skip
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return write_bytes_atomic(out, buf.getvalue())
