"""A policy from a command line's names: ``--policy`` (rule-based or a network kind) and
``--model`` (a socnav_mj model or a CrowdNav checkpoint), as a picklable factory that
evaluation workers call."""

from __future__ import annotations

import functools

from socnav_mj.errors import ConfigError
from socnav_mj.policies.orca_robot import make_policy


def policy_factory(
    policy: str | None, model: str | None, goal_horizon: float | None = None
) -> functools.partial:
    """A picklable factory of the requested policy; a bad model file or horizon is a
    one-line error here, an unknown name at the first call (callers make one first)."""
    if model is None:
        if goal_horizon is not None:
            raise ConfigError("--goal-horizon applies to trained models (--model)")
        return functools.partial(make_policy, policy or "orca")
    from socnav_mj.policies.checkpoint import load_model, model_name
    from socnav_mj.policies.value_policy import load_value_policy

    if policy == "orca":
        raise ConfigError("--policy orca takes no --model (ORCA is rule-based)")
    net, meta = load_model(model, expected_kind=policy)
    label = model_name(meta, net.kind)
    if goal_horizon is not None and not goal_horizon > 0:
        raise ConfigError(f"--goal-horizon must be > 0 metres, got {goal_horizon}")
    return functools.partial(load_value_policy, model, name=label, goal_horizon=goal_horizon)
