"""Value networks CADRL, LSTM-RL and SARL with the exact sizes of SPEC section 5.

Every network maps joint-state features (B, N, 13) and a mask (B, N) of present
humans to state values (B,). Padding never changes a value: CADRL takes a
masked min, LSTM-RL skips padded steps, SARL masks its softmax and mean.
Parameter counts: CADRL 27,401; LSTM-RL 46,851; SARL 96,502 (tested).
"""

from __future__ import annotations

import torch
from torch import nn

from socnav_mj.policies.features import N_FEATURES, N_SELF
from socnav_mj.study import PolicyKind


class ValueNetwork(nn.Module):
    """A value network: ``forward`` gives values (B,); ``evaluate`` also gives what the
    network attends to, (B, N) weights for SARL and None for the others."""

    kind: str

    def evaluate(
        self, x: torch.Tensor, mask: torch.Tensor, *, keep_order: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Values and attention; ``keep_order`` takes the humans in the given order where
        the network is order-sensitive (LSTM-RL), instead of its own far-to-near sort."""
        return self(x, mask), None


def mlp(sizes: list[int], *, last_relu: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=False)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class CADRL(ValueNetwork):
    """Pairwise value MLP 13 -> 150 -> 100 -> 100 -> 1; a crowd's value is the min over humans
    (Chen et al. 2017)."""

    kind = PolicyKind.CADRL.value

    def __init__(self) -> None:
        super().__init__()
        self.value = mlp([N_FEATURES, 150, 100, 100, 1])

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        v = self.value(x).squeeze(-1)
        worst = v.masked_fill(~mask, float("inf")).min(dim=1).values
        # no human present: the value against the first (absent) row, not +inf
        return torch.where(mask.any(dim=1), worst, v[:, 0])


class MaskedLSTM(nn.Module):
    """An LSTM over humans that leaves its state untouched on padded steps."""

    def __init__(self, input_size: int, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.cell = nn.LSTMCell(input_size, hidden)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        b, n, _ = x.shape
        h = x.new_zeros(b, self.hidden)
        c = x.new_zeros(b, self.hidden)
        full = bool(mask.all())  # no padding (most batches): skip the selects, same values
        for t in range(n):
            h_new, c_new = self.cell(x[:, t], (h, c))
            if full:
                h, c = h_new, c_new
            else:
                m = mask[:, t, None]
                h, c = torch.where(m, h_new, h), torch.where(m, c_new, c)
        return h


class LSTMRL(ValueNetwork):
    """LSTM(13 -> 50) over humans sorted by decreasing distance (closest last), then
    [robot 6, h] (56) -> 150 -> 100 -> 100 -> 1 (Everett et al. 2018, as in CrowdNav)."""

    kind = PolicyKind.LSTM_RL.value

    def __init__(self) -> None:
        super().__init__()
        self.lstm = MaskedLSTM(N_FEATURES, 50)
        self.value = mlp([N_SELF + 50, 150, 100, 100, 1])

    def forward(
        self, x: torch.Tensor, mask: torch.Tensor, *, keep_order: bool = False
    ) -> torch.Tensor:
        xs, ms = x, mask
        if not keep_order:  # far -> near; padding sorts last (-inf), skipped by the mask
            dist = x[..., 11].masked_fill(~mask, float("-inf"))
            order = torch.argsort(dist, dim=1, descending=True)
            xs = torch.gather(x, 1, order[..., None].expand_as(x))
            ms = torch.gather(mask, 1, order)
        h = self.lstm(xs, ms)
        return self.value(torch.cat([x[:, 0, :N_SELF], h], dim=1)).squeeze(-1)

    def evaluate(
        self, x: torch.Tensor, mask: torch.Tensor, *, keep_order: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        return self(x, mask, keep_order=keep_order), None


class SARL(ValueNetwork):
    """Socially attentive RL (Chen et al. 2019).

    e_i = MLP 13 -> 150 -> 100 (ReLU after both); h_i = MLP 100 -> 100 -> 50;
    scores = MLP [e_i, mean e] (200) -> 100 -> 100 -> 1, softmax over present humans;
    V = MLP [robot 6, sum_i w_i h_i] (56) -> 150 -> 100 -> 100 -> 1.

    The attention's first layer is applied split, W [e_i, e_mean] = W1 e_i + W2 e_mean,
    so the mean term is computed once per sample instead of once per human: the same
    parameters and the same function, fewer FLOPs.
    """

    kind = PolicyKind.SARL.value

    def __init__(self) -> None:
        super().__init__()
        self.embed = mlp([N_FEATURES, 150, 100], last_relu=True)
        self.feature = mlp([100, 100, 50])
        self.attention = mlp([200, 100, 100, 1])
        self.value = mlp([N_SELF + 50, 150, 100, 100, 1])

    def weights(self, e: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        full = bool(mask.all())  # no padding (most batches): skip the masking ops, same values
        if full:
            mean = e.sum(1) / e.shape[1]
        else:
            m = mask.to(e.dtype)[..., None]
            mean = (e * m).sum(1) / m.sum(1).clamp(min=1.0)
        first: nn.Linear = self.attention[0]
        w1, w2 = first.weight[:, :100], first.weight[:, 100:]
        hidden = e @ w1.T + (mean @ w2.T + first.bias)[:, None, :]
        scores = self.attention[2:](torch.relu(hidden)).squeeze(-1)
        if full:
            return torch.softmax(scores, dim=1)
        scores = scores.masked_fill(~mask, float("-inf"))
        return torch.softmax(scores, dim=1).nan_to_num(0.0)

    def evaluate(
        self, x: torch.Tensor, mask: torch.Tensor, *, keep_order: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        e = self.embed(x)  # order-free: attention pools over the humans
        w = self.weights(e, mask)
        crowd = (w[..., None] * self.feature(e)).sum(1)
        return self.value(torch.cat([x[:, 0, :N_SELF], crowd], dim=1)).squeeze(-1), w

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        return self.evaluate(x, mask)[0]


NETWORKS: dict[PolicyKind, type[ValueNetwork]] = {
    PolicyKind.CADRL: CADRL,
    PolicyKind.LSTM_RL: LSTMRL,
    PolicyKind.SARL: SARL,
}


def make_network(kind: str) -> ValueNetwork:
    from socnav_mj.errors import ConfigError, suggest

    if kind not in NETWORKS:
        names = [k.value for k in NETWORKS]
        raise ConfigError(f"unknown policy {kind!r}{suggest(kind, names)}")
    return NETWORKS[PolicyKind(kind)]()


def n_parameters(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())
