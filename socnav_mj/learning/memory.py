"""Replay memory of (features, mask, target) in preallocated tensors.

Crowds of different sizes share one buffer: every state is padded to ``n_max``
humans with a mask, so a curriculum can switch crowd sizes inside one process.
Minibatches are drawn by index (no DataLoader rebuilt per batch). ``pin`` keeps the
first samples (the demonstrations) for good: the ring then turns over the rest.
"""

from __future__ import annotations

from typing import Any

import torch

from socnav_mj.policies.features import N_FEATURES


class ReplayMemory:
    """A ring buffer: once full, new samples overwrite the oldest unpinned ones."""

    def __init__(self, capacity: int, n_max: int, *, device: str | torch.device = "cpu") -> None:
        self.capacity, self.n_max = capacity, n_max
        self.device = torch.device(device)
        self.x = torch.zeros(capacity, n_max, N_FEATURES, device=self.device)
        self.mask = torch.zeros(capacity, n_max, dtype=torch.bool, device=self.device)
        self.y = torch.zeros(capacity, device=self.device)
        self.size = 0
        self.head = 0
        self.pinned = 0  # samples [0, pinned) are never overwritten

    def __len__(self) -> int:
        return self.size

    def push(self, x: torch.Tensor, mask: torch.Tensor, y: torch.Tensor) -> None:
        """Add B samples: x (B, n, 13) with n <= n_max, mask (B, n), y (B,)."""
        b, n = mask.shape
        if n > self.n_max:
            raise ValueError(f"state has {n} humans but the memory holds at most {self.n_max}")
        ring = self.capacity - self.pinned
        idx = self.pinned + (self.head - self.pinned + torch.arange(b)) % ring
        self.x[idx] = 0.0
        self.mask[idx] = False
        self.x[idx, :n] = x.to(self.device)
        self.mask[idx, :n] = mask.to(self.device)
        self.y[idx] = y.to(self.device)
        self.head = int(self.pinned + (self.head - self.pinned + b) % ring)
        self.size = min(self.capacity, self.size + b)

    def pin(self, count: int) -> int:
        """Keep the samples at [0, count) (as many as are stored) for good; later pushes
        cycle over the rest. Returns how many are pinned."""
        if not 0 <= count < self.capacity:
            raise ValueError(f"can pin 0 to {self.capacity - 1} samples, not {count}")
        self.pinned = min(count, self.size)
        # only a full ring can have its head below: [pinned, capacity) is then oldest first
        self.head = max(self.head, self.pinned)
        return self.pinned

    def clear(self) -> None:
        """Forget every sample but the pinned ones (the buffers stay allocated)."""
        self.size = self.pinned
        self.head = self.pinned

    def sample(self, batch: int, generator: torch.Generator) -> tuple[torch.Tensor, ...]:
        """A uniform minibatch, trimmed to the largest crowd in it.

        Padding never changes a value (the networks mask it), so dropping the
        all-padding columns is exact; it halves the cost of a batch of 5-human
        states in a memory sized for 10.
        """
        idx = torch.randint(self.size, (batch,), generator=generator)
        return self.trimmed(idx)

    def trimmed(self, idx: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Samples ``idx`` cut after the last column any of them has a human in (with
        partial sensing the perceived humans need not come first: a count would cut them)."""
        mask = self.mask[idx]
        used = mask.any(0).nonzero()
        k = int(used.max()) + 1 if len(used) else 1
        return self.x[idx, :k], mask[:, :k], self.y[idx]

    def state_dict(self) -> dict[str, Any]:
        s = self.size
        return {
            "capacity": self.capacity,
            "n_max": self.n_max,
            "size": s,
            "head": self.head,
            "pinned": self.pinned,
            "x": self.x[:s].cpu().clone(),
            "mask": self.mask[:s].cpu().clone(),
            "y": self.y[:s].cpu().clone(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a memory of the same capacity; one of narrower crowds (a run forked from
        a run whose stages hold fewer humans) is padded, as push pads its states."""
        s, w = state["size"], state["x"].shape[1]
        if state["capacity"] != self.capacity or w > self.n_max:
            raise ValueError(
                f"a memory of {state['capacity']} x {w} humans does not fit one of "
                f"{self.capacity} x {self.n_max}"
            )
        self.x[:s] = 0.0
        self.mask[:s] = False
        self.x[:s, :w] = state["x"].to(self.device)
        self.mask[:s, :w] = state["mask"].to(self.device)
        self.y[:s] = state["y"].to(self.device)
        self.size, self.head = s, state["head"]
        self.pinned = state.get("pinned", 0)  # checkpoints before pinning had none
