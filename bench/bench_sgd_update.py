"""ValueLearner's lean momentum update vs torch.optim.SGD (its default per-tensor loop and
foreach=True), side by side.

    python bench/bench_sgd_update.py [--steps 200] [--rounds 7]

All three start from the same SARL weights and take the same minibatch, interleaved round
by round so machine load hits them alike; the script checks that the weights stay bitwise
equal, then prints the median ms per minibatch and the ratios to the lean update.
"""

import argparse
import copy
import statistics
import time
from collections.abc import Callable

import torch

from socnav_mj.learning.value_learning import ValueLearner
from socnav_mj.policies.networks import make_network


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    net = make_network("sarl")
    x, m, y = torch.randn(100, 5, 13), torch.ones(100, 5, dtype=torch.bool), torch.randn(100)
    nets = {k: copy.deepcopy(net) for k in ("torch SGD loop", "torch SGD foreach", "lean")}
    lean = ValueLearner(nets["lean"], 1e-3, 0.9)

    def torch_step(net: torch.nn.Module, foreach: bool | None) -> Callable[[], None]:
        opt = torch.optim.SGD(net.parameters(), lr=1e-3, momentum=0.9, foreach=foreach)

        def step() -> None:
            opt.zero_grad(set_to_none=True)
            torch.nn.functional.mse_loss(net(x, m), y).backward()
            opt.step()

        return step

    steps = {
        "torch SGD loop": torch_step(nets["torch SGD loop"], None),
        "torch SGD foreach": torch_step(nets["torch SGD foreach"], True),
        "lean": lambda: lean.step(x, m, y),
    }
    for _ in range(20):
        for f in steps.values():
            f()
    ref = list(nets["torch SGD loop"].parameters())
    same = all(
        all(torch.equal(a, b) for a, b in zip(ref, n.parameters(), strict=True))
        for n in nets.values()
    )
    times: dict[str, list[float]] = {k: [] for k in steps}
    for _ in range(args.rounds):
        for name, f in steps.items():
            t0 = time.perf_counter()
            for _ in range(args.steps):
                f()
            times[name].append((time.perf_counter() - t0) / args.steps * 1e3)
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:18s} {v:.2f} ms per SARL minibatch of 100 (5 humans), "
              f"{v / med['lean']:.3f}x the lean update")  # fmt: skip
    print(f"weights bitwise equal: {same}")


if __name__ == "__main__":
    main()
