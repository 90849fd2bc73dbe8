"""ValueLearner's lean momentum update vs torch.optim.SGD(foreach=True), side by side.

    python bench/bench_sgd_update.py [--steps 200] [--rounds 5]

Both start from the same SARL weights and take the same minibatches; the script checks
that the weights stay bitwise equal, then prints the median ms per minibatch and the ratio.
"""

import argparse
import copy
import statistics
import time

import torch

from socnav_mj.learning.value_learning import ValueLearner
from socnav_mj.policies.networks import make_network


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    net = make_network("sarl")
    x, m, y = torch.randn(100, 5, 13), torch.ones(100, 5, dtype=torch.bool), torch.randn(100)
    ref_net, lean_net = copy.deepcopy(net), copy.deepcopy(net)
    opt = torch.optim.SGD(ref_net.parameters(), lr=1e-3, momentum=0.9, foreach=True)
    lean = ValueLearner(lean_net, 1e-3, 0.9)

    def ref_step() -> None:
        opt.zero_grad(set_to_none=True)
        torch.nn.functional.mse_loss(ref_net(x, m), y).backward()
        opt.step()

    def lean_step() -> None:
        lean.step(x, m, y)

    for _ in range(20):
        ref_step()
        lean_step()
    pairs = zip(ref_net.parameters(), lean_net.parameters(), strict=True)
    same = all(torch.equal(a, b) for a, b in pairs)
    times: dict[str, list[float]] = {"torch.optim.SGD": [], "lean update": []}
    for _ in range(args.rounds):
        for name, f in (("torch.optim.SGD", ref_step), ("lean update", lean_step)):
            t0 = time.perf_counter()
            for _ in range(args.steps):
                f()
            times[name].append((time.perf_counter() - t0) / args.steps * 1e3)
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:16s} {v:.2f} ms per SARL minibatch of 100 (5 humans)")
    ratio = med["torch.optim.SGD"] / med["lean update"]
    print(f"ratio {ratio:.2f}x; weights bitwise equal: {same}")


if __name__ == "__main__":
    main()
