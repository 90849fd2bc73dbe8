"""ORCA as the robot's policy: the rule-based baseline of the study (safety space 0).

Like CrowdNav's ``ORCA`` policy it solves ORCA for the robot among the observed
humans (positions, velocities, radii), with the robot's preferred velocity
pointing at its goal. Only the observation is used; the policy never holds the env.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from socnav_mj.config import OrcaConfig
from socnav_mj.crowd.orca import OrcaSolver, preferred_velocities
from socnav_mj.types import Kinematics


class OrcaRobotPolicy:
    """Robot velocity from an RVO2 solve over robot + observed humans."""

    name = "orca"
    needs_prediction = False
    kinematics = Kinematics.HOLONOMIC

    def __init__(
        self, *, dt: float = 0.25, safety_space: float = 0.0, cfg: OrcaConfig | None = None
    ) -> None:
        self.cfg = cfg or OrcaConfig()
        self.safety_space = safety_space
        self.dt = dt  # as given: RVO2 keeps it in single precision (0.1 -> 0.10000000149)
        self.solver = OrcaSolver(self.cfg, dt)

    def reset(self) -> None:
        pass

    def set_time_step(self, dt: float) -> None:
        """The env's control step, RVO2's time step (a new solver only when it changes)."""
        if dt != self.dt:
            self.dt = dt
            self.solver = OrcaSolver(self.cfg, dt)
            self._layout = ()  # the new solver has no obstacles yet

    def set_obstacles(self, polygons: list[np.ndarray]) -> None:
        """The scene's static obstacles (counter-clockwise polygons), once per layout."""
        key = tuple(np.round(np.concatenate(polygons).ravel(), 9)) if polygons else ()
        if key != getattr(self, "_layout", ()):
            self.solver = OrcaSolver(self.cfg, self.dt)
            self.solver.set_obstacles(polygons)
            self._layout = key

    def act(self, obs: dict[str, np.ndarray], prediction: dict | None = None) -> np.ndarray:
        robot = obs["robot"].astype(float)
        present = obs["humans_mask"] > 0.5
        humans = obs["humans"][present].astype(float)
        pos = np.vstack([robot[0:2], humans[:, 0:2]])
        vel = np.vstack([robot[2:4], humans[:, 2:4]])
        radii = np.append(robot[4], humans[:, 4]) + self.safety_space
        max_speeds = np.full(len(radii), robot[7])
        # only the robot's own solution is used
        self.solver.configure(radii, max_speeds, solved=np.arange(len(radii)) == 0)
        pref = vel.copy()
        pref[0] = preferred_velocities(pos[:1], robot[None, 5:7], robot[7:8], self.cfg)[0]
        return self.solver.solve(pos, vel, pref)[0]

    def last_extras(self) -> dict[str, Any]:
        return {}


def make_policy(spec: str, *, dt: float = 0.25) -> OrcaRobotPolicy:
    """A rule-based policy from a command-line name ('orca'); trained models load through
    ``--model`` (socnav_mj.policies.value_policy)."""
    from socnav_mj.errors import ConfigError, suggest

    if spec == "orca":
        return OrcaRobotPolicy(dt=dt)
    from socnav_mj.study import PolicyKind

    if spec in {k.value for k in PolicyKind}:  # a learned policy: its weights are a model
        raise ConfigError(
            f"policy {spec!r} is learned: give its weights with --model (a run folder, a "
            "model file or a shipped name such as cd-sarl); --policy names only 'orca'"
        )
    raise ConfigError(f"unknown policy {spec!r}{suggest(spec, ['orca'])}")
