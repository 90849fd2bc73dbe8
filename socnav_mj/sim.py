"""Physics stepping: velocity setpoints -> actuator ctrl -> substeps -> contact events.

This is the one place ``mj_step`` runs. It records agent positions every
``physics.sample_interval`` (every substep in open scenes, every other one in
walled scenes, whose physics step is halved), so distances are taken along the
whole path and not only at the control-step boundary, and which agents touched;
it refuses to go on from a diverged state instead of letting MuJoCo silently
reset it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from socnav_mj.errors import SimulationError
from socnav_mj.world import World
from socnav_mj.world.handles import NOT_AGENT

_DIVERGENCE = np.array(
    [
        int(w)
        for w in (
            mujoco.mjtWarning.mjWARN_BADQACC,
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADCTRL,
        )
    ]
)
_NO_PAIRS = np.zeros(0, dtype=np.int64)
_NO_PAIRS.setflags(write=False)


@dataclass(frozen=True)
class PhysicsEvents:
    """What happened during one control step.

    Attributes:
        trace: (n_samples + 1, n_agents, 2) positions at the start and after each sample.
        robot_human_contact: a robot-human MuJoCo contact existed at some sample.
        robot_obstacle_contact: a robot contact with a non-agent geom (wall, obstacle).
        human_pairs: sorted unique codes ``i * n_agents + j`` (1 <= i < j) of human
            pairs that touched at some sample.
    """

    trace: np.ndarray
    robot_human_contact: bool
    robot_obstacle_contact: bool
    human_pairs: np.ndarray


class Simulator:
    """Steps a World; owns the substep trace buffer."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.stride = world.sample_stride
        self.n_samples = world.n_substeps // world.sample_stride
        self._geom_agent = world.handles.geom_agent
        self._n_agents = world.handles.n_agents

    def step(self, setpoints: np.ndarray) -> PhysicsEvents:
        """Apply velocity setpoints (n_agents, 2) in m/s for one control step."""
        w = self.world
        model, data, state = w.model, w.data, w.state
        trace = np.empty((self.n_samples + 1, self._n_agents, 2))
        trace[0] = state.pos
        state.set_setpoints(setpoints)
        robot_human = robot_obstacle = False
        pairs: list[np.ndarray] = []
        for k in range(self.n_samples):
            mujoco.mj_step(model, data, self.stride)
            trace[k + 1] = state.pos
            if data.ncon:
                owners = self._geom_agent[data.contact.geom[: data.ncon]]
                lo, hi = owners.min(axis=1), owners.max(axis=1)
                robot_human |= bool(np.any((lo == 0) & (hi > 0)))
                robot_obstacle |= bool(np.any((hi == 0) & (lo == NOT_AGENT)))
                humans = (lo > 0) & (data.contact.dist[: data.ncon] < 0)  # touching, not in margin
                if humans.any():
                    pairs.append(lo[humans] * self._n_agents + hi[humans])
        # MuJoCo answers a diverged state by silently resetting the data (and a bad
        # ctrl by ignoring it); its warning counters are the only trace left.
        if data.warning.number[_DIVERGENCE].any() or not np.isfinite(trace[-1]).all():
            raise SimulationError(
                "MuJoCo diverged (non-finite or reset state); "
                "lower physics.timestep or check the scene"
            )
        human_pairs = np.unique(np.concatenate(pairs)) if pairs else _NO_PAIRS
        return PhysicsEvents(trace, robot_human, robot_obstacle, human_pairs)
