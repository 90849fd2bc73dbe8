"""Ids resolved once after compiling, so nothing looks up by name in the step loop."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

ROBOT = "robot"
HUMAN = "human{}"
COLLIDER = "_collider"
VISUAL = "_visual"
SHELL = "_shell"

# geom -> agent lookup codes for non-agent geoms
NOT_AGENT = -1


@dataclass(frozen=True)
class Handles:
    """Agent index 0 is the robot, 1..n_max the humans.

    Attributes:
        n_agents: 1 + n_max.
        qpos_start, dof_start, ctrl_start: first address of the agents' contiguous
            (x, y) blocks in qpos, qvel and ctrl; agent k occupies [start + 2k, start + 2k + 2).
            ``ctrl_start`` is -1 in a model without the agents' actuators (a vector world:
            socnav_mj.world.builder.build_vector_world).
        collider_geoms: (n_agents,) geom id of each agent's contact capsule.
        visual_geoms: (n_agents,) geom id of each agent's visual cylinder; empty in a
            model built without them (a vector world).
        shell_geoms: (n_agents - 1,) geom id of each human's contact shell (a vector
            world's human-human contacts, socnav_mj.world.builder); empty without them.
        geom_agent: (ngeom,) agent index of each geom's owner, NOT_AGENT for others.
        body_ids: (n_agents,) body ids.
    """

    n_agents: int
    qpos_start: int
    dof_start: int
    ctrl_start: int
    collider_geoms: np.ndarray
    visual_geoms: np.ndarray
    shell_geoms: np.ndarray
    geom_agent: np.ndarray
    body_ids: np.ndarray

    @classmethod
    def resolve(cls, model: mujoco.MjModel, n_max: int, prefix: str = "") -> Handles:
        """Ids of the agents named ``prefix + "robot"``, ``prefix + "human<i>"`` (a vector
        world's worlds carry prefixes, socnav_mj.world.builder.build_vector_world)."""
        names = [prefix + n for n in [ROBOT] + [HUMAN.format(i) for i in range(n_max)]]
        bodies = np.array([model.body(n).id for n in names])
        colliders = np.array([model.geom(n + COLLIDER).id for n in names])
        visual_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n + VISUAL) for n in names]
        visuals = np.array([g for g in visual_ids if g >= 0], dtype=np.int64)  # none: unrendered
        shell_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n + SHELL) for n in names]
        shells = np.array([g for g in shell_ids if g >= 0], dtype=np.int64)
        jx = [model.joint(n + "_x").id for n in names]
        jy = [model.joint(n + "_y").id for n in names]
        qpos = np.stack([model.jnt_qposadr[jx], model.jnt_qposadr[jy]], axis=1).ravel()
        dofs = np.stack([model.jnt_dofadr[jx], model.jnt_dofadr[jy]], axis=1).ravel()
        act_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n + v)
            for n in names
            for v in ("_vx", "_vy")
        ]
        acts = np.array(act_ids if min(act_ids) >= 0 else [-1], dtype=np.int64)  # -1: none
        for what, addr in (("qpos", qpos), ("dof", dofs), ("actuator", acts)):
            if not np.array_equal(addr, addr[0] + np.arange(len(addr))):
                raise RuntimeError(
                    f"agent {what} addresses are not contiguous; builder order broke"
                )
        geom_agent = np.full(model.ngeom, NOT_AGENT, dtype=np.int64)
        geom_agent[colliders] = np.arange(len(names))
        if len(shells):
            geom_agent[shells] = np.arange(1, len(names))  # every human has one
        return cls(
            n_agents=len(names),
            qpos_start=int(qpos[0]),
            dof_start=int(dofs[0]),
            ctrl_start=int(acts[0]),
            collider_geoms=colliders,
            visual_geoms=visuals,
            shell_geoms=shells,
            geom_agent=geom_agent,
            body_ids=bodies,
        )
