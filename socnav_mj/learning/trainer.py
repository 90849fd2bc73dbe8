"""One training run: imitation from ORCA, then deep V-learning (CrowdNav's loop).

``Trainer`` owns the network, target, replay memory, optimizer and RNGs of one
run and writes into its run directory: il_model.pt, checkpoint.pt (model,
target, optimizer, replay memory, RNG states, timing) and model.pt, each
atomically, and the append-only logs train.csv / val.csv / probe.csv, whose rows
after the checkpoint are dropped on resume. A run killed at any point resumes
from its last checkpoint and ends with the same weights as an uninterrupted one;
a run asked to stop (socnav_mj.learning.stopping: Ctrl-C, SIGTERM) checkpoints
after the episode it is in, so it loses nothing.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from socnav_mj.config import to_dict
from socnav_mj.files import write_json_atomic
from socnav_mj.learning.exploration import EpsilonRandom
from socnav_mj.learning.explorer import (
    Episode,
    explore_episode,
    far_scenario,
    rl_scenario,
    validate,
)
from socnav_mj.learning.memory import ReplayMemory
from socnav_mj.learning.probe import GoalDistanceProbe
from socnav_mj.learning.regimes import Stage, stage_at, stage_env
from socnav_mj.learning.run_config import TRAIN_SEED_BASE, RunConfig
from socnav_mj.learning.run_log import TIMING_PHASES, Logger, cpu_tick
from socnav_mj.learning.sampler import Sampler, SamplerSpec
from socnav_mj.learning.schedule import epsilon
from socnav_mj.learning.stopping import TrainingStopped, requested_signal, stop_requested
from socnav_mj.learning.value_learning import ValueLearner, push_imitation, push_td
from socnav_mj.policies.checkpoint import load_model, save_model, save_torch_atomic
from socnav_mj.policies.networks import make_network
from socnav_mj.policies.orca_robot import OrcaRobotPolicy
from socnav_mj.policies.planner import Planner
from socnav_mj.policies.value_policy import ValuePolicy
from socnav_mj.robot import Kinematics
from socnav_mj.types import MemoryAtSwitch, Outcome, Prediction

TERMINAL = (Outcome.SUCCESS, Outcome.COLLISION)  # the episodes CrowdNav stores


def _weights_copy(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {name: t.detach().cpu().clone() for name, t in module.state_dict().items()}


class Trainer:
    """Set up from a RunConfig, then ``resume()`` or ``imitate()``, ``reinforce()``,
    ``finish()``."""

    def __init__(
        self,
        run: RunConfig,
        out: Path,
        *,
        progress: bool = True,
        on_checkpoint: Callable[[int], None] | None = None,
    ) -> None:
        cfg = self.cfg = run.train
        self.run, self.out, self.progress = run, out, progress
        self.on_checkpoint = on_checkpoint  # called with the episode after each checkpoint
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(run.seed)  # before the network: its initial weights
        self.stages = [Stage(**s) for s in run.stages]
        self.envs = [stage_env(s, run.policy, cfg.env_settings) for s in self.stages]
        # ORCA demonstrates holonomically (as in CrowdNav), whatever robot RL drives
        self.demo_env = (
            self.envs[0]
            if Kinematics(cfg.kinematics) == Kinematics.HOLONOMIC
            else stage_env(
                self.stages[0],
                run.policy,
                replace(cfg.env_settings, kinematics=Kinematics.HOLONOMIC),
            )
        )
        dt = self.envs[0].dt
        self.gamma_bar = cfg.gamma ** (dt * self.envs[0].cfg.scenario.robot_v_pref)
        self.device = torch.device(run.device)
        self.net = make_network(run.policy).to(self.device)
        self.planner_meta = {  # plain values: model files hold no enum objects
            "dt": dt,
            "gamma": cfg.gamma,
            "kinematics": Kinematics(cfg.kinematics).value,
            "prediction": Prediction(cfg.prediction).value,
        }
        self.planner = Planner(self.net, **self.planner_meta)
        self.greedy = ValuePolicy(self.net, self.planner)
        self.holonomic = Kinematics(cfg.kinematics) == Kinematics.HOLONOMIC
        self.memory = ReplayMemory(
            cfg.capacity, max(e.n_max for e in self.envs), device=self.device
        )
        self.learner = ValueLearner(self.net, cfg.il_lr, cfg.momentum)
        self.gen = torch.Generator().manual_seed(run.seed)
        self.rng = np.random.default_rng(run.seed)
        self.meta = {
            "name": run.label,
            "planner": self.planner_meta,
            "config": to_dict(run),
        }
        self.t_start = time.perf_counter()
        self.timing: dict[str, float] = {k: 0.0 for k in TIMING_PHASES} | {"cpu": 0.0}
        self.target = copy.deepcopy(self.net)
        self.ckpt_path = out / "checkpoint.pt"
        self.logger = Logger(out, resume_episode=None)
        self.start_episode = 0
        self.sampler_pending: tuple | None = None  # the episode in flight at a checkpoint
        self.stage_idx = 0
        self.validator: Sampler | None = None  # overlap_sampling: validation off the learner
        self.validating: tuple[int, str] | None = None  # (episode, env) of the one in flight
        self.probe = GoalDistanceProbe.make() if cfg.probe_interval > 0 else None

    # --- start: from a checkpoint, or by imitation ---------------------------------------
    def resume(self) -> None:
        """Load checkpoint.pt: weights, target, memory, optimizer, RNGs, timing, episode."""
        ck = self._read_checkpoint()
        self.memory.load_state_dict(ck["memory"])
        self.learner.reset_optimizer(self.cfg.rl_lr)
        self.learner.load_optimizer_state(ck["optimizer"])
        self.gen.set_state(ck["torch_generator"])
        self.rng.bit_generator.state = ck["numpy_rng"]
        torch.set_rng_state(ck["torch_rng"])
        self.start_episode, self.timing = ck["episode"], ck["timing"]  # cpu_tick adds "cpu"
        self.sampler_pending = ck.get("sampler")
        self.logger = Logger(self.out, resume_episode=self.start_episode)

    def _read_checkpoint(self) -> dict:
        """checkpoint.pt with its weights loaded; a truncated file or one of another run's
        network is a one-line CheckpointError (nothing of this run changed yet)."""
        from socnav_mj.policies.checkpoint import CheckpointError

        try:
            ck = torch.load(self.ckpt_path, weights_only=False, map_location=self.device)
        except Exception as exc:  # a truncated or foreign pickle fails in many types
            raise CheckpointError(
                f"{self.ckpt_path} is unreadable ({type(exc).__name__}: truncated or not a "
                "checkpoint?): restore it, or start again with --overwrite"
            ) from None
        keys = ("net", "target", "memory", "optimizer", "episode", "numpy_rng")
        if not isinstance(ck, dict) or not all(k in ck for k in keys):
            raise CheckpointError(f"{self.ckpt_path} is not a socnav-train checkpoint")
        try:
            self.net.load_state_dict(ck["net"])
            self.target.load_state_dict(ck["target"])
        except RuntimeError:
            raise CheckpointError(
                f"{self.ckpt_path} holds weights of another network than this run's "
                f"{self.run.policy}: it belongs to another run"
            ) from None
        return ck

    def imitate(self) -> None:
        """ORCA demonstrations in the first stage's env, then epochs of SGD on their returns."""
        cfg, timing = self.cfg, self.timing
        orca_dt = self.planner_meta["dt"]
        orca = OrcaRobotPolicy(dt=orca_dt)
        env = self.demo_env
        demo_rng = np.random.default_rng(self.run.seed + 1)  # the run's own stream untouched

        demonstrate = EpsilonRandom(orca, cfg.il_epsilon, demo_rng, cfg.kinematics, orca_dt)

        t0 = time.perf_counter()
        kept = 0
        for k in tqdm(
            range(cfg.il_episodes),
            desc="imitation episodes",
            disable=not self.progress,
            dynamic_ncols=True,
        ):
            ep = explore_episode(
                env,
                demonstrate,
                TRAIN_SEED_BASE + k,
                holonomic=self.holonomic,
                scenario=self._demo_scenario(env, TRAIN_SEED_BASE + k),
            )
            if ep.outcome in TERMINAL:
                push_imitation(self.memory, ep, self.gamma_bar)
                kept += 1
            self._stop_during_imitation()
        timing["il_sampling"] = time.perf_counter() - t0
        self.memory.pin(int(cfg.pinned_demonstrations * cfg.capacity))
        t0 = time.perf_counter()
        if cfg.init_model:  # given weights replace imitation SGD (the memory stays filled)
            net, _ = load_model(cfg.init_model, expected_kind=self.run.policy)
            self.net.load_state_dict(net.state_dict())
            il_loss = 0.0
        elif len(self.memory):
            bar = tqdm(  # 50 epochs take minutes, with nothing else to show
                total=cfg.il_epochs,
                desc="imitation epochs",
                disable=not self.progress,
                dynamic_ncols=True,
            )
            with bar:
                il_loss = self.learner.epochs(
                    self.memory,
                    cfg.il_epochs,
                    cfg.batch_size,
                    self.gen,
                    before_epoch=self._stop_during_imitation,
                    after_epoch=bar.update,
                )
        else:
            il_loss = 0.0
        timing["il_sgd"] = time.perf_counter() - t0
        save_model(self.out / "il_model.pt", self.net, {**self.meta, "stage": "imitation"})
        self.logger.log(
            "train",
            {
                "episode": -1,
                "stage": "imitation",
                "env": self.stages[0].env,
                "outcome": f"kept {kept}/{cfg.il_episodes}",
                "reward": 0.0,
                "epsilon": 0.0,
                "loss": il_loss,
                "memory": len(self.memory),
                "episodes_per_s": 0.0,
            },
        )
        self._probe(-1)
        self.target.load_state_dict(self.net.state_dict())
        self.learner.reset_optimizer(cfg.rl_lr)

    def _stop_during_imitation(self) -> None:
        if stop_requested():
            raise TrainingStopped(None, self.cfg.rl_episodes, requested_signal())

    def _demo_scenario(self, env, seed: int):
        """With ``il_goal_scale``: a far scenario (explorer.far_scenario); None (the env
        draws) without it."""
        scale = self.cfg.il_goal_scale
        return None if scale is None else far_scenario(env, seed, scale, self.cfg.far_layout)

    def _probe(self, episode: int) -> None:
        """One goal-distance probe row (before RL episode ``episode``; -1: after imitation)."""
        if self.probe is None:
            return
        t0 = time.perf_counter()
        row = self.probe.measure(self.planner)
        self.timing["validation"] += time.perf_counter() - t0
        self.logger.log("probe", {"episode": episode, **row})

    # --- reinforcement learning: explore, push TD targets, learn --------------------------
    def _epsilon(self, k: int) -> float:
        c = self.cfg
        return epsilon(k, c.epsilon_start, c.epsilon_end, c.epsilon_decay)

    def _sampler_spec(self) -> SamplerSpec:
        cfg = self.cfg
        return SamplerSpec(
            self.run.stages,
            self.run.policy,
            self.planner_meta,
            cfg.env_settings,
            TRAIN_SEED_BASE + cfg.il_episodes,
            self.holonomic,
            cfg.rl_far_share,
            cfg.il_goal_scale,
            cfg.far_layout,
        )

    def _start_sampler(self) -> Sampler | None:
        if not (self.cfg.overlap_sampling and self.start_episode < self.cfg.rl_episodes):
            return None
        self.validator = Sampler(self._sampler_spec())
        sampler = Sampler(self._sampler_spec())
        first = self.start_episode
        pending = self.sampler_pending or (_weights_copy(self.net), self.rng.bit_generator.state)
        self.sampler_pending = pending
        sampler.submit(first, stage_at(self.stages, first), self._epsilon(first), *pending)
        return sampler

    def _refill_memory(self, stage: int) -> None:
        """SNT's restart at a curriculum switch: an empty memory refilled with
        ``refill_episodes`` episodes of the new stage at ``epsilon_end``, no SGD between
        (its train.py ``--resume``). Seeds after every RL episode's, one block per stage."""
        c = self.cfg
        t0 = time.perf_counter()
        self.memory.clear()
        first = TRAIN_SEED_BASE + c.il_episodes + c.rl_episodes + stage * c.refill_episodes
        for seed in range(first, first + c.refill_episodes):
            ep = self._play(self.envs[stage], seed, c.epsilon_end)
            if ep.outcome in TERMINAL or c.store_timeouts:
                push_td(self.memory, ep, self.target, self.gamma_bar)
        self.timing["rl_sampling"] += time.perf_counter() - t0

    def _play(self, env, seed: int, eps: float) -> Episode:
        """One epsilon-greedy RL episode of ``seed`` in this process (its far draw included)."""
        c = self.cfg
        return explore_episode(
            env,
            EpsilonRandom(self.greedy, eps, self.rng, c.kinematics, self.planner.dt),
            seed,
            holonomic=self.holonomic,
            scenario=rl_scenario(env, seed, c.rl_far_share, c.il_goal_scale, c.far_layout),
        )

    def _explore(self, k: int, eps: float, sampler: Sampler | None) -> Episode:
        """Episode k: run here, or collected from the sampler (which then gets k + 1)."""
        if sampler is None:
            seed = TRAIN_SEED_BASE + self.cfg.il_episodes + k
            return self._play(self.envs[self.stage_idx], seed, eps)
        got = sampler.result()
        self.timing["cpu"] = self.timing.get("cpu", 0.0) + got.cpu_s
        self.sampler_pending = None
        if k + 1 < self.cfg.rl_episodes:
            self.sampler_pending = (_weights_copy(self.net), got.rng_state)
            nxt = k + 1
            sampler.submit(
                nxt, stage_at(self.stages, nxt), self._epsilon(nxt), *self.sampler_pending
            )
        return got.episode

    def _validate(self, k: int) -> None:
        """Validation before episode k: here, or handed to the validator process (whose row
        is logged when it is done, at the latest before the next checkpoint)."""
        env_name = self.stages[self.stage_idx].env
        if self.validator is not None:
            self._collect_validation()
            weights = _weights_copy(self.net)
            self.validator.submit_validation(self.stage_idx, weights, self.cfg.val_episodes)
            self.validating = (k, env_name)
            return
        t0 = time.perf_counter()
        with self._validation_bar() as bar:
            v = validate(self.envs[self.stage_idx], self.planner, self.cfg.val_episodes, bar.update)
        self.timing["validation"] += time.perf_counter() - t0
        self.logger.log("val", {"episode": k, "env": env_name, **v})

    def _validation_bar(self, desc: str = "validation") -> tqdm:
        """A bar under the RL bar while a validation runs (100 greedy episodes: seconds to
        a minute with nothing else moving); it clears when done."""
        return tqdm(
            total=self.cfg.val_episodes,
            desc=desc,
            leave=False,
            disable=not self.progress,
            dynamic_ncols=True,
        )

    def _collect_validation(self) -> None:
        if self.validating is None or self.validator is None:
            return
        t0 = time.perf_counter()
        got = self.validator.result()
        k, env_name = self.validating
        self.validating = None
        self.timing["cpu"] = self.timing.get("cpu", 0.0) + got.cpu_s
        self.timing["validation"] += time.perf_counter() - t0
        self.logger.log("val", {"episode": k, "env": env_name, **got.metrics})

    def _checkpoint(self, episode: int) -> None:
        self._collect_validation()  # val.csv then matches the checkpoint
        pending = self.sampler_pending
        save_torch_atomic(
            {
                "episode": episode,
                "net": self.net.state_dict(),
                "target": self.target.state_dict(),
                "optimizer": self.learner.optimizer_state(),
                "memory": self.memory.state_dict(),
                "torch_generator": self.gen.get_state(),
                "numpy_rng": self.rng.bit_generator.state,
                "torch_rng": torch.get_rng_state(),
                "timing": cpu_tick(self.timing),
                **({"sampler": pending} if pending is not None else {}),
            },
            self.ckpt_path,
        )
        if self.on_checkpoint is not None:
            self.on_checkpoint(episode)

    def reinforce(self) -> None:
        """RL episodes from ``start_episode`` to the end, checkpointing as it goes."""
        cfg, timing = self.cfg, self.timing
        # the stage of the last episode done: a run resumed exactly at a stage switch still
        # switches (fresh optimizer) in its first episode, as the uninterrupted run did
        last_done = max(self.start_episode - 1, 0)
        self.stage_idx = stage_at(self.stages, last_done) if self.stages else 0
        bar = tqdm(
            total=cfg.rl_episodes,
            initial=self.start_episode,
            desc="RL episodes",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        recent: list[str] = []
        t_window = time.perf_counter()
        sampler = self._start_sampler()
        try:
            for k in range(self.start_episode, cfg.rl_episodes):
                s = stage_at(self.stages, k)
                if s != self.stage_idx:
                    self.stage_idx = s
                    if cfg.fresh_optimizer_at_switch:
                        self.learner.reset_optimizer(cfg.rl_lr)
                    if cfg.memory_at_switch == MemoryAtSwitch.REFILL:
                        self._refill_memory(s)
                stage = self.stages[self.stage_idx]
                if k % cfg.val_interval == 0:
                    self._validate(k)
                if cfg.probe_interval and k % cfg.probe_interval == 0 and k > 0:
                    self._probe(k)
                eps = self._epsilon(k)
                t0 = time.perf_counter()
                ep = self._explore(k, eps, sampler)
                if ep.outcome in TERMINAL or cfg.store_timeouts:
                    push_td(self.memory, ep, self.target, self.gamma_bar)
                timing["rl_sampling"] += time.perf_counter() - t0
                t0 = time.perf_counter()
                loss = (
                    self.learner.optimize(self.memory, cfg.train_batches, cfg.batch_size, self.gen)
                    if len(self.memory)
                    else 0.0
                )
                timing["rl_sgd"] += time.perf_counter() - t0
                if k % cfg.target_update_interval == 0:
                    self.target.load_state_dict(self.net.state_dict())
                recent = (recent + [ep.outcome])[-100:]
                now = time.perf_counter()
                self.logger.log(
                    "train",
                    {
                        "episode": k,
                        "stage": self.stage_idx,
                        "env": stage.env,
                        "outcome": ep.outcome,
                        "reward": float(ep.rewards.sum()),
                        "epsilon": eps,
                        "loss": loss,
                        "memory": len(self.memory),
                        "episodes_per_s": 1.0 / max(now - t_window, 1e-9),
                    },
                )
                t_window = now
                bar.update(1)
                bar.set_postfix(
                    success=f"{recent.count('success') / len(recent):.2f}", eps=f"{eps:.2f}"
                )
                stop = stop_requested() and k + 1 < cfg.rl_episodes  # the last one finishes
                if stop or (k + 1) % cfg.checkpoint_interval == 0 or k + 1 == cfg.rl_episodes:
                    self._checkpoint(k + 1)
                if stop:
                    raise TrainingStopped(k + 1, cfg.rl_episodes, requested_signal())
            self._collect_validation()
        finally:
            bar.close()
            for proc in (sampler, self.validator):
                if proc is not None:
                    proc.close()
            self.validator = None

    # --- end: final validation, model.pt, timing.json -------------------------------------
    def finish(self) -> dict[str, float]:
        """Validate the final weights, write model.pt and timing.json; the validation rates."""
        t0 = time.perf_counter()
        env = self.envs[self.stage_idx]
        with self._validation_bar("final validation") as bar:
            final = validate(env, self.planner, self.cfg.val_episodes, bar.update)
        self.timing["validation"] += time.perf_counter() - t0
        self.logger.log(
            "val",
            {"episode": self.cfg.rl_episodes, "env": self.stages[self.stage_idx].env, **final},
        )
        self._probe(self.cfg.rl_episodes)
        save_model(self.out / "model.pt", self.net, {**self.meta, "stage": "final"})
        wall = time.perf_counter() - self.t_start
        write_json_atomic(
            self.out / "timing.json", {**cpu_tick(self.timing), "wall_this_process_s": wall}
        )
        load_model(self.out / "model.pt", expected_kind=self.run.policy)  # it reads back
        return final
