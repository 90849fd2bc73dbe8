"""Episode sampling in a second process, overlapped with the learner's SGD.

With ``train.overlap_sampling`` the learner hands episode k + 1 to this process
(with its current weights) before it runs the 100 minibatches of episode k, so both
cores work at once. Episode k + 1 is therefore explored with the weights from before
episode k's update: a one-episode lag, unlike CrowdNav's strictly alternating loop,
so runs differ from sequential ones beyond float noise (docs/differences.md). It is
deterministic all the same: the process owns its exploration RNG and reports the
RNG state after every episode, which a checkpoint stores to resume exactly.

A second ``Sampler`` runs the periodic validation episodes the same way (greedy, the
weights of that moment, its own seeds), so the learner does not wait for them; its rows
are exactly the ones the learner would have computed.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass
from typing import Any

from socnav_mj.learning.explorer import Episode
from socnav_mj.learning.regimes import StageEnvSettings
from socnav_mj.learning.stopping import ignore_signals, signals_held
from socnav_mj.types import FarLayout


@dataclass(frozen=True)
class SamplerSpec:
    """Everything the process needs to build its own envs, network and planner."""

    stages: list[dict[str, Any]]
    policy: str
    planner: dict[str, Any]
    env: StageEnvSettings
    seed_base: int
    holonomic: bool
    far_share: float = 0.0
    goal_scale: tuple[float, float] | None = None
    far_layout: FarLayout = FarLayout.ENDPOINTS


@dataclass(frozen=True)
class Sampled:
    episode: Episode
    rng_state: dict
    cpu_s: float


@dataclass(frozen=True)
class Validated:
    metrics: dict[str, float]
    cpu_s: float


def _serve(conn, spec: SamplerSpec) -> None:
    import numpy as np
    import torch

    from socnav_mj.learning.exploration import EpsilonRandom
    from socnav_mj.learning.explorer import explore_episode, rl_scenario, validate
    from socnav_mj.learning.regimes import Stage, stage_env
    from socnav_mj.policies.networks import make_network
    from socnav_mj.policies.planner import Planner
    from socnav_mj.policies.value_policy import ValuePolicy

    ignore_signals()  # a stop is the learner's to answer (socnav_mj.learning.stopping)
    torch.set_num_threads(1)
    envs = [stage_env(Stage(**s), spec.policy, spec.env) for s in spec.stages]
    net = make_network(spec.policy).eval()
    planner = Planner(net, **spec.planner)
    greedy = ValuePolicy(net, planner)
    rng = np.random.default_rng()
    while True:
        try:
            msg = conn.recv()
        except EOFError:  # the learner is gone (killed): nothing left to do
            return
        if msg is None:
            return
        kind, *args = msg
        t0 = time.process_time()
        if kind == "validate":
            stage, weights, episodes = args
            net.load_state_dict(weights)
            metrics = validate(envs[stage], planner, episodes)
            conn.send(Validated(metrics, time.process_time() - t0))
            continue
        k, stage, eps, weights, rng_state = args
        net.load_state_dict(weights)
        rng.bit_generator.state = rng_state
        seed = spec.seed_base + k
        ep = explore_episode(
            envs[stage],
            EpsilonRandom(greedy, eps, rng, planner.kinematics, planner.dt),
            seed,
            holonomic=spec.holonomic,
            scenario=rl_scenario(
                envs[stage], seed, spec.far_share, spec.goal_scale, spec.far_layout
            ),
        )
        conn.send(Sampled(ep, rng.bit_generator.state, time.process_time() - t0))


class Sampler:
    """One worker process; ``submit`` an episode (or a validation), then ``result`` it (one at
    a time)."""

    def __init__(self, spec: SamplerSpec) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, spec), daemon=True)
        with signals_held():  # until _serve ignores them (a Ctrl-C is the learner's)
            self._proc.start()
        child.close()
        self._pending = False

    def _send(self, msg: tuple) -> None:
        if self._pending:
            raise RuntimeError("the sampler is still running an episode")
        self._conn.send(msg)
        self._pending = True

    def submit(self, k: int, stage: int, epsilon: float, weights: dict, rng_state: dict) -> None:
        """Explore training episode k with these weights and this exploration RNG state."""
        self._send(("explore", k, stage, epsilon, weights, rng_state))

    def submit_validation(self, stage: int, weights: dict, episodes: int) -> None:
        """Run the greedy validation episodes of a stage with these weights."""
        self._send(("validate", stage, weights, episodes))

    def result(self) -> Sampled | Validated:
        if not self._pending:
            raise RuntimeError("no episode was submitted")
        try:
            out = self._conn.recv()
        except (EOFError, ConnectionResetError):
            raise RuntimeError("the sampling process died") from None
        self._pending = False
        return out

    def close(self) -> None:
        try:
            if self._pending:
                self._conn.recv()
            self._conn.send(None)
        except (OSError, EOFError):
            pass
        self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.kill()
