"""A recorded episode: everything metrics, videos and figures need, as numpy arrays.

T is the number of control steps, N the number of humans. Positions in m,
velocities in m/s, world frame; index t of a state array is the state after t
steps (t = 0 is the start).
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from socnav_mj.errors import ConfigError
from socnav_mj.files import write_bytes_atomic
from socnav_mj.types import HumanModel, Outcome


@dataclass
class Trajectory:
    """One episode.

    Attributes:
        env_name, seed, dt, time_limit: identification and timing.
        robot_radius, robot_v_pref: scalars; robot_start, robot_goal: (2,).
        human_radii (N,), human_goals (N, 2), human_models (N,) int (``HumanModel``).
        robot_pos, robot_vel: (T + 1, 2); human_pos, human_vel: (T + 1, N, 2).
        standing: (T + 1, N) bool, humans standing at their goal.
        actions: (T, 2) commanded robot velocities after clipping to v_pref.
        rewards, d_min: (T,); collision: (T,) bool robot-human contact in the step.
        pair_steps, pair_codes: human-human contacts: step index and pair code
            ``i * (1 + n_max) + j`` of each touching pair in that step.
        outcome: "success" | "collision" | "timeout".
        extras: optional per-step arrays (planner values, attention).
        meta: free-form JSON-able metadata (resolved config, policy name).
    """

    env_name: str
    seed: int | None
    dt: float
    time_limit: float
    robot_radius: float
    robot_v_pref: float
    robot_start: np.ndarray
    robot_goal: np.ndarray
    human_radii: np.ndarray
    human_goals: np.ndarray
    human_models: np.ndarray
    robot_pos: np.ndarray
    robot_vel: np.ndarray
    human_pos: np.ndarray
    human_vel: np.ndarray
    standing: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    d_min: np.ndarray
    collision: np.ndarray
    pair_steps: np.ndarray
    pair_codes: np.ndarray
    outcome: str
    obstacle_collision: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    """(T,) robot-obstacle contact in the step (empty in open scenes' old files)."""
    robot_trace: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """(T * S + 1, 2) robot positions at every physics sample (empty in old files)."""
    trace_dt: float = 0.0
    """Seconds between the samples of ``robot_trace``."""
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return len(self.rewards)

    @property
    def duration(self) -> float:
        """Episode time in s."""
        return self.n_steps * self.dt

    @property
    def n_humans(self) -> int:
        return len(self.human_radii)

    def save(self, path: str | os.PathLike) -> Path:
        return save(self, path)


def file_stem(env: str, policy: str, seed: int | None, outcome: str) -> str:
    """``<env>_<policy>_seed<seed>_<outcome>``: the name of an episode's video and trajectory."""
    safe = policy.replace("/", "-").replace(" ", "_")
    return f"{env}_{safe}_seed{seed}_{outcome}"


# Arrays the Recorder appends to once per state (T + 1) or per step (T).
RECORDED = (
    "robot_pos",
    "robot_vel",
    "human_pos",
    "human_vel",
    "standing",
    "actions",
    "rewards",
    "d_min",
    "collision",
    "obstacle_collision",
)

# Everything save() writes: per-episode constants, the recorded series, contact pairs.
_ARRAYS = (
    "robot_start",
    "robot_goal",
    "human_radii",
    "human_goals",
    "human_models",
    *RECORDED,
    "pair_steps",
    "pair_codes",
    "robot_trace",
)
_SCALARS = (
    "env_name",
    "seed",
    "dt",
    "time_limit",
    "robot_radius",
    "robot_v_pref",
    "outcome",
    "trace_dt",
)


def save(traj: Trajectory, path: str | os.PathLike) -> Path:
    """Write ``traj`` as one compressed .npz (arrays + a JSON metadata entry), atomically."""
    arrays = {k: np.asarray(getattr(traj, k)) for k in _ARRAYS}
    arrays.update({f"extra.{k}": np.asarray(v) for k, v in traj.extras.items()})
    meta = {k: getattr(traj, k) for k in _SCALARS}
    meta["meta"] = traj.meta
    arrays["__meta__"] = np.array(json.dumps(meta))
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return write_bytes_atomic(path, buf.getvalue())


def check_consistent(traj: Trajectory) -> None:
    """Raise ValueError unless the arrays agree with one another (T steps, N humans), so a
    file edited or written by other code fails here, not deep in a video or metric."""
    t, n = len(traj.rewards), len(traj.human_radii)
    shapes = {
        "robot_start": (2,),
        "robot_goal": (2,),
        "human_radii": (n,),
        "human_goals": (n, 2),
        "human_models": (n,),
        "robot_pos": (t + 1, 2),
        "robot_vel": (t + 1, 2),
        "human_pos": (t + 1, n, 2),
        "human_vel": (t + 1, n, 2),
        "standing": (t + 1, n),
        "actions": (t, 2),
        "rewards": (t,),
        "d_min": (t,),
        "collision": (t,),
    }
    optional = {"obstacle_collision": (t,)}  # empty in files from before it was recorded
    for name, shape in [*shapes.items(), *optional.items()]:
        got = np.shape(getattr(traj, name))
        if got != shape and not (name in optional and got == (0,)):
            raise ValueError(f"{name} has shape {got}, {shape} for {t} steps and {n} humans")
    trace = np.shape(traj.robot_trace)
    if len(trace) != 2 or trace[1] != 2 or (trace[0] and trace[0] < t + 1):
        raise ValueError(f"robot_trace has shape {trace}, not (samples >= {t + 1}, 2)")
    if np.shape(traj.pair_steps) != np.shape(traj.pair_codes) or np.ndim(traj.pair_steps) != 1:
        raise ValueError("pair_steps and pair_codes are not two equally long lists")
    if len(traj.pair_steps) and not 0 <= np.min(traj.pair_steps) <= np.max(traj.pair_steps) < t:
        raise ValueError(f"pair_steps index steps outside 0..{t - 1}")
    if traj.outcome not in set(Outcome):
        raise ValueError(f"unknown outcome {traj.outcome!r}")
    if not (np.isfinite(traj.dt) and traj.dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {traj.dt}")
    for name in ("robot_start", "robot_goal", "robot_pos", "robot_vel", "human_pos", "human_vel"):
        if not np.isfinite(getattr(traj, name)).all():
            raise ValueError(f"{name} holds NaN or infinite values")
    radii = np.append(traj.human_radii, traj.robot_radius)
    if not (np.isfinite(radii).all() and (radii > 0).all()):
        raise ValueError("radii must be positive numbers of metres")
    known = {int(m) for m in HumanModel}
    if not {int(m) for m in np.unique(traj.human_models)} <= known:
        raise ValueError(f"human_models holds codes other than {sorted(known)}")


def load(path: str | os.PathLike) -> Trajectory:
    """Read a trajectory written by ``save`` (numpy only: no MuJoCo needed). A missing,
    foreign, truncated or corrupt file is a one-line ConfigError, never a traceback."""
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["__meta__"]))  # files before robot_trace lack it: default
            arrays = {k: z[k] for k in _ARRAYS if k in z.files}
            extras = {k[len("extra.") :]: z[k] for k in z.files if k.startswith("extra.")}
        extra_meta = meta.pop("meta", {})
        traj = Trajectory(**meta, **arrays, extras=extras, meta=extra_meta)
        check_consistent(traj)
        return traj
    # a damaged file fails deep in zipfile, zlib, numpy's header parser (SyntaxError,
    # TokenError), json or the constructor (missing or unknown fields): any of them means
    # the same to the user, so all are one error
    except Exception as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        if "allow_pickle" in reason:  # numpy's advice to unpickle a foreign file: not ours
            reason = "not an .npz archive of arrays"
        raise ConfigError(f"{path} is not a socnav_mj trajectory file ({reason})") from None
