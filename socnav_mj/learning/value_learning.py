"""Deep V-learning pieces (CrowdNav, Chen et al. 2019): targets and the SGD learner.

Targets (SPEC section 6): imitation uses the discounted return
sum_t gamma_bar^(t - i) r_t; RL uses y_i = r_i + gamma_bar V_target(s_{i+1})
(y = r at the terminal step), computed when the episode is pushed, with
gamma_bar = gamma^(dt v_pref).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from socnav_mj.learning.explorer import Episode
from socnav_mj.learning.memory import ReplayMemory


def discounted_returns(rewards: np.ndarray, gamma_bar: float) -> np.ndarray:
    """(T,) value of each state: sum over t >= i of gamma_bar^(t - i) r_t."""
    out = np.zeros(len(rewards))
    acc = 0.0
    for i in range(len(rewards) - 1, -1, -1):
        acc = rewards[i] + gamma_bar * acc
        out[i] = acc
    return out


def td_targets(
    rewards: np.ndarray, next_values: np.ndarray, gamma_bar: float, *, terminal: bool = True
) -> np.ndarray:
    """(T,) r_i + gamma_bar V(s_{i+1}). The last step is terminal (y = r) for a success or a
    collision; an episode cut by the time limit is truncated, not ended, so its last target
    bootstraps like the others (``terminal=False``)."""
    y = rewards + gamma_bar * next_values
    if terminal:
        y[-1] = rewards[-1]
    return y


def push_imitation(memory: ReplayMemory, ep: Episode, gamma_bar: float) -> None:
    y = torch.as_tensor(discounted_returns(ep.rewards, gamma_bar), dtype=torch.float32)
    memory.push(ep.features, ep.masks, y)


def push_td(memory: ReplayMemory, ep: Episode, target: nn.Module, gamma_bar: float) -> None:
    nxt = torch.cat([ep.features[1:], ep.final_features])
    nxt_m = torch.cat([ep.masks[1:], ep.final_mask])
    device = next(target.parameters()).device  # features come from the CPU explorer
    with torch.inference_mode():
        v = target(nxt.to(device), nxt_m.to(device)).double().cpu().numpy()
    terminal = ep.outcome != "timeout"
    y = td_targets(ep.rewards, v, gamma_bar, terminal=terminal)
    y = torch.as_tensor(y, dtype=torch.float32)
    memory.push(ep.features, ep.masks, y)


class ValueLearner:
    """MSE regression of V on memory targets with SGD + momentum (``torch.optim.SGD``,
    ``foreach=True``: bitwise the weights of its per-parameter loop, tests/test_learning.py;
    checkpoints keep the optimizer's own state format)."""

    def __init__(self, net: nn.Module, lr: float, momentum: float) -> None:
        self.net = net
        self.params = [p for p in net.parameters() if p.requires_grad]
        self.lr, self.momentum = lr, momentum
        self.reset_optimizer()
        self.loss_fn = nn.MSELoss()

    def reset_optimizer(self, lr: float | None = None) -> None:
        """A fresh optimizer (no momentum yet), optionally with a new learning rate."""
        if lr is not None:
            self.lr = lr
        self.optimizer = torch.optim.SGD(
            self.params, lr=self.lr, momentum=self.momentum, foreach=True
        )

    def optimizer_state(self) -> dict:
        return self.optimizer.state_dict()

    def load_optimizer_state(self, state: dict) -> None:
        self.optimizer.load_state_dict(state)
        group = self.optimizer.param_groups[0]
        self.lr, self.momentum = group["lr"], group["momentum"]

    def step(self, x: torch.Tensor, mask: torch.Tensor, y: torch.Tensor) -> float:
        for p in self.params:
            p.grad = None
        loss = self.loss_fn(self.net(x, mask), y)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())

    def optimize(
        self, memory: ReplayMemory, n_batches: int, batch: int, generator: torch.Generator
    ) -> float:
        """Mean loss over ``n_batches`` minibatches drawn uniformly from memory."""
        self.net.train()
        total = 0.0
        for _ in range(n_batches):
            total += self.step(*memory.sample(batch, generator))
        self.net.eval()
        return total / max(n_batches, 1)

    def epochs(
        self,
        memory: ReplayMemory,
        n_epochs: int,
        batch: int,
        generator: torch.Generator,
        before_epoch: Callable[[], None] | None = None,
        after_epoch: Callable[[], object] | None = None,
    ) -> float:
        """Imitation: full passes over the memory in shuffled minibatches;
        ``before_epoch`` runs before each pass (the trainer's stop check), ``after_epoch``
        after it (its progress bar)."""
        self.net.train()
        loss = 0.0
        for _ in range(n_epochs):
            if before_epoch is not None:
                before_epoch()
            perm = torch.randperm(len(memory), generator=generator)
            total, count = 0.0, 0
            for i in range(0, len(perm), batch):
                idx = perm[i : i + batch]
                total += self.step(*memory.trimmed(idx))
                count += 1
            loss = total / max(count, 1)
            if after_epoch is not None:
                after_epoch()
        self.net.eval()
        return loss
